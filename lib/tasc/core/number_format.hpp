#pragma once
// Number <-> text. Output uses the shortest representation that parses back to the same double
// (std::to_chars), so CSVs are byte-identical across runs and lossless for replay.
// Parsing is strict: the whole token must be a finite number.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tasc {

std::string format_double(double v);  // "nan", "inf", "-inf" for non-finite values
std::string format_fixed(double v, int decimals);

// Parses a whole token ("1.5", "-2e-3", leading/trailing spaces allowed). nullopt when the token
// is not a number; non-finite values ("nan", "inf") are rejected unless allow_non_finite.
std::optional<double> parse_double(std::string_view token, bool allow_non_finite = false);
std::optional<long long> parse_int(std::string_view token);

// "1,2,3" -> {1,2,3}. Throws UsageError(argument, ...) naming the bad element, or when the count
// differs from expected_count (if > 0).
std::vector<double> parse_double_list(std::string_view text, const std::string& argument,
                                      std::size_t expected_count = 0);

}  // namespace tasc
