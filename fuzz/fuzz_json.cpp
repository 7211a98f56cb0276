// Generic JSON reader (lib/tasc/core/json_io): syntax, depth limit, numbers, matrix access.
#include "fuzz_support.hpp"
#include "tasc/core/json_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tasc::fuzz::expect_clean([&] {
    const tasc::Json j = tasc::parse_json(tasc::fuzz::as_text(data, size), "fuzz.json");
    if (j.is_object()) {
      for (auto it = j.begin(); it != j.end(); ++it) {
        try {
          (void)tasc::require_number(j, it.key(), "fuzz.json", "");
        } catch (const tasc::Error&) {
        }
        try {
          (void)tasc::require_matrix(it.value(), 3, 3, "fuzz.json", "/" + it.key());
        } catch (const tasc::Error&) {
        }
      }
    } else {
      (void)tasc::require_matrix(j, 3, 3, "fuzz.json", "");
    }
  });
  return 0;
}
