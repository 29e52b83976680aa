#include "experiments/results.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "experiments/metrics.h"

namespace dclipse::experiments {
namespace {

using nlohmann::json;

// JSON has no NaN: a metric that is not defined is null.
json Number(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }
json Number(const std::optional<double>& value) { return value ? Number(*value) : json(nullptr); }

std::string Stem(const EstimatorSummary& estimator, const EstimateSummary& estimate) {
  return estimator.name + "_obs" + std::to_string(estimate.observer) + "_tgt" +
         std::to_string(estimate.target);
}

std::ofstream Open(const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
  out.precision(10);
  return out;
}

void Close(std::ofstream& out, const std::filesystem::path& path) {
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

std::string Cell(const std::optional<double>& value) {
  if (!value) return "";
  char text[32];
  std::snprintf(text, sizeof(text), "%.10g", *value);
  return text;
}

void WriteTimeseries(const std::filesystem::path& path, const EstimateSummary& estimate) {
  const PoseComponents& parts = ComponentsOf(estimate.pose_kind);
  std::ofstream out = Open(path);
  out << "time_s";
  for (const char* prefix : {"err_", "sigma3_"}) {
    for (size_t i = 0; i < parts.names.size(); ++i) {
      out << ',' << prefix << parts.names[i] << '_' << parts.units[i];
    }
  }
  out << ",nees,w2_mean,w2_cov\n";
  for (const TimeseriesRow& row : estimate.trial0) {
    out << row.time;
    for (const Eigen::VectorXd* values : {&row.error, &row.sigma3}) {
      for (Eigen::Index i = 0; i < values->size(); ++i) out << ',' << (*values)(i);
    }
    out << ',' << row.nees << ',' << Cell(row.w2_mean) << ',' << Cell(row.w2_cov) << '\n';
  }
  Close(out, path);
}

void WriteArmse(const std::filesystem::path& path, const std::vector<double>& times,
                const EstimateSummary& estimate) {
  const bool velocity = estimate.velocity_armse_mps.has_value();
  std::ofstream out = Open(path);
  out << "time_s,position_armse_m,attitude_armse_rad" << (velocity ? ",velocity_armse_mps" : "")
      << '\n';
  for (size_t k = 0; k < times.size(); ++k) {
    out << times[k] << ',' << estimate.position_armse_series[k] << ','
        << estimate.attitude_armse_series[k];
    if (velocity) out << ',' << estimate.velocity_armse_series[k];
    out << '\n';
  }
  Close(out, path);
}

json Brief(const EstimateSummary& estimate) {
  return {{"position_armse_m", Number(estimate.position_armse_m)},
          {"attitude_armse_rad", Number(estimate.attitude_armse_rad)},
          {"nees", Number(estimate.nees)}};
}

}  // namespace

void WriteResults(const std::string& dir, const RunInfo& info, const StudyResult& result) {
  const std::filesystem::path root(dir);
  std::error_code error;
  std::filesystem::create_directories(root / "timeseries", error);
  if (error) {
    throw std::runtime_error((root / "timeseries").string() + ": " + error.message());
  }
  json summary;
  summary["schema"] = kSummarySchema;
  summary["scenario"] = info.scenario;
  summary["num_robots"] = info.num_robots;
  summary["trials"] = info.trials;
  summary["seed"] = info.seed;
  summary["duration_s"] = info.duration_s;
  summary["flags"] = info.flags;
  summary["wall_time_s"] = result.wall_time_s;
  summary["threads"] = result.threads;  // per process
  summary["ranks"] = result.ranks;      // processes (MPI ranks)
  summary["evaluation_times"] = result.eval_times.size();
  // Every target's pose is of one group (the team's robot model).
  const EstimateSummary& any = result.estimators.at(0).estimates.at(0);
  summary["pose_group"] = ComponentsOf(any.pose_kind).group;
  summary["pose_dof"] = ComponentsOf(any.pose_kind).names.size();
  json estimators = json::array();
  for (const EstimatorSummary& estimator : result.estimators) {
    json entry;
    entry["name"] = estimator.name;
    entry["kind"] = estimator.kind;
    entry["wall_time_s"] = estimator.wall_time_s;
    if (estimator.communicates) {
      const CommunicationTotals& c = estimator.communication;
      entry["messages"] = c.messages;
      entry["bytes"] = c.bytes;
      entry["consensus_bytes"] = c.consensus_bytes;
      entry["deliveries_lost"] = c.deliveries_lost;
      entry["exchanges"] = c.exchanges;
      entry["exchange_time_s"] = c.exchange_seconds;
      // The consensus messages of one scheduled exchange (both robots').
      entry["bytes_per_exchange"] = c.exchanges > 0
                                        ? json(static_cast<double>(c.consensus_bytes) / c.exchanges)
                                        : json(nullptr);
    } else {
      entry["messages"] = entry["bytes"] = entry["bytes_per_exchange"] = nullptr;
    }
    entry["rejected"] = estimator.rejected;
    json estimates = json::array();
    for (const EstimateSummary& estimate : estimator.estimates) {
      const std::string stem = Stem(estimator, estimate);
      const std::string series = "timeseries/" + stem + ".csv";
      const std::string armse = "timeseries/" + stem + "_armse.csv";
      WriteTimeseries(root / series, estimate);
      WriteArmse(root / armse, result.eval_times, estimate);
      json nees_trials = json::array();
      for (double v : estimate.nees_trials) nees_trials.push_back(Number(v));
      json entry_estimate = {{"observer", estimate.observer},
                             {"target", estimate.target},
                             {"position_armse_m", Number(estimate.position_armse_m)},
                             {"attitude_armse_rad", Number(estimate.attitude_armse_rad)},
                             {"nees", Number(estimate.nees)},
                             {"nees_trials", nees_trials},
                             {"w2_mean", Number(estimate.w2_mean)},
                             {"w2_cov", Number(estimate.w2_cov)},
                             {"timeseries", series},
                             {"armse_timeseries", armse}};
      if (estimate.velocity_armse_mps) {
        entry_estimate["velocity_armse_mps"] = Number(estimate.velocity_armse_mps);
      }
      estimates.push_back(entry_estimate);
    }
    entry["estimates"] = estimates;
    estimators.push_back(entry);
  }
  summary["estimators"] = estimators;
  const std::vector<BatchVsFilterRow> rows = BatchVsFilter(result);
  if (!rows.empty()) {
    json table = json::array();
    for (const BatchVsFilterRow& row : rows) {
      table.push_back({{"robot", row.robot},
                       {"centralized", Brief(*row.centralized)},
                       {"batch", Brief(*row.batch)}});
    }
    summary["batch_vs_filter"] = table;
  }
  const std::filesystem::path path = root / "summary.json";
  std::ofstream out = Open(path);
  out << summary.dump(2) << '\n';
  Close(out, path);
}

void PrintReport(const StudyResult& result, std::ostream& out) {
  char line[256];
  out << "estimator            obs tgt  pos aRMSE [m]  att aRMSE [rad]    NEES    W2 mean    W2 "
         "cov\n";
  for (const EstimatorSummary& estimator : result.estimators) {
    for (const EstimateSummary& e : estimator.estimates) {
      std::snprintf(line, sizeof(line), "%-20s %3d %3d  %13.5f  %15.6f  %6.3f  %9s %9s\n",
                    estimator.name.c_str(), e.observer, e.target, e.position_armse_m,
                    e.attitude_armse_rad, e.nees, Cell(e.w2_mean).substr(0, 9).c_str(),
                    Cell(e.w2_cov).substr(0, 9).c_str());
      out << line;
    }
  }
  out << "\nwall time per estimator (summed over trials):";
  for (const EstimatorSummary& estimator : result.estimators) {
    std::snprintf(line, sizeof(line), " %s %.2f s", estimator.name.c_str(), estimator.wall_time_s);
    out << line;
    if (estimator.communicates && estimator.wall_time_s > 0.0) {
      std::snprintf(line, sizeof(line), " (%.0f%% in exchanges)",
                    100.0 * estimator.communication.exchange_seconds / estimator.wall_time_s);
      out << line;
    }
    out << ';';
  }
  out << "\n";
  const std::vector<BatchVsFilterRow> rows = BatchVsFilter(result);
  if (rows.empty()) return;
  out << "\nbatch vs filter (centralized EKF | batch MAP)\n"
         "robot  pos aRMSE [m]        att aRMSE [rad]      NEES\n";
  for (const BatchVsFilterRow& row : rows) {
    std::snprintf(line, sizeof(line), "%5d  %.5f | %.5f    %.6f | %.6f   %.3f | %.3f\n", row.robot,
                  row.centralized->position_armse_m, row.batch->position_armse_m,
                  row.centralized->attitude_armse_rad, row.batch->attitude_armse_rad,
                  row.centralized->nees, row.batch->nees);
    out << line;
  }
}

}  // namespace dclipse::experiments
