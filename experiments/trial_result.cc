#include "experiments/trial_result.h"

#include <string>

#include "consensus/wire.h"

namespace dclipse::experiments {
namespace {

using consensus::wire::ByteReader;
using consensus::wire::ByteWriter;
using consensus::wire::kDoubleBytes;

// Bumped whenever the layout below changes: the processes of one job must
// run the same build.
constexpr std::uint16_t kFormatVersion = 1;

// A field added to the totals must be encoded below (and the version bumped).
static_assert(sizeof(CommunicationTotals) == 5 * sizeof(long) + sizeof(double),
              "CommunicationTotals changed: encode the new field in EncodeTrial and DecodeTrial");

void WriteVector(const Eigen::VectorXd& values, ByteWriter& out) {
  out.U32(static_cast<std::uint32_t>(values.size()));
  out.Doubles(values);
}

void WriteOptional(const std::optional<double>& value, ByteWriter& out) {
  out.U8(value ? 1 : 0);
  if (value) out.F64(*value);
}

Eigen::VectorXd ReadVector(ByteReader& in, const char* field) {
  return in.Doubles(in.U32(field), field);
}

std::optional<double> ReadOptional(ByteReader& in, const char* field) {
  const std::size_t position = in.position();
  const std::uint8_t present = in.U8(field);
  if (present > 1) {
    in.Fail(std::string(field) + ": presence byte " + std::to_string(present) + " at byte " +
            std::to_string(position));
  }
  if (present == 0) return std::nullopt;
  return in.F64(field);
}

// A count of items of at least `min_bytes` each, checked against what is
// left before anything is allocated for them.
std::uint32_t ReadCount(ByteReader& in, std::size_t min_bytes, const char* field) {
  const std::size_t position = in.position();
  const std::uint32_t count = in.U32(field);
  if (count > in.remaining() / min_bytes) {
    in.Fail(std::string(field) + ": " + std::to_string(count) + " items at byte " +
            std::to_string(position) + ", " + std::to_string(in.remaining()) + " bytes left");
  }
  return count;
}

lie::GroupKind ReadPoseKind(ByteReader& in) {
  const std::size_t position = in.position();
  const std::uint8_t kind = in.U8("pose kind");
  for (const lie::GroupKind pose :
       {lie::GroupKind::kSE2, lie::GroupKind::kSE3, lie::GroupKind::kSE23}) {
    if (kind == static_cast<std::uint8_t>(pose)) return pose;
  }
  in.Fail("pose kind " + std::to_string(kind) + " at byte " + std::to_string(position) +
          " is not SE2, SE3 or SE23");
}

// The bulk of a trial's bytes (its errors and time series), to reserve.
std::size_t SizeHint(const TrialResult& result) {
  std::size_t doubles = 0;
  for (const EstimatorTrial& estimator : result) {
    for (const EstimateTrial& estimate : estimator.estimates) {
      for (const Eigen::VectorXd& e : estimate.errors) doubles += e.size() + 1;
      for (const TimeseriesRow& row : estimate.rows) doubles += 2 * row.error.size() + 6;
    }
  }
  return 64 + doubles * kDoubleBytes;
}

}  // namespace

std::vector<std::uint8_t> EncodeTrial(int trial, const TrialResult& result) {
  ByteWriter out(SizeHint(result));
  out.U16(kFormatVersion);
  out.I32(trial);
  out.U32(static_cast<std::uint32_t>(result.size()));
  for (const EstimatorTrial& estimator : result) {
    out.F64(estimator.wall_time_s);
    const CommunicationTotals& c = estimator.communication;
    for (const long count :
         {c.messages, c.bytes, c.consensus_bytes, c.deliveries_lost, c.exchanges}) {
      out.I64(count);
    }
    out.F64(c.exchange_seconds);
    out.U32(static_cast<std::uint32_t>(estimator.rejected.size()));
    for (const auto& [reason, count] : estimator.rejected) {
      out.String(reason);
      out.I64(count);
    }
    out.U32(static_cast<std::uint32_t>(estimator.estimates.size()));
    for (const EstimateTrial& estimate : estimator.estimates) {
      out.I32(estimate.observer);
      out.I32(estimate.target);
      out.U8(static_cast<std::uint8_t>(estimate.pose_kind));
      out.U32(static_cast<std::uint32_t>(estimate.errors.size()));
      for (const Eigen::VectorXd& e : estimate.errors) WriteVector(e, out);
      out.F64(estimate.nees);
      WriteOptional(estimate.w2_mean, out);
      WriteOptional(estimate.w2_cov, out);
      out.U32(static_cast<std::uint32_t>(estimate.rows.size()));
      for (const TimeseriesRow& row : estimate.rows) {
        out.F64(row.time);
        WriteVector(row.error, out);
        WriteVector(row.sigma3, out);
        out.F64(row.nees);
        WriteOptional(row.w2_mean, out);
        WriteOptional(row.w2_cov, out);
      }
    }
  }
  return out.Take();
}

std::pair<int, TrialResult> DecodeTrial(const std::vector<std::uint8_t>& bytes) {
  ByteReader in(bytes, "DecodeTrial");
  const std::uint16_t version = in.U16("format version");
  if (version != kFormatVersion) {
    in.Fail("trial result format version " + std::to_string(version) + ", this build reads " +
            std::to_string(kFormatVersion) + " (every process of a job must run the same build)");
  }
  const int trial = in.I32("trial");
  TrialResult result(ReadCount(in, 64, "estimators"));
  for (EstimatorTrial& estimator : result) {
    estimator.wall_time_s = in.F64("wall_time_s");
    CommunicationTotals& c = estimator.communication;
    c.messages = in.I64("messages");
    c.bytes = in.I64("bytes");
    c.consensus_bytes = in.I64("consensus_bytes");
    c.deliveries_lost = in.I64("deliveries_lost");
    c.exchanges = in.I64("exchanges");
    c.exchange_seconds = in.F64("exchange_seconds");
    for (std::uint32_t n = ReadCount(in, 12, "rejected"); n > 0; --n) {
      std::string reason = in.String("rejected reason");
      estimator.rejected[std::move(reason)] = in.I64("rejected count");
    }
    estimator.estimates.resize(ReadCount(in, 27, "estimates"));
    for (EstimateTrial& estimate : estimator.estimates) {
      estimate.observer = in.I32("observer");
      estimate.target = in.I32("target");
      estimate.pose_kind = ReadPoseKind(in);
      estimate.errors.resize(ReadCount(in, 4, "errors"));
      for (Eigen::VectorXd& e : estimate.errors) e = ReadVector(in, "error");
      estimate.nees = in.F64("nees");
      estimate.w2_mean = ReadOptional(in, "w2_mean");
      estimate.w2_cov = ReadOptional(in, "w2_cov");
      estimate.rows.resize(ReadCount(in, 26, "rows"));
      for (TimeseriesRow& row : estimate.rows) {
        row.time = in.F64("row time");
        row.error = ReadVector(in, "row error");
        row.sigma3 = ReadVector(in, "row sigma3");
        row.nees = in.F64("row nees");
        row.w2_mean = ReadOptional(in, "row w2_mean");
        row.w2_cov = ReadOptional(in, "row w2_cov");
      }
    }
  }
  in.ExpectEnd();
  return {trial, std::move(result)};
}

}  // namespace dclipse::experiments
