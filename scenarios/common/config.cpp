#include "config.h"

#include <toml++/toml.h>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "common/error.h"
#include "common/input_text.h"
#include "common/toml_file.h"
#include "io/csv.h"

namespace seedsim::scenario {

std::filesystem::path presets_dir() {
  if (const char* env = std::getenv("SEEDSIM_PRESETS"); env && *env) return env;
  return std::filesystem::path(SEEDSIM_SOURCE_DIR) / "scenarios" / "presets";
}

std::filesystem::path meshes_dir() {
  return std::filesystem::path(SEEDSIM_SOURCE_DIR) / "meshes";
}

std::string to_text(const Value& v) {
  struct V {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return io::format_double(d); }
    std::string operator()(const std::string& s) const { return "\"" + s + "\""; }
    std::string operator()(const std::vector<double>& a) const {
      std::string s = "[";
      for (std::size_t k = 0; k < a.size(); ++k) s += (k ? ", " : "") + io::format_double(a[k]);
      return s + "]";
    }
    std::string operator()(const std::vector<std::string>& a) const {
      std::string s = "[";
      for (std::size_t k = 0; k < a.size(); ++k) s += (k ? ", \"" : "\"") + a[k] + "\"";
      return s + "]";
    }
  };
  return std::visit(V{}, v);
}

namespace {

Value to_value(const toml::node& n, const std::filesystem::path& file, const std::string& key) {
  const std::size_t line = n.source().begin.line;
  if (auto b = n.value_exact<bool>()) return *b;
  if (auto i = n.value_exact<std::int64_t>()) return *i;
  if (auto d = n.value_exact<double>()) return *d;
  if (auto s = n.value_exact<std::string>()) return *s;
  if (const toml::array* a = n.as_array()) {
    if (a->empty()) return std::vector<double>{};
    if (a->front().is_string()) {
      std::vector<std::string> out;
      for (const toml::node& e : *a) {
        auto s = e.value_exact<std::string>();
        if (!s)
          throw InputError(file, line, "key '" + key + "': mixed array (all strings expected)");
        out.push_back(*s);
      }
      return out;
    }
    std::vector<double> out;
    for (const toml::node& e : *a) {
      auto d = e.value<double>();
      if (!d || !(e.is_integer() || e.is_floating_point()))
        throw InputError(file, line, "key '" + key + "': array of numbers or of strings expected");
      out.push_back(*d);
    }
    return out;
  }
  throw InputError(file, line,
                   "key '" + key + "': unsupported value type (dates, tables in arrays)");
}

void flatten(const toml::table& t, const std::string& prefix, const std::filesystem::path& file,
             std::vector<std::pair<std::string, Entry>>& out) {
  for (auto&& [k, node] : t) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const toml::table* sub = node.as_table()) {
      flatten(*sub, key, file, out);
    } else {
      Entry e;
      e.value = to_value(node, file, key);
      e.file = file;
      e.line = node.source().begin.line;
      out.emplace_back(key, std::move(e));
    }
  }
}

toml::table parse(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) throw InputError(file, "no such file");
  return parse_toml_file(file);
}

bool same_kind(const Value& a, const Value& b) {
  const auto numeric = [](const Value& v) {
    return std::holds_alternative<double>(v) || std::holds_alternative<std::int64_t>(v);
  };
  if (numeric(a) && numeric(b)) return true;
  if (std::holds_alternative<std::vector<double>>(a) &&
      std::holds_alternative<std::vector<std::string>>(b))
    return std::get<std::vector<double>>(a).empty();
  if (std::holds_alternative<std::vector<std::string>>(a) &&
      std::holds_alternative<std::vector<double>>(b))
    return std::get<std::vector<double>>(b).empty();
  return a.index() == b.index();
}

const char* kind_name(const Value& v) {
  static const char* names[] = {"a boolean", "an integer",          "a number",
                                "a string",  "an array of numbers", "an array of strings"};
  return names[v.index()];
}

}  // namespace

std::filesystem::path Config::preset_path(const std::string& scenario, const std::string& preset) {
  if (preset.find('/') != std::string::npos || preset.ends_with(".toml")) return preset;
  return presets_dir() / (scenario + "_" + preset + ".toml");
}

Config Config::load(const std::filesystem::path& preset_file,
                    const std::filesystem::path& user_file, const std::string& params,
                    const std::vector<std::string>& overrides) {
  // Which parameter set: --params, else the user's file, else the preset.
  std::string name = params;
  const auto params_of = [](const std::filesystem::path& f) -> std::string {
    const toml::table t = parse(f);
    if (const toml::node* n = t.get("params")) {
      if (auto s = n->value_exact<std::string>()) return *s;
      throw InputError(f, n->source().begin.line, "key 'params': a string expected");
    }
    return {};
  };
  if (name.empty() && !user_file.empty()) name = params_of(user_file);
  if (name.empty()) name = params_of(preset_file);
  if (name.empty())
    throw InputError(preset_file, "no 'params' key naming the parameter set (e.g. \"soil_25\")");
  Config c;
  c.params_ = name;
  const std::filesystem::path set_file =
      (name.find('/') != std::string::npos || name.ends_with(".toml"))
          ? std::filesystem::path(name)
          : presets_dir() / (name + ".toml");
  c.merge_file(set_file, true);
  c.merge_file(preset_file, true);
  if (!user_file.empty()) c.merge_file(user_file, false);
  for (const std::string& o : overrides) c.set_override(o);
  // `params` has been acted upon above; record the name actually used.
  if (c.has("params")) {
    c.entries_["params"].value = name;
    c.entries_["params"].used = true;
  }
  return c;
}

void Config::merge_file(const std::filesystem::path& file, bool define) {
  const toml::table t = parse(file);
  std::vector<std::pair<std::string, Entry>> flat;
  flatten(t, "", file, flat);
  for (auto& [key, e] : flat) {
    auto it = entries_.find(key);
    if (it == entries_.end()) {
      if (!define && key != "params") throw InputError(file, e.line, "unknown key '" + key + "'");
      entries_.emplace(key, std::move(e));
      continue;
    }
    if (!same_kind(it->second.value, e.value))
      throw InputError(file, e.line,
                       "key '" + key + "': " + kind_name(it->second.value) + " expected (as in " +
                           it->second.file.filename().string() + ":" +
                           std::to_string(it->second.line) + ")");
    it->second = std::move(e);
  }
}

void Config::set_override(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set", "'" + assignment + "': expected key=value");
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  auto it = entries_.find(key);
  if (it == entries_.end()) throw InputError("--set", "unknown key '" + key + "'");
  Value v;
  try {
    const toml::table t = toml::parse("v = " + text);
    std::vector<std::pair<std::string, Entry>> flat;
    flatten(t, "", "--set", flat);
    if (flat.size() != 1) throw InputError("--set", "key '" + key + "': one value expected");
    v = flat.front().second.value;
  } catch (const toml::parse_error&) {
    v = text;  // a bare word: a string
  }
  if (!same_kind(it->second.value, v))
    throw InputError(
        "--set", "key '" + key + "' = " + text + ": " + kind_name(it->second.value) + " expected");
  it->second.value = v;
  it->second.file = "--set";
  it->second.line = 0;
}

Entry& Config::get(const std::string& key) {
  auto it = entries_.find(key);
  if (it == entries_.end())
    throw InputError("configuration",
                     "missing key '" + key + "' (not in the preset or parameter set)");
  it->second.used = true;
  return it->second;
}

void Config::fail(const std::string& key, const std::string& what) const {
  const Entry& e = entries_.at(key);
  throw InputError(e.file, e.line, "key '" + key + "' = " + to_text(e.value) + ": " + what);
}

std::string Config::where(const std::string& key) const {
  const Entry& e = entries_.at(key);
  return e.file.string() + (e.line ? ":" + std::to_string(e.line) : std::string());
}

double Config::number(const std::string& key) {
  const Entry& e = get(key);
  if (auto d = std::get_if<double>(&e.value)) {
    // TOML spells nan and inf; no key of ours means either (a NaN would pass every range).
    if (!std::isfinite(*d)) fail(key, "a finite number expected");
    return *d;
  }
  if (auto i = std::get_if<std::int64_t>(&e.value)) return static_cast<double>(*i);
  fail(key, "a number expected");
}

double Config::number(const std::string& key, double lo, double hi, bool lo_open, bool hi_open) {
  const double v = number(key);
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (!ok) {
    std::ostringstream s;
    s << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
    if (hi >= 1e300)
      s.str(std::string(lo_open ? "must be > " : "must be >= ") + io::format_double(lo));
    fail(key, s.str());
  }
  return v;
}

std::int64_t Config::integer(const std::string& key, std::int64_t lo, std::int64_t hi) {
  const Entry& e = get(key);
  const auto i = std::get_if<std::int64_t>(&e.value);
  if (!i) fail(key, "an integer expected");
  if (*i < lo || *i > hi)
    fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return *i;
}

bool Config::boolean(const std::string& key) {
  const Entry& e = get(key);
  if (auto b = std::get_if<bool>(&e.value)) return *b;
  fail(key, "true or false expected");
}

std::string Config::string(const std::string& key) {
  const Entry& e = get(key);
  if (auto s = std::get_if<std::string>(&e.value)) return *s;
  fail(key, "a string expected");
}

std::string Config::choice(const std::string& key, const std::vector<std::string>& choices) {
  const std::string s = string(key);
  for (const std::string& c : choices)
    if (s == c) return s;
  std::string list;
  for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
  fail(key, "one of " + list + " expected");
}

std::vector<double> Config::numbers(const std::string& key) {
  const Entry& e = get(key);
  if (auto a = std::get_if<std::vector<double>>(&e.value)) {
    for (const double v : *a)
      if (!std::isfinite(v)) fail(key, "an array of finite numbers expected");
    return *a;
  }
  fail(key, "an array of numbers expected");
}

std::vector<std::string> Config::strings(const std::string& key) {
  const Entry& e = get(key);
  if (auto a = std::get_if<std::vector<std::string>>(&e.value)) return *a;
  if (auto a = std::get_if<std::vector<double>>(&e.value); a && a->empty()) return {};
  fail(key, "an array of strings expected");
}

std::vector<std::string> Config::keys_under(const std::string& prefix) const {
  std::vector<std::string> out;
  const std::string p = prefix + ".";
  for (const auto& [k, e] : entries_)
    if (k.rfind(p, 0) == 0) out.push_back(k);
  return out;
}

void Config::finish() const {
  for (const auto& [k, e] : entries_)
    if (!e.used) throw InputError(e.file, e.line, "unknown key '" + k + "' (nothing reads it)");
}

std::string Config::canonical(const std::string& prefix) const {
  std::string s;
  for (const auto& [k, e] : entries_) {
    if (!prefix.empty() && k.rfind(prefix, 0) != 0) continue;
    s += k + " = " + to_text(e.value) + "\n";
  }
  return s;
}

}  // namespace seedsim::scenario
