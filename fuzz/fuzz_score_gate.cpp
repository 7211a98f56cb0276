// The regression gate's inputs (lib/tasc/report/regression_gate): tolerances YAML (yaml-cpp) and
// the baseline CSV, both from the same bytes.
#include "fuzz_support.hpp"
#include "tasc/report/regression_gate.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = tasc::fuzz::as_text(data, size);
  tasc::fuzz::expect_clean([&] {
    const tasc::Tolerances t = tasc::parse_tolerances_yaml(text, "tolerances.yaml");
    (void)t.find("efficiency/tasc/success_rate");
  });
  tasc::fuzz::expect_clean([&] {
    const auto m = tasc::parse_baseline_csv(text, "baseline.csv");
    (void)tasc::baseline_csv_text(m);
  });
  return 0;
}
