#pragma once
// Scenario configuration: layered TOML with provenance, so every value can say where it came
// from and every unknown key is refused with its file and line.
//
// Layers, lowest first (later layers may only change keys that an earlier layer defined):
//   1. the parameter set  scenarios/presets/<params>.toml   (materials and interactions)
//   2. the preset         scenarios/presets/<scenario>_<preset>.toml   (geometry, speeds, ...)
//      The preset and the parameter set together are the schema: they define every key.
//   3. the user's file    --config FILE     (only keys of 1-2; anything else is an error)
//   4. overrides          --set key=value   (same rule; the error names the key)
// The parameter set is named by the preset's `params` key, by the user's file, or by --params.
//
// Reading: the scenario reads each key once through the typed getters, which check ranges and
// report "file:line: key = value: must be > 0". finish() then refuses any key nobody read, so
// a preset cannot carry a stale key either.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <variant>
#include <vector>

namespace seedsim::scenario {

using Value = std::variant<bool, std::int64_t, double, std::string, std::vector<double>,
                           std::vector<std::string>>;

struct Entry {
  Value value;
  std::filesystem::path file;  ///< where the value was last set ("--set" for overrides)
  std::size_t line = 0;
  bool used = false;
};

/// Where presets and parameter sets live: $SEEDSIM_PRESETS or <source>/scenarios/presets.
std::filesystem::path presets_dir();
/// The shipped meshes and clumps: <source>/meshes.
std::filesystem::path meshes_dir();

class Config {
 public:
  /// Reads the layers above. `preset_file` is a path; `user_file` and `params` may be empty.
  static Config load(const std::filesystem::path& preset_file,
                     const std::filesystem::path& user_file = {}, const std::string& params = {},
                     const std::vector<std::string>& overrides = {});
  /// Preset of a scenario by name ("ci", "paper") or a path to a TOML file.
  static std::filesystem::path preset_path(const std::string& scenario, const std::string& preset);

  /// Adds a TOML file's keys. With `define` false, a key not already present is an error.
  void merge_file(const std::filesystem::path& file, bool define);
  /// "a.b=value": value as TOML (2.7, "text", true, [1, 2]); a bare word is taken as a string.
  void set_override(const std::string& assignment);

  bool has(const std::string& key) const { return entries_.count(key) != 0; }
  double number(const std::string& key);
  /// A number inside [lo, hi] (open ends when the flag says so); the error names the key.
  double number(const std::string& key, double lo, double hi, bool lo_open = false,
                bool hi_open = false);
  double positive(const std::string& key) { return number(key, 0.0, 1e300, true); }
  double non_negative(const std::string& key) { return number(key, 0.0, 1e300); }
  std::int64_t integer(const std::string& key, std::int64_t lo, std::int64_t hi);
  bool boolean(const std::string& key);
  std::string string(const std::string& key);
  /// A string that must be one of `choices`.
  std::string choice(const std::string& key, const std::vector<std::string>& choices);
  std::vector<double> numbers(const std::string& key);
  std::vector<std::string> strings(const std::string& key);
  /// Keys under "prefix." (direct children and deeper), sorted.
  std::vector<std::string> keys_under(const std::string& prefix) const;

  /// Throws InputError naming the file, line and key of the first key nobody read.
  void finish() const;
  /// "file:line" of a key (for messages).
  std::string where(const std::string& key) const;
  /// Every entry as "key = value" lines, sorted: the canonical text used for hashes and logs.
  std::string canonical(const std::string& prefix = {}) const;
  /// The name of the parameter set in use ("soil_25", or a path).
  const std::string& params_name() const { return params_; }

 private:
  Entry& get(const std::string& key);
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::map<std::string, Entry> entries_;
  std::string params_;
};

/// Text of a value as TOML would write it (numbers with round-trip precision).
std::string to_text(const Value& v);

}  // namespace seedsim::scenario
