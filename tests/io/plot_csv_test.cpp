// PNG plots (valid file of the requested size, not blank) and CSV tables (round trip).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>

#include "common/error.h"
#include "io/csv.h"
#include "io/plot.h"
#include "test_frames.h"

// fontconfig (used by cairo's toy font API) keeps its font caches for the life of the process
// and never frees them; LeakSanitizer would report them at exit. They are not our leaks.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libfontconfig.so\n";
}

namespace seedsim::io {
namespace {

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<unsigned char> slurp(const std::filesystem::path& p) {
  const std::string s = read_text(p);
  return {s.begin(), s.end()};
}

std::uint32_t be32(const std::vector<unsigned char>& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
         (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]};
}

// PNG signature, IHDR first with the size; returns the IDAT byte count.
std::size_t check_png(const std::filesystem::path& p, std::uint32_t w, std::uint32_t h) {
  const auto b = slurp(p);
  const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  EXPECT_GT(b.size(), 33u);
  if (b.size() <= 33) return 0;
  EXPECT_TRUE(std::equal(signature, signature + 8, b.begin()));
  EXPECT_EQ(std::string(b.begin() + 12, b.begin() + 16), "IHDR");
  EXPECT_EQ(be32(b, 16), w);
  EXPECT_EQ(be32(b, 20), h);
  std::size_t idat = 0;
  for (std::size_t at = 8; at + 8 <= b.size();) {
    const std::uint32_t len = be32(b, at);
    if (std::string(b.begin() + static_cast<long>(at) + 4, b.begin() + static_cast<long>(at) + 8) ==
        "IDAT")
      idat += len;
    at += 12 + len;
  }
  return idat;
}

PlotSpec sample_spec() {
  PlotSpec spec;
  spec.title = "Seed drop: kinetic energy";
  spec.x_label = "time (s)";
  spec.y_label = "energy (J)";
  Series a{"kinetic", {}, {}, Series::Style::Line};
  Series b{"dissipated", {}, {}, Series::Style::LinePoints};
  for (int i = 0; i <= 50; ++i) {
    const double t = 0.002 * i;
    a.x.push_back(t);
    a.y.push_back(1e-3 * std::exp(-30 * t) * std::abs(std::cos(60 * t)));
    b.x.push_back(t);
    b.y.push_back(1e-3 * (1 - std::exp(-30 * t)));
  }
  spec.series = {a, b};
  return spec;
}

TEST(Plot, NiceTicks) {
  EXPECT_EQ(nice_ticks(0, 1), (std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1}));
  const auto t = nice_ticks(-3.7, 12.2);
  ASSERT_GE(t.size(), 3u);
  EXPECT_EQ(t[1] - t[0], 2.0);
  EXPECT_EQ(t.front(), -2.0);
  EXPECT_EQ(t.back(), 12.0);
  for (const double v : nice_ticks(1e-7, 9.3e-6)) EXPECT_GE(v, 1e-7 * 0.999);
}

TEST(Plot, WritesPngOfRequestedSizeAndNotBlank) {
  test::TempDir dir("plot");
  PlotSpec spec = sample_spec();
  spec.width = 640;
  spec.height = 400;
  write_plot_png(dir / "energy.png", spec);
  const std::size_t idat = check_png(dir / "energy.png", 640, 400);
  // A blank white image compresses to a few hundred bytes; text, lines and ticks do not.
  PlotSpec blank;
  blank.width = 640;
  blank.height = 400;
  write_plot_png(dir / "blank.png", blank);
  const std::size_t blank_idat = check_png(dir / "blank.png", 640, 400);
  EXPECT_GT(idat, 4 * blank_idat);
  EXPECT_GT(idat, 5000u);
}

TEST(Plot, LogAxesAndPanels) {
  test::TempDir dir("panels");
  PlotSpec log_spec = sample_spec();
  log_spec.log_y = true;
  log_spec.title = "log y";
  PlotSpec ranged = sample_spec();
  ranged.x_range = std::pair{0.0, 0.05};
  ranged.y_range = std::pair{0.0, 1.2e-3};
  ranged.title = "ranged";
  PlotSpec scatter = sample_spec();
  scatter.series[0].style = Series::Style::Points;
  scatter.log_x = true;
  scatter.title = "log x points";
  for (auto* s : {&log_spec, &ranged, &scatter}) {
    s->width = 500;
    s->height = 350;
  }
  write_plots_png(dir / "panels.png", {log_spec, ranged, scatter}, 2);
  check_png(dir / "panels.png", 1000, 700);
  if (const char* keep = std::getenv("SEEDSIM_KEEP_PLOTS")) {
    std::filesystem::copy_file(dir / "panels.png", std::filesystem::path(keep) / "panels.png",
                               std::filesystem::copy_options::overwrite_existing);
    PlotSpec big = sample_spec();
    write_plot_png(std::filesystem::path(keep) / "single.png", big);
  }
}

TEST(Plot, ErrorsNameTheFile) {
  EXPECT_THROW(write_plot_png("/nonexistent_seedsim_dir/p.png", sample_spec()), InputError);
  try {
    write_plot_png("/nonexistent_seedsim_dir/p.png", sample_spec());
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_seedsim_dir/p.png"), std::string::npos);
  }
  PlotSpec bad = sample_spec();
  bad.series[0].y.pop_back();
  test::TempDir dir("plot_bad");
  EXPECT_THROW(write_plot_png(dir / "bad.png", bad), std::invalid_argument);
}

TEST(Csv, HeaderCommentsAndRoundTrip) {
  test::TempDir dir("csv");
  const double tricky = 0.1 + 0.2;  // 0.30000000000000004: needs 17 digits
  {
    CsvWriter csv(dir / "t.csv", {"time_s", "label", "count"}, {"seedsim test", "two\nlines"});
    csv.row({CsvWriter::Cell{tricky}, CsvWriter::Cell{std::string("a,b \"q\"")},
             CsvWriter::Cell{std::int64_t{-7}}});
    csv.row({CsvWriter::Cell{1e-300}, CsvWriter::Cell{std::string("plain")},
             CsvWriter::Cell{std::int64_t{0}}});
    EXPECT_THROW(csv.row({1.0}), std::invalid_argument);
    csv.close();
  }
  const std::string text = read_text(dir / "t.csv");
  EXPECT_EQ(text,
            "# seedsim test\n# two\n# lines\ntime_s,label,count\n"
            "0.30000000000000004,\"a,b \"\"q\"\"\",-7\n1e-300,plain,0\n");
  EXPECT_EQ(std::stod("0.30000000000000004"), tricky);
  EXPECT_EQ(format_double(std::nan("")), "nan");
  EXPECT_EQ(format_double(-INFINITY), "-inf");
  EXPECT_THROW(CsvWriter("/nonexistent_seedsim_dir/t.csv", {"a"}), InputError);
}

}  // namespace
}  // namespace seedsim::io
