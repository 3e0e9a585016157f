#pragma once
// A CSV table writer for results that people open in spreadsheets and scripts: one header
// line, optional "# ..." comment lines before it, numbers written with std::to_chars (locale
// independent, shortest text that reads back to the same double), so a table round-trips.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>
#include <variant>
#include <vector>

namespace seedsim::io {

class CsvWriter {
 public:
  using Cell = std::variant<double, std::int64_t, std::string>;

  /// Opens (truncates) the file; throws seedsim::InputError naming it when it cannot.
  CsvWriter(std::filesystem::path path, std::vector<std::string> columns,
            const std::vector<std::string>& comments = {});
  /// Writes one row; throws std::invalid_argument unless it has one cell per column.
  void row(const std::vector<Cell>& cells);
  void row(std::initializer_list<double> values);
  /// Flushes and closes; throws naming the file when the data did not reach it.
  void close();
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::size_t columns_;
  std::ofstream out_;
};

/// Shortest round-trip text of a double ("nan", "inf", "-inf" for the non-finite).
std::string format_double(double value);
/// A cell quoted when it holds a comma, quote or line break (RFC 4180).
std::string csv_escape(const std::string& text);

}  // namespace seedsim::io
