// The TASC authors' per-frame recording CSV with JSON cells (parse_tasc_recording, lib/tasc/trace).
#include "fuzz_support.hpp"
#include "tasc/trace/trace.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tasc::fuzz::expect_clean([&] {
    const tasc::Trace t = tasc::parse_tasc_recording(tasc::fuzz::as_text(data, size), "fuzz.csv");
    (void)tasc::trace_stats(t);
  });
  return 0;
}
