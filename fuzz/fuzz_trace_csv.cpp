// Trial trace CSV (parse_trace_csv, lib/tasc/trace); a parsed trace must also re-format.
#include "fuzz_support.hpp"
#include "tasc/trace/trace.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tasc::fuzz::expect_clean([&] {
    const tasc::Trace t = tasc::parse_trace_csv(tasc::fuzz::as_text(data, size), "fuzz.csv");
    (void)tasc::format_trace_csv(t);
    (void)tasc::trace_stats(t);
  });
  return 0;
}
