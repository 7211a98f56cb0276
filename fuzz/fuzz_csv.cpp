// Generic CSV reader (lib/tasc/core/csv): records, quoting, header width, numbers.
#include "fuzz_support.hpp"
#include "tasc/core/csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tasc::fuzz::expect_clean([&] {
    const tasc::CsvTable t = tasc::parse_csv(tasc::fuzz::as_text(data, size), "fuzz.csv");
    for (const tasc::CsvRecord& r : t.rows)
      for (std::size_t c = 0; c < r.fields.size(); ++c) {
        try {
          (void)t.number(r, c);
        } catch (const tasc::Error&) {
        }
      }
  });
  return 0;
}
