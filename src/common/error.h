#pragma once
// One error type for every reader of user input (TOML, CSV, meshes, clump and design files), so
// that a bad file always produces one sentence naming the file, the line (and column where it
// applies) and what was expected. Callers print what() and exit non-zero; nothing is half-read.
#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace seedsim {

class InputError : public std::runtime_error {
 public:
  InputError(const std::filesystem::path& file, std::size_t line, std::size_t column,
             const std::string& what)
      : std::runtime_error(format(file, line, column, what)),
        file_(file),
        line_(line),
        column_(column) {}
  InputError(const std::filesystem::path& file, std::size_t line, const std::string& what)
      : InputError(file, line, 0, what) {}
  InputError(const std::filesystem::path& file, const std::string& what)
      : InputError(file, 0, 0, what) {}

  const std::filesystem::path& file() const { return file_; }
  std::size_t line() const { return line_; }      ///< 1-based; 0 when not about one line
  std::size_t column() const { return column_; }  ///< 1-based; 0 when not about one column

 private:
  static std::string format(const std::filesystem::path& file, std::size_t line, std::size_t column,
                            const std::string& what) {
    // Built by append(), not operator+ chains: GCC 12 raises a false -Wrestrict on those.
    std::string s = file.string();
    if (line > 0) s.append(":").append(std::to_string(line));
    if (column > 0) s.append(":").append(std::to_string(column));
    s.append(": ").append(what);
    return s;
  }

  std::filesystem::path file_;
  std::size_t line_;
  std::size_t column_;
};

/// An impossible parameter value (negative modulus, restitution outside (0, 1], ...). The
/// message names the parameter by its full key, e.g. "seed_soil.restitution".
class ParameterError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace seedsim
