// A Monte Carlo trial's result encoded and decoded bit for bit, and
// malformed input rejected with its reason (experiments/trial_result.h).
#include "experiments/trial_result.h"

#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace dclipse::experiments {
namespace {

using ::testing::HasSubstr;

std::uint64_t Bits(double value) {
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits;
}

// Doubles compared by their bits (NaN payloads and the sign of zero
// included).
void ExpectSameBits(double a, double b, const std::string& what) {
  EXPECT_EQ(Bits(a), Bits(b)) << what << ": " << a << " vs " << b;
}
void ExpectSameBits(const std::optional<double>& a, const std::optional<double>& b,
                    const std::string& what) {
  ASSERT_EQ(a.has_value(), b.has_value()) << what;
  if (a) ExpectSameBits(*a, *b, what);
}
void ExpectSameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (Eigen::Index i = 0; i < a.size(); ++i) ExpectSameBits(a(i), b(i), what);
}

void ExpectSameTrial(const TrialResult& a, const TrialResult& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t e = 0; e < a.size(); ++e) {
    ExpectSameBits(a[e].wall_time_s, b[e].wall_time_s, "wall_time_s");
    EXPECT_EQ(a[e].communication.messages, b[e].communication.messages);
    EXPECT_EQ(a[e].communication.bytes, b[e].communication.bytes);
    EXPECT_EQ(a[e].communication.consensus_bytes, b[e].communication.consensus_bytes);
    EXPECT_EQ(a[e].communication.deliveries_lost, b[e].communication.deliveries_lost);
    EXPECT_EQ(a[e].communication.exchanges, b[e].communication.exchanges);
    ExpectSameBits(a[e].communication.exchange_seconds, b[e].communication.exchange_seconds,
                   "exchange_seconds");
    EXPECT_EQ(a[e].rejected, b[e].rejected);
    ASSERT_EQ(a[e].estimates.size(), b[e].estimates.size());
    for (size_t i = 0; i < a[e].estimates.size(); ++i) {
      const EstimateTrial& x = a[e].estimates[i];
      const EstimateTrial& y = b[e].estimates[i];
      EXPECT_EQ(x.observer, y.observer);
      EXPECT_EQ(x.target, y.target);
      EXPECT_EQ(x.pose_kind, y.pose_kind);
      ASSERT_EQ(x.errors.size(), y.errors.size());
      for (size_t k = 0; k < x.errors.size(); ++k)
        ExpectSameBits(x.errors[k], y.errors[k], "error");
      ExpectSameBits(x.nees, y.nees, "nees");
      ExpectSameBits(x.w2_mean, y.w2_mean, "w2_mean");
      ExpectSameBits(x.w2_cov, y.w2_cov, "w2_cov");
      ASSERT_EQ(x.rows.size(), y.rows.size());
      for (size_t k = 0; k < x.rows.size(); ++k) {
        ExpectSameBits(x.rows[k].time, y.rows[k].time, "row time");
        ExpectSameBits(x.rows[k].error, y.rows[k].error, "row error");
        ExpectSameBits(x.rows[k].sigma3, y.rows[k].sigma3, "row sigma3");
        ExpectSameBits(x.rows[k].nees, y.rows[k].nees, "row nees");
        ExpectSameBits(x.rows[k].w2_mean, y.rows[k].w2_mean, "row w2_mean");
        ExpectSameBits(x.rows[k].w2_cov, y.rows[k].w2_cov, "row w2_cov");
      }
    }
  }
}

// A trial's result with values a decimal round trip could change: a NaN
// with a payload, -0, infinities, the smallest subnormal, 1/3.
TrialResult Awkward() {
  double nan_with_payload;
  const std::uint64_t nan_bits = 0x7ff8000000abcdefULL;
  std::memcpy(&nan_with_payload, &nan_bits, sizeof(nan_bits));
  const double awkward[] = {1.0 / 3.0,
                            -0.0,
                            std::numeric_limits<double>::infinity(),
                            -std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::denorm_min(),
                            std::numeric_limits<double>::max(),
                            nan_with_payload,
                            0.1 + 0.2};
  int next = 0;
  const auto value = [&] { return awkward[next++ % 8]; };
  const auto vector = [&](int n) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = value();
    return v;
  };
  TrialResult result(2);
  result[0].wall_time_s = 0.123456789;
  result[0].rejected = {{"inter_robot_range/gated", 17}, {"gps/non_finite", 1L << 40}};
  result[1].wall_time_s = 2.5;
  result[1].communication = {123, 45678, 9012, 5, 34, value()};
  for (int e = 0; e < 2; ++e) {
    for (int i = 0; i < 3; ++i) {
      EstimateTrial estimate;
      estimate.observer = e == 0 ? 0 : i + 1;
      estimate.target = 3 - i;
      estimate.pose_kind = e == 0 ? lie::GroupKind::kSE2 : lie::GroupKind::kSE23;
      const int dof = e == 0 ? 3 : 9;
      for (int k = 0; k < 5; ++k) estimate.errors.push_back(vector(dof));
      estimate.nees = value();
      if (i != 1) estimate.w2_mean = value();
      if (i != 2) estimate.w2_cov = value();
      for (int k = 0; k < 2 * i; ++k) {
        TimeseriesRow row;
        row.time = 0.02 * k;
        row.error = vector(dof);
        row.sigma3 = vector(dof);
        row.nees = value();
        if (k % 2 == 0) row.w2_mean = value();
        if (k % 3 == 0) row.w2_cov = value();
        estimate.rows.push_back(row);
      }
      result[e].estimates.push_back(estimate);
    }
  }
  return result;
}

TEST(TrialResultTest, EncodingRoundTripsBitForBit) {
  const TrialResult result = Awkward();
  const std::vector<std::uint8_t> bytes = EncodeTrial(41, result);
  const auto [trial, decoded] = DecodeTrial(bytes);
  EXPECT_EQ(trial, 41);
  ExpectSameTrial(result, decoded);
  EXPECT_EQ(EncodeTrial(41, decoded), bytes);
  // An empty result, as a study of no estimator would send.
  EXPECT_TRUE(DecodeTrial(EncodeTrial(0, {})).second.empty());
}

std::string DecodeError(const std::vector<std::uint8_t>& bytes) {
  try {
    DecodeTrial(bytes);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(TrialResultTest, MalformedInputIsAnErrorNamingWhatIsWrong) {
  const std::vector<std::uint8_t> bytes = EncodeTrial(3, Awkward());
  EXPECT_THAT(DecodeError({bytes.begin(), bytes.end() - 1}), HasSubstr("truncated"));
  for (size_t cut : {size_t{1}, size_t{9}, bytes.size() / 2}) {
    EXPECT_THAT(DecodeError({bytes.begin(), bytes.begin() + cut}), HasSubstr("DecodeTrial: "));
  }
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_THAT(DecodeError(longer), HasSubstr("1 trailing bytes"));
  std::vector<std::uint8_t> version = bytes;
  version[0] = 9;
  EXPECT_THAT(DecodeError(version), HasSubstr("format version 9, this build reads 1"));
  // The first estimate's pose kind: after the header (2 + 4 + 4 bytes), the
  // first estimator's totals (8 + 5 * 8 + 8), its rejections and the
  // estimates' count, observer and target.
  std::vector<std::uint8_t> kind = bytes;
  size_t position = 10 + 56 + 4;
  for (const auto& [reason, count] : Awkward()[0].rejected) position += 4 + reason.size() + 8;
  position += 4 + 4 + 4;
  ASSERT_EQ(kind[position], static_cast<std::uint8_t>(lie::GroupKind::kSE2));
  kind[position] = static_cast<std::uint8_t>(lie::GroupKind::kSO2);
  EXPECT_THAT(DecodeError(kind), HasSubstr("is not SE2, SE3 or SE23"));
  // A count that the input cannot hold is an error before any allocation.
  std::vector<std::uint8_t> count = bytes;
  count[6] = count[7] = count[8] = count[9] = 0xff;
  EXPECT_THAT(DecodeError(count), HasSubstr("estimators: 4294967295 items"));
}

}  // namespace
}  // namespace dclipse::experiments
