#pragma once
// Helpers of the sweep and calibrate tests: the executables under test, a scratch directory
// per test, and running a command with its output in a file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace sweep_test {

/// A fresh directory under the build tree for the current test.
inline std::filesystem::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path d = std::filesystem::path(SEEDSIM_TEST_SCRATCH) /
                                  (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// Runs argv with stdout+stderr to `log`; returns the exit status (-1 if it did not exit).
inline int run(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  std::string cmd;
  for (const auto& a : argv) cmd += quote(a) + " ";
  cmd += "> " + quote(log.string()) + " 2>&1";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

inline std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A design CSV (doe's format) written by hand: `rows` of actual values.
inline void write_design(const std::filesystem::path& file,
                         const std::vector<std::tuple<std::string, std::string, double, double>>& f,
                         const std::vector<std::vector<double>>& rows) {
  std::ofstream o(file);
  o << "# seedsim design v1\n# kind: custom\n# coded_limit: 1\n# seed: none\n";
  for (const auto& [name, unit, lo, hi] : f)
    o << "# factor: " << name << " low=" << lo << " high=" << hi << "\n";
  o << "run,std_order,point";
  for (const auto& [name, unit, lo, hi] : f) o << "," << name << " [" << unit << "]";
  o << "\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    o << i + 1 << "," << i + 1 << ",screening";
    for (double v : rows[i]) o << "," << v;
    o << "\n";
  }
}

}  // namespace sweep_test
