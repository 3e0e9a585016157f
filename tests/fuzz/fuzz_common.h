#pragma once
// What every fuzz target shares: the input as a file (the readers take paths, as users give
// them), and the rule that a reader may fail only with seedsim::InputError (or, where its header
// says so, std::invalid_argument): any other exception is a bug and aborts, so libFuzzer
// records the input.
#include <unistd.h>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/error.h"

namespace seedsim::fuzz {

/// A file in the temporary directory holding the input, one per process and extension.
inline std::filesystem::path as_file(const std::uint8_t* data, std::size_t size,
                                     const std::string& extension) {
  static const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::filesystem::path p =
      dir / ("seedsim-fuzz-" + std::to_string(static_cast<long>(::getpid())) + extension);
  std::ofstream(p, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

/// Runs `read`; an InputError is the expected way to refuse input, anything else aborts.
template <class F>
void expect_only_input_errors(F&& read) {
  try {
    read();
  } catch (const InputError& e) {
    if (e.file().empty() || std::string(e.what()).empty()) {
      std::fprintf(stderr, "InputError without a file or a message\n");
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not an InputError: %s\n", e.what());
    std::abort();
  }
}

}  // namespace seedsim::fuzz
