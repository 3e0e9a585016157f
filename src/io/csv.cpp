#include "io/csv.h"

#include <charconv>
#include <cmath>
#include <stdexcept>

#include "common/error.h"

namespace seedsim::io {

std::string format_double(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string csv_escape(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

CsvWriter::CsvWriter(std::filesystem::path path, std::vector<std::string> columns,
                     const std::vector<std::string>& comments)
    : path_(std::move(path)), columns_(columns.size()) {
  if (columns.empty()) throw std::invalid_argument("CsvWriter: no columns for " + path_.string());
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) throw InputError(path_, "cannot create the CSV file");
  for (const auto& comment : comments) {
    // A comment with line breaks stays a comment on every line.
    std::size_t start = 0;
    for (;;) {
      const std::size_t end = comment.find('\n', start);
      out_ << "# " << comment.substr(start, end - start) << '\n';
      if (end == std::string::npos) break;
      start = end + 1;
    }
  }
  for (std::size_t i = 0; i < columns.size(); ++i) out_ << (i ? "," : "") << csv_escape(columns[i]);
  out_ << '\n';
  if (!out_) throw InputError(path_, "cannot write the CSV file");
}

void CsvWriter::row(const std::vector<Cell>& cells) {
  if (cells.size() != columns_)
    throw std::invalid_argument(path_.string() + ": CSV row has " + std::to_string(cells.size()) +
                                " cells, the header has " + std::to_string(columns_));
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i) line += ',';
    if (const auto* d = std::get_if<double>(&cells[i]))
      line += format_double(*d);
    else if (const auto* n = std::get_if<std::int64_t>(&cells[i]))
      line += std::to_string(*n);
    else
      line += csv_escape(std::get<std::string>(cells[i]));
  }
  line += '\n';
  out_ << line;
  if (!out_) throw InputError(path_, "cannot write the CSV file");
}

void CsvWriter::row(std::initializer_list<double> values) {
  row(std::vector<Cell>(values.begin(), values.end()));
}

void CsvWriter::close() {
  if (!out_.is_open()) return;
  out_.close();
  if (!out_) throw InputError(path_, "cannot finish writing the CSV file");
}

CsvWriter::~CsvWriter() {
  if (out_.is_open()) out_.close();  // errors are reported by close() only
}

}  // namespace seedsim::io
