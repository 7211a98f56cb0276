#include "tasc/core/csv.hpp"

#include <algorithm>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"

namespace tasc {

CsvWriter::CsvWriter(std::ostream& out, std::vector<std::string> header)
    : out_(out), header_(std::move(header)) {
  for (std::size_t i = 0; i < header_.size(); ++i) out_ << (i ? "," : "") << quote(header_[i]);
  out_ << '\n';
}

std::string CsvWriter::quote(std::string_view text) {
  if (text.find_first_of(",\"\n\r") == std::string_view::npos) return std::string(text);
  std::string q = "\"";
  for (char c : text) {
    if (c == '"') q += '"';
    q += c;
  }
  q += '"';
  return q;
}

void CsvWriter::separator() {
  if (cells_in_row_ > 0) out_ << ',';
  ++cells_in_row_;
}

CsvWriter& CsvWriter::cell(std::string_view text) {
  separator();
  out_ << quote(text);
  return *this;
}
CsvWriter& CsvWriter::cell(double value) {
  separator();
  out_ << format_double(value);
  return *this;
}
CsvWriter& CsvWriter::cell(long long value) {
  separator();
  out_ << value;
  return *this;
}

void CsvWriter::end_row() {
  if (cells_in_row_ != header_.size()) {
    throw Error("internal: CSV row has " + std::to_string(cells_in_row_) + " cells, header has " +
                std::to_string(header_.size()));
  }
  out_ << '\n';
  cells_in_row_ = 0;
}

std::size_t CsvTable::column(std::string_view name) const {
  auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) throw InputError(source, std::string(name), "missing column");
  return static_cast<std::size_t>(it - header.begin());
}

bool CsvTable::has_column(std::string_view name) const {
  return std::find(header.begin(), header.end(), name) != header.end();
}

std::string CsvTable::where(const CsvRecord& row, std::size_t col) const {
  return "line " + std::to_string(row.line) + ", column '" +
         (col < header.size() ? header[col] : std::to_string(col + 1)) + "'";
}

double CsvTable::number(const CsvRecord& row, std::size_t col) const {
  const auto v = parse_double(row.fields.at(col));
  if (!v) {
    throw InputError(source, where(row, col),
                     "expected a finite number, got '" + row.fields.at(col) + "'");
  }
  return *v;
}

CsvTable parse_csv(std::string_view text, const std::string& source) {
  CsvTable table;
  table.source = source;
  if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF &&
      static_cast<unsigned char>(text[1]) == 0xBB && static_cast<unsigned char>(text[2]) == 0xBF) {
    text.remove_prefix(3);
  }
  std::size_t line = 1, i = 0, cells = 0;
  bool have_header = false;
  auto count_cell = [&](std::size_t at_line) {
    if (++cells > kMaxCsvCells) {
      throw InputError(source, "line " + std::to_string(at_line),
                       "more than " + std::to_string(kMaxCsvCells) + " cells (the CSV size limit)");
    }
  };
  while (i < text.size()) {
    CsvRecord rec;
    rec.line = line;
    std::string field;
    bool in_quotes = false, row_done = false, any = false;
    while (i < text.size() && !row_done) {
      const char c = text[i++];
      any = true;
      if (in_quotes) {
        if (c == '"') {
          if (i < text.size() && text[i] == '"') {
            field += '"';
            ++i;
          } else {
            in_quotes = false;
          }
        } else {
          if (c == '\n') ++line;
          field += c;
        }
      } else if (c == '"') {
        if (!field.empty()) {
          throw InputError(source, "line " + std::to_string(line),
                           "quote inside an unquoted field");
        }
        in_quotes = true;
      } else if (c == ',') {
        count_cell(rec.line);
        rec.fields.push_back(std::move(field));
        field.clear();
      } else if (c == '\n' || c == '\r') {
        if (c == '\r' && i < text.size() && text[i] == '\n') ++i;
        ++line;
        row_done = true;
      } else {
        field += c;
      }
    }
    if (in_quotes)
      throw InputError(source, "line " + std::to_string(rec.line), "unterminated quote");
    if (!any) break;
    count_cell(rec.line);
    rec.fields.push_back(std::move(field));
    if (rec.fields.size() == 1 && rec.fields[0].empty()) continue;  // empty line
    if (!have_header) {
      table.header = std::move(rec.fields);
      have_header = true;
      continue;
    }
    if (rec.fields.size() != table.header.size()) {
      throw InputError(source, "line " + std::to_string(rec.line),
                       "expected " + std::to_string(table.header.size()) + " columns, got " +
                           std::to_string(rec.fields.size()));
    }
    table.rows.push_back(std::move(rec));
  }
  if (!have_header) throw InputError(source, "", "empty file, expected a CSV header line");
  return table;
}

CsvTable read_csv_file(const std::filesystem::path& path) {
  return parse_csv(read_text_file(path), path.string());
}

}  // namespace tasc
