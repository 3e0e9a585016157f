#pragma once
// One way to read a TOML file for every reader (scenario and parameter files, clump files,
// recording-set manifests, diagnosis models and twin specifications, the rig's file): a syntax
// error becomes an InputError naming the file, the line and the column, with toml++'s
// description and, when the line holds a decimal comma, a hint saying so.
#include <toml++/toml.h>

#include <filesystem>
#include <string>

#include "common/error.h"
#include "common/input_text.h"

namespace seedsim {

/// `prefix` goes before toml++'s description (e.g. "not valid TOML: ").
inline toml::table parse_toml_file(const std::filesystem::path& file,
                                   const std::string& prefix = "") {
  try {
    return toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    const std::size_t line = e.source().begin.line;
    throw InputError(
        file, line, e.source().begin.column,
        prefix + std::string(e.description()) + decimal_comma_hint(file_line(file, line)));
  }
}

/// `text` as a TOML basic string: in double quotes, with '"' and '\\' escaped.
inline std::string toml_quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace seedsim
