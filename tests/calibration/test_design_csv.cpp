// The design file: round trip, and one clear error per malformed file.
#include <gtest/gtest.h>

#include <sstream>

#include "calibration/design_csv.h"
#include "common/error.h"

using namespace seedsim::calibration;

namespace {

Design sample() {
  Design d =
      central_composite({{"static_friction", "-", 0.05, 0.2}, {"surface_energy", "J/m^2", 1, 5}},
                        CompositeType::inscribed, 3);
  d.randomise(11);
  evaluate(d, "angle", "deg",
           [](const RunPoint& p) { return 30.0 + 10.0 * p.value("static_friction"); });
  return d;
}

std::string to_csv(const Design& d) {
  std::ostringstream o;
  write_design_csv(d, o);
  return o.str();
}

// Parse `text` and return the InputError message (fails the test if it parses).
std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    (void)parse_design_csv(in, "bad.csv");
  } catch (const seedsim::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return "";
}

const char* head =
    "# seedsim design v1\n"
    "# kind: user\n"
    "# factor: mu low=0.1 high=0.3\n"
    "run,std_order,point,mu [-],angle [deg]\n";  // header is line 4

}  // namespace

TEST(CalibrationDesignCsv, RoundTrip) {
  const Design d = sample();
  std::istringstream in(to_csv(d));
  const Design r = parse_design_csv(in, "mem.csv");
  EXPECT_EQ(r.kind(), d.kind());
  EXPECT_EQ(r.seed(), d.seed());
  EXPECT_EQ(r.std_order(), d.std_order());
  EXPECT_EQ(r.point_types(), d.point_types());
  EXPECT_NEAR(r.coded_limit(), d.coded_limit(), 1e-9);
  ASSERT_EQ(r.factor_count(), 2u);
  EXPECT_EQ(r.factors()[1].unit, "J/m^2");
  EXPECT_TRUE(r.coded().isApprox(d.coded(), 1e-9));
  ASSERT_NE(r.response("angle"), nullptr);
  EXPECT_TRUE(r.response("angle")->values.isApprox(d.response("angle")->values, 1e-9));
  EXPECT_EQ(r.response("angle")->unit, "deg");
}

TEST(CalibrationDesignCsv, EmptyResponseCellsAreRunsNotYetDone) {
  const Design d =
      parse_design_csv(*std::make_unique<std::istringstream>(
                           std::string(head) + "1,1,factorial,0.1,\n2,2,factorial,0.3,NA\n"),
                       "x.csv");
  EXPECT_TRUE(std::isnan(d.response("angle")->values(0)));
  EXPECT_TRUE(std::isnan(d.response("angle")->values(1)));
  EXPECT_DOUBLE_EQ(d.coded()(0, 0), -1.0);
}

TEST(CalibrationDesignCsv, WrongColumnCountNamesFileAndLine) {
  const std::string msg = error_of(std::string(head) + "1,1,factorial,0.1,30\n2,2,factorial,0.3\n");
  EXPECT_NE(msg.find("bad.csv:6:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected 5 columns, found 4"), std::string::npos) << msg;
}

TEST(CalibrationDesignCsv, NonNumericCellNamesLineAndColumn) {
  const std::string msg = error_of(std::string(head) + "1,1,factorial,zero.1,30\n");
  EXPECT_NE(msg.find("bad.csv:5:4:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'zero.1'"), std::string::npos) << msg;
  const std::string msg2 = error_of(std::string(head) + "1,1,factorial,0.1,3O\n");
  EXPECT_NE(msg2.find("bad.csv:5:5:"), std::string::npos) << msg2;
}

TEST(CalibrationDesignCsv, UnknownUnit) {
  const std::string msg = error_of(
      "# factor: mu low=0.1 high=0.3\nrun,std_order,point,mu [furlong],angle "
      "[deg]\n1,1,factorial,0.1,2\n");
  EXPECT_NE(msg.find("bad.csv:2:4:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown unit 'furlong'"), std::string::npos) << msg;
}

TEST(CalibrationDesignCsv, OtherMistakes) {
  EXPECT_NE(error_of("# factor: mu low=0.3 high=0.1\n").find("bad.csv:1:"), std::string::npos);
  EXPECT_NE(error_of("# factor: mu low=0.1\n").find("needs both"), std::string::npos);
  EXPECT_NE(error_of("run,std_order,point,mu [-]\n").find("no '# factor:'"), std::string::npos);
  EXPECT_NE(
      error_of("# factor: mu low=0.1 high=0.3\nrun,std_order,point,nu [-]\n").find("has no column"),
      std::string::npos);
  EXPECT_NE(error_of(std::string(head) + "1,1,corner,0.1,3\n").find("bad.csv:5:3:"),
            std::string::npos);
  EXPECT_NE(
      error_of(std::string(head) + "1,1,factorial,0.1,3\n2,1,factorial,0.2,3\n").find("std_order"),
      std::string::npos);
  EXPECT_NE(error_of(std::string(head)).find("no runs"), std::string::npos);
}

TEST(CalibrationDesignCsv, MissingFile) {
  try {
    (void)read_design_csv("/nonexistent/design.csv");
    FAIL();
  } catch (const seedsim::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/design.csv"), std::string::npos);
  }
}
