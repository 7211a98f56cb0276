// VLM scene-call replies, tagged <output1>/<output2> and JSON (parse_scene_reply, lib/tasc/vlm).
#include "fuzz_support.hpp"
#include "tasc/vlm/reply_parser.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tasc::fuzz::expect_clean(
      [&] { (void)tasc::parse_scene_reply(tasc::fuzz::as_text(data, size), "fuzz reply"); });
  return 0;
}
