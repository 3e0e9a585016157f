#pragma once
// Small helpers the readers share to say *why* a line of text did not parse: files exported
// under a locale that writes decimal commas ("0,5"), and the UTF-8 byte-order mark that
// spreadsheet programs put in front of a CSV. Header-only, standard library only, so every
// reader (and its fuzz target) can use it without a new dependency.
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace seedsim {

inline constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

/// `text` without a leading UTF-8 byte-order mark.
inline std::string_view strip_bom(std::string_view text) {
  return text.substr(0, kUtf8Bom.size()) == kUtf8Bom ? text.substr(kUtf8Bom.size()) : text;
}

/// 1-based column of the first decimal comma in `line` (a digit, a comma, a digit with no
/// space around: "0,5"), 0 when there is none.
inline std::size_t find_decimal_comma(std::string_view line) {
  const auto digit = [](char c) { return c >= '0' && c <= '9'; };
  for (std::size_t i = 1; i + 1 < line.size(); ++i)
    if (line[i] == ',' && digit(line[i - 1]) && digit(line[i + 1])) return i + 1;
  return 0;
}

/// Line `n` (1-based) of a file without its line end; empty when the file has fewer lines.
inline std::string file_line(const std::filesystem::path& file, std::size_t n) {
  std::ifstream in(file, std::ios::binary);
  std::string line;
  for (std::size_t k = 0; k < n && std::getline(in, line); ++k) {
    if (k + 1 == n) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
  }
  return {};
}

/// " (a decimal comma? ...)" when `line` holds one, else "": appended to a parse error.
inline std::string decimal_comma_hint(std::string_view line) {
  const std::size_t col = find_decimal_comma(line);
  if (col == 0) return {};
  return " (a decimal comma at column " + std::to_string(col) +
         "? numbers are written with a '.', e.g. 0.5)";
}

}  // namespace seedsim
