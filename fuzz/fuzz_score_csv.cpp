// `tasc score` inputs (lib/tasc/report/score_inputs): relations, trials, posterior, infer summary
// and align CSVs recognised by header; the same text added twice must be caught as a duplicate.
#include "fuzz_support.hpp"
#include "tasc/report/score_inputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = tasc::fuzz::as_text(data, size);
  tasc::fuzz::expect_clean([&] {
    tasc::ScoreInputs in;
    tasc::add_score_csv(in, text, "a.csv");
    tasc::add_score_csv(in, text, "b.csv");
    tasc::check_score_duplicates(in);
  });
  return 0;
}
