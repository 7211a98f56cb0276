// VLM constraint-call replies, tagged <output>[[i, j, s]]</output> and JSON
// (parse_constraint_reply, lib/tasc/vlm).
#include "fuzz_support.hpp"
#include "tasc/vlm/reply_parser.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tasc::fuzz::expect_clean(
      [&] { (void)tasc::parse_constraint_reply(tasc::fuzz::as_text(data, size), "fuzz reply"); });
  return 0;
}
