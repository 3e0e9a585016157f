// The statistics the decisions rest on, against hand-computed values (diagnosis.md pitfall 6).
#include <gtest/gtest.h>

#include <cmath>

#include "diagnosis/stats.h"

using namespace seedsim::diag;

TEST(DiagnosisStats, ChiSquareTail) {
  EXPECT_NEAR(chi2_upper(3.841459, 1.0), 0.05, 1e-6);
  EXPECT_NEAR(chi2_upper(5.991465, 2.0), 0.05, 1e-6);
  EXPECT_EQ(chi2_upper(0.0, 3.0), 1.0);
}

TEST(DiagnosisStats, ChiBarSquareIsHalfTheChiSquareTail) {
  // 2.7055 is chi2_1's 90 % point: the boundary mixture gives p = 0.05 there, not 0.10
  EXPECT_NEAR(chibar2_p(2.705543), 0.05, 1e-6);
  EXPECT_NEAR(chibar2_p(5.411894), 0.01, 1e-6);
  EXPECT_EQ(chibar2_p(0.0), 1.0);  // the parameter stayed on its boundary
  EXPECT_EQ(chibar2_p(-1.0), 1.0);
}

TEST(DiagnosisStats, Normal) {
  EXPECT_NEAR(normal_upper(1.644854), 0.05, 1e-6);
  EXPECT_NEAR(normal_quantile(0.99), 2.326348, 1e-5);
}

TEST(DiagnosisStats, HolmByHand) {
  // sorted 0.01, 0.03, 0.04 -> 3*0.01 = 0.03, 2*0.03 = 0.06, max(0.06, 1*0.04) = 0.06
  const std::vector<double> adj = holm({0.01, 0.04, 0.03});
  EXPECT_NEAR(adj[0], 0.03, 1e-12);
  EXPECT_NEAR(adj[1], 0.06, 1e-12);
  EXPECT_NEAR(adj[2], 0.06, 1e-12);
  EXPECT_NEAR(holm({0.6, 0.2})[0], 0.6, 1e-12);
  EXPECT_NEAR(holm({0.6, 0.2})[1], 0.4, 1e-12);
}

TEST(DiagnosisStats, InformationCriteriaByHand) {
  // AICc = 10 + 2*2 + 2*2*3/(20-2-1) = 14 + 12/17
  EXPECT_NEAR(aicc(10.0, 2, 20.0), 14.0 + 12.0 / 17.0, 1e-12);
  // BIC = 10 + 2 ln 20 (not 2 k ln n, the SINDy_AIC bug)
  EXPECT_NEAR(bic(10.0, 2, 20.0), 10.0 + 2.0 * std::log(20.0), 1e-12);
  EXPECT_TRUE(std::isinf(aicc(10.0, 5, 6.0)));
}
