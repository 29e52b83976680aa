// Result files of a study (ARCHITECTURE.md, "Result files"), in --output_dir:
//   summary.json                              schema "dclipse.summary.v1"
//   timeseries/<name>_obs<o>_tgt<t>.csv       trial 0: time, errors, 3-sigma,
//                                             NEES, W2 parts
//   timeseries/<name>_obs<o>_tgt<t>_armse.csv across-trial aRMSE per time
// and the batch-vs-filter table printed at the end of a run.
#ifndef DCLIPSE_EXPERIMENTS_RESULTS_H_
#define DCLIPSE_EXPERIMENTS_RESULTS_H_

#include <cstdint>
#include <map>
#include <ostream>
#include <string>

#include "experiments/study.h"

namespace dclipse::experiments {

inline constexpr const char* kSummarySchema = "dclipse.summary.v1";

struct RunInfo {
  std::string scenario;
  int num_robots = 0;
  int trials = 0;
  std::uint64_t seed = 0;
  double duration_s = 0.0;
  std::map<std::string, std::string> flags;  // every flag's value
};

// Writes summary.json and the CSVs into `dir` (created if missing); throws
// std::runtime_error naming the file if one cannot be written.
void WriteResults(const std::string& dir, const RunInfo& info, const StudyResult& result);

// The per-estimator table (aRMSE, NEES, W2, wall time) and, when both ran,
// the batch-vs-filter comparison, as plain-text tables.
void PrintReport(const StudyResult& result, std::ostream& out);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_RESULTS_H_
