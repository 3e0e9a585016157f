#include "calibration/design_csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <istream>
#include <map>
#include <ostream>
#include <sstream>

#include "common/error.h"
#include "common/input_text.h"

namespace seedsim::calibration {

const std::vector<std::string>& known_units() {
  static const std::vector<std::string> units = {
      "-",   "1",   "%",     "deg",   "rad",    "m",    "mm",    "um",  "s",  "ms", "kg",
      "g",   "N",   "mN",    "gf",    "Pa",     "kPa",  "MPa",   "GPa", "J",  "mJ", "J/m^2",
      "N/m", "m/s", "m/s^2", "rad/s", "kg/m^3", "Pa.s", "N.s/m", "1/s", "Hz", "K",  "degC"};
  return units;
}

bool is_known_unit(std::string_view unit) {
  const auto& u = known_units();
  return std::find(u.begin(), u.end(), unit) != u.end();
}

namespace {

std::string format_number(double v) {
  if (std::isnan(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return std::string(s.substr(b, e - b + 1));
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, sep)) cells.push_back(trim(cell));
  if (!line.empty() && line.back() == sep) cells.emplace_back();
  return cells;
}

bool parse_double(const std::string& s, double& v) {
  if (s.empty()) return false;
  const char* first = s.data();
  if (*first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(v);
}

bool valid_name(std::string_view n) {
  if (n.empty()) return false;
  return std::all_of(n.begin(), n.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.';
  });
}

struct FactorDecl {
  double low = 0.0;
  double high = 0.0;
  bool dummy = false;
  std::size_t line = 0;
};

}  // namespace

void write_design_csv(const Design& design, std::ostream& out) {
  out << "# seedsim design v1\n";
  out << "# kind: " << design.kind() << "\n";
  out << "# coded_limit: " << format_number(design.coded_limit()) << "\n";
  out << "# seed: " << (design.seed() ? std::to_string(*design.seed()) : std::string("none"))
      << "\n";
  for (const Factor& f : design.factors()) {
    out << "# factor: " << f.name << " low=" << format_number(f.low)
        << " high=" << format_number(f.high) << (f.dummy ? " dummy" : "") << "\n";
  }
  out << "run,std_order,point";
  for (const Factor& f : design.factors()) out << "," << f.name << " [" << f.unit << "]";
  for (const Response& r : design.responses()) out << "," << r.name << " [" << r.unit << "]";
  out << "\n";
  const Eigen::MatrixXd a = design.actual();
  for (std::size_t i = 0; i < design.run_count(); ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    out << (i + 1) << "," << design.std_order()[i] << "," << to_string(design.point_types()[i]);
    for (Eigen::Index j = 0; j < a.cols(); ++j) out << "," << format_number(a(ii, j));
    for (const Response& r : design.responses()) out << "," << format_number(r.values(ii));
    out << "\n";
  }
}

void write_design_csv(const Design& design, const std::filesystem::path& file) {
  std::ofstream out(file);
  if (!out) throw InputError(file, "cannot open the file for writing");
  write_design_csv(design, out);
  if (!out) throw InputError(file, "write failed");
}

Design parse_design_csv(std::istream& in, const std::filesystem::path& source) {
  std::string kind = "user";
  double coded_limit = 1.0;
  std::optional<std::uint64_t> seed;
  std::vector<std::pair<std::string, FactorDecl>> decls;

  std::string line;
  std::size_t line_no = 0;
  bool have_header = false;
  std::vector<std::string> header;
  // Per header column: factor index (into decls), or -1 for a response.
  std::vector<long> column_factor;
  std::vector<std::string> column_unit;
  std::vector<std::vector<double>> factor_values;  // [factor][run], actual
  std::vector<std::vector<double>> response_values;
  std::vector<std::size_t> std_order;
  std::vector<PointType> types;

  std::vector<std::string> metadata_seen;  // kind, coded_limit, seed: once each
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1) line = std::string(strip_bom(line));  // spreadsheets write a UTF-8 BOM
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty()) continue;
    if (!have_header && line[0] == '#') {
      const std::string body = trim(std::string_view(line).substr(1));
      const auto colon = body.find(':');
      if (colon == std::string::npos) continue;  // free comment, e.g. "seedsim design v1"
      const std::string key = trim(std::string_view(body).substr(0, colon));
      const std::string value = trim(std::string_view(body).substr(colon + 1));
      if (key == "kind" || key == "coded_limit" || key == "seed") {
        if (std::find(metadata_seen.begin(), metadata_seen.end(), key) != metadata_seen.end())
          throw InputError(source, line_no, "'" + key + "' is given twice");
        metadata_seen.push_back(key);
      }
      if (key == "kind") {
        kind = value;
      } else if (key == "coded_limit") {
        if (!parse_double(value, coded_limit) || !(coded_limit > 0.0)) {
          throw InputError(source, line_no,
                           "coded_limit must be a positive number, got '" + value + "'");
        }
      } else if (key == "seed") {
        if (value != "none") {
          std::uint64_t s = 0;
          const auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), s);
          if (ec != std::errc() || p != value.data() + value.size()) {
            throw InputError(source, line_no,
                             "seed must be a non-negative integer or 'none', got '" + value + "'");
          }
          seed = s;
        }
      } else if (key == "factor") {
        std::istringstream ss(value);
        std::string name, word;
        ss >> name;
        if (!valid_name(name)) {
          throw InputError(
              source, line_no,
              "a factor line reads 'factor: <name> low=<x> high=<y> [dummy]'; bad name '" + name +
                  "'");
        }
        FactorDecl d;
        d.line = line_no;
        bool have_low = false, have_high = false;
        while (ss >> word) {
          if (word == "dummy") {
            d.dummy = true;
          } else if (word.rfind("low=", 0) == 0 && parse_double(word.substr(4), d.low)) {
            have_low = true;
          } else if (word.rfind("high=", 0) == 0 && parse_double(word.substr(5), d.high)) {
            have_high = true;
          } else {
            throw InputError(source, line_no,
                             "factor '" + name + "': cannot read '" + word +
                                 "' (expected low=<number>, high=<number> or dummy)" +
                                 decimal_comma_hint(word));
          }
        }
        if (!have_low || !have_high) {
          throw InputError(source, line_no, "factor '" + name + "' needs both low= and high=");
        }
        if (!(d.low < d.high)) {
          throw InputError(source, line_no, "factor '" + name + "' needs low < high");
        }
        for (const auto& [n, _] : decls) {
          if (n == name)
            throw InputError(source, line_no, "factor '" + name + "' is declared twice");
        }
        decls.emplace_back(name, d);
      }
      continue;
    }
    const std::vector<std::string> cells = split(line, ',');
    if (!have_header) {
      have_header = true;
      header = cells;
      if (header.size() < 4 || header[0] != "run" || header[1] != "std_order" ||
          header[2] != "point") {
        throw InputError(
            source, line_no,
            "the header must start with run,std_order,point and name at least one factor" +
                std::string(line.find(';') != std::string::npos
                                ? " (the columns are separated by ';': the file must use ',' "
                                  "and a '.' for decimals)"
                                : ""));
      }
      if (decls.empty())
        throw InputError(source, line_no, "no '# factor:' lines before the header");
      column_factor.assign(header.size(), -2);
      column_unit.assign(header.size(), "");
      factor_values.assign(decls.size(), {});
      std::vector<bool> seen(decls.size(), false);
      for (std::size_t c = 3; c < header.size(); ++c) {
        const std::string& h = header[c];
        const auto open = h.find('[');
        const auto close = h.rfind(']');
        if (open == std::string::npos || close == std::string::npos || close < open ||
            close + 1 != h.size()) {
          throw InputError(source, line_no, c + 1, "column '" + h + "' must read 'name [unit]'");
        }
        const std::string name = trim(std::string_view(h).substr(0, open));
        const std::string unit = trim(std::string_view(h).substr(open + 1, close - open - 1));
        if (!valid_name(name))
          throw InputError(source, line_no, c + 1, "bad column name '" + name + "'");
        if (!is_known_unit(unit)) {
          std::string list;
          for (const auto& u : known_units()) list += (list.empty() ? "" : " ") + u;
          throw InputError(
              source, line_no, c + 1,
              "unknown unit '" + unit + "' for column '" + name + "' (known: " + list + ")");
        }
        column_unit[c] = unit;
        column_factor[c] = -1;
        for (std::size_t f = 0; f < decls.size(); ++f) {
          if (decls[f].first == name) {
            if (seen[f])
              throw InputError(source, line_no, c + 1, "column '" + name + "' appears twice");
            seen[f] = true;
            column_factor[c] = static_cast<long>(f);
          }
        }
        if (column_factor[c] == -1) {
          for (std::size_t c2 = 3; c2 < c; ++c2) {
            if (column_factor[c2] == -1 &&
                header[c2].substr(0, header[c2].find('[')) == h.substr(0, open)) {
              throw InputError(source, line_no, c + 1,
                               "response column '" + name + "' appears twice");
            }
          }
          response_values.emplace_back();
        }
      }
      for (std::size_t f = 0; f < decls.size(); ++f) {
        if (!seen[f]) {
          throw InputError(source, line_no,
                           "factor '" + decls[f].first + "' (declared on line " +
                               std::to_string(decls[f].second.line) + ") has no column");
        }
      }
      continue;
    }
    if (cells.size() != header.size()) {
      throw InputError(source, line_no,
                       "expected " + std::to_string(header.size()) + " columns, found " +
                           std::to_string(cells.size()) +
                           (cells.size() > header.size() && find_decimal_comma(line) > 0
                                ? " (a decimal comma splits a number into two cells: write "
                                  "0.5, not 0,5)"
                                : ""));
    }
    std::uint64_t so = 0;
    {
      const std::string& s = cells[1];
      const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), so);
      if (ec != std::errc() || p != s.data() + s.size() || so == 0) {
        throw InputError(source, line_no, 2,
                         "std_order must be a positive integer, got '" + s + "'");
      }
    }
    std_order.push_back(static_cast<std::size_t>(so));
    const auto pt = point_type_from_string(cells[2]);
    if (!pt) {
      throw InputError(
          source, line_no, 3,
          "point must be factorial, axial, centre, edge or screening, got '" + cells[2] + "'");
    }
    types.push_back(*pt);
    std::size_t r = 0;
    for (std::size_t c = 3; c < cells.size(); ++c) {
      double v = std::nan("");
      const std::string& s = cells[c];
      const bool missing = s.empty() || s == "NA" || s == "na";
      if (column_factor[c] >= 0) {
        if (!parse_double(s, v)) {
          throw InputError(source, line_no, c + 1,
                           "factor '" + header[c] + "' needs a number, got '" + s + "'");
        }
        factor_values[static_cast<std::size_t>(column_factor[c])].push_back(v);
      } else {
        if (!missing && !parse_double(s, v)) {
          throw InputError(
              source, line_no, c + 1,
              "response '" + header[c] + "' needs a number (or empty/NA), got '" + s + "'");
        }
        response_values[r++].push_back(v);
      }
    }
  }
  if (!have_header) throw InputError(source, line_no, "no header line (run,std_order,point,...)");
  const std::size_t n = std_order.size();
  if (n == 0) throw InputError(source, line_no, "the design has no runs");
  {
    std::vector<std::size_t> sorted = std_order;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
      throw InputError(source, "two runs share one std_order value");
    }
  }

  std::vector<Factor> factors;
  std::vector<std::size_t> factor_column(decls.size());
  for (std::size_t c = 3; c < header.size(); ++c) {
    if (column_factor[c] >= 0) factor_column[static_cast<std::size_t>(column_factor[c])] = c;
  }
  for (std::size_t f = 0; f < decls.size(); ++f) {
    factors.push_back(Factor{decls[f].first, column_unit[factor_column[f]], decls[f].second.low,
                             decls[f].second.high, decls[f].second.dummy});
  }
  Eigen::MatrixXd coded(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(factors.size()));
  for (std::size_t f = 0; f < factors.size(); ++f) {
    const double mid = 0.5 * (factors[f].low + factors[f].high);
    const double half = 0.5 * (factors[f].high - factors[f].low);
    for (std::size_t i = 0; i < n; ++i) {
      coded(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(f)) =
          (factor_values[f][i] - mid) / half * coded_limit;
    }
  }
  Design d(kind, std::move(factors), std::move(coded), std::move(types), coded_limit);
  d.set_std_order(std::move(std_order), seed);
  std::size_t r = 0;
  for (std::size_t c = 3; c < header.size(); ++c) {
    if (column_factor[c] != -1) continue;
    const std::string& h = header[c];
    Eigen::VectorXd v =
        Eigen::Map<const Eigen::VectorXd>(response_values[r].data(), static_cast<Eigen::Index>(n));
    d.set_response(Response{trim(std::string_view(h).substr(0, h.find('['))), column_unit[c], v});
    ++r;
  }
  return d;
}

Design read_design_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot open the design file");
  return parse_design_csv(in, file);
}

}  // namespace seedsim::calibration
