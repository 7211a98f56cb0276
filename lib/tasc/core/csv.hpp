#pragma once
// CSV (RFC 4180): comma-separated, fields quoted when they hold a comma, quote or newline.
// The reader keeps the 1-based line number of every record so that errors can name it.
#include <cstddef>
#include <filesystem>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace tasc {

class CsvWriter {
 public:
  CsvWriter(std::ostream& out, std::vector<std::string> header);
  // One cell at a time; end_row() checks the count against the header.
  CsvWriter& cell(std::string_view text);
  // Without this overload a string literal would pick cell(bool).
  CsvWriter& cell(const char* text) { return cell(std::string_view(text)); }
  CsvWriter& cell(const std::string& text) { return cell(std::string_view(text)); }
  CsvWriter& cell(double value);  // shortest round-trip representation
  CsvWriter& cell(long long value);
  CsvWriter& cell(int value) { return cell(static_cast<long long>(value)); }
  CsvWriter& cell(std::size_t value) { return cell(static_cast<long long>(value)); }
  CsvWriter& cell(bool value) { return cell(static_cast<long long>(value ? 1 : 0)); }
  void end_row();
  const std::vector<std::string>& header() const { return header_; }

  static std::string quote(std::string_view text);  // quoted only when needed

 private:
  void separator();
  std::ostream& out_;
  std::vector<std::string> header_;
  std::size_t cells_in_row_ = 0;
};

struct CsvRecord {
  std::size_t line = 0;  // 1-based line where the record starts
  std::vector<std::string> fields;
};

struct CsvTable {
  std::string source;  // file name, for error messages
  std::vector<std::string> header;
  std::vector<CsvRecord> rows;

  // Index of a column; throws InputError(source, name, "missing column") when absent.
  std::size_t column(std::string_view name) const;
  bool has_column(std::string_view name) const;
  // Field (row, column) as a finite double; throws InputError naming the line and column.
  double number(const CsvRecord& row, std::size_t col) const;
  std::string where(const CsvRecord& row, std::size_t col) const;  // "line 12, column 'x'"
};

// Most cells (header included) parse_csv accepts (docs/formats.md, "Limits"): ~0.5 GB of cell
// strings at worst, and e.g. a one-hour 100 Hz trace of 40 columns (14.4 M) still fits. Counted
// while reading, so a hostile file of commas is refused before it is split.
inline constexpr std::size_t kMaxCsvCells = std::size_t{16} << 20;

// Parses CSV text. Every record must have as many fields as the header (else InputError with
// the line). A UTF-8 BOM and a trailing newline are accepted; empty lines are skipped. More than
// kMaxCsvCells cells: InputError(source, "line N", ...).
CsvTable parse_csv(std::string_view text, const std::string& source);
CsvTable read_csv_file(const std::filesystem::path& path);

}  // namespace tasc
