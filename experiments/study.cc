#include "experiments/study.h"

#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <utility>

#include "experiments/metrics.h"
#include "experiments/monte_carlo.h"

namespace dclipse::experiments {
namespace {

using Clock = std::chrono::steady_clock;

const TrackedBelief* FindTarget(const EstimatorOutput& output, int target) {
  for (const TrackedBelief& belief : output.beliefs) {
    if (belief.observer == 0 && belief.target == target) return &belief;
  }
  return nullptr;
}

// The centralized estimate of a target that the other estimates' W2 is
// measured against, with its covariances' square roots, once for them all.
struct Reference {
  explicit Reference(const TrackedBelief& of) : belief(&of) {
    roots.reserve(of.covariance.size());
    for (const Eigen::MatrixXd& covariance : of.covariance) roots.push_back(SqrtPsd(covariance));
  }
  const TrackedBelief* belief;
  std::vector<Eigen::MatrixXd> roots;
};

EstimateTrial Evaluate(const Trial& trial, const std::vector<double>& times,
                       const TrackedBelief& belief, const Reference* reference, bool keep_rows) {
  if (belief.mean.size() != times.size() || belief.covariance.size() != times.size()) {
    throw std::logic_error("estimate of robot " + std::to_string(belief.target) + " by " +
                           std::to_string(belief.observer) + " has " +
                           std::to_string(belief.mean.size()) + " values for " +
                           std::to_string(times.size()) + " evaluation times");
  }
  EstimateTrial out;
  out.observer = belief.observer;
  out.target = belief.target;
  if (!times.empty()) out.pose_kind = lie::KindOf(belief.mean.front());
  NeesAccumulator nees;
  double w2_mean_sum = 0.0;
  double w2_cov_sum = 0.0;
  out.errors.reserve(times.size());
  for (size_t k = 0; k < times.size(); ++k) {
    out.errors.push_back(PoseError(trial.TruePose(belief.target, times[k]), belief.mean[k]));
    const Eigen::VectorXd& e = out.errors.back();
    const Eigen::MatrixXd& p = belief.covariance[k];
    const double nees_k = nees.Add(e, p);
    std::optional<Wasserstein2Parts> w2;
    if (reference != nullptr) {
      const TrackedBelief& centralized = *reference->belief;
      w2 = Wasserstein2(belief.mean[k], centralized.mean[k], p, centralized.covariance[k],
                        reference->roots[k]);
      w2_mean_sum += w2->mean;
      w2_cov_sum += w2->covariance;
    }
    if (keep_rows) {
      TimeseriesRow row;
      row.time = times[k];
      row.error = e;
      row.sigma3 = 3.0 * p.diagonal().cwiseSqrt();
      row.nees = nees_k / static_cast<double>(e.size());
      if (w2) {
        row.w2_mean = w2->mean;
        row.w2_cov = w2->covariance;
      }
      out.rows.push_back(row);
    }
  }
  out.nees = nees.Nees();
  if (reference != nullptr) {
    out.w2_mean = w2_mean_sum / times.size();
    out.w2_cov = w2_cov_sum / times.size();
  }
  return out;
}

// Across-trial accumulation for one (estimator, observer, target).
struct EstimateAccumulator {
  explicit EstimateAccumulator(int num_times)
      : position(num_times), attitude(num_times), velocity(num_times) {}
  // The parts of one trial's errors at every evaluation time.
  void AddErrors(lie::GroupKind kind, const std::vector<Eigen::VectorXd>& errors) {
    const PoseComponents& parts = ComponentsOf(kind);
    for (int k = 0; k < static_cast<int>(errors.size()); ++k) {
      const Eigen::VectorXd& e = errors[k];
      position.Add(k, e.segment(parts.position.offset, parts.position.size));
      attitude.Add(k, e.segment(parts.attitude.offset, parts.attitude.size));
      if (parts.velocity.size > 0) {
        velocity.Add(k, e.segment(parts.velocity.offset, parts.velocity.size));
      }
    }
    has_velocity = parts.velocity.size > 0;
  }
  ArmseAccumulator position;
  ArmseAccumulator attitude;
  ArmseAccumulator velocity;
  bool has_velocity = false;
  std::vector<double> nees_trials;
  double w2_mean_sum = 0.0;
  double w2_cov_sum = 0.0;
  int w2_trials = 0;
};

}  // namespace

StudyResult RunStudy(const StudyOptions& options,
                     const std::vector<std::unique_ptr<Estimator>>& estimators) {
  if (estimators.empty()) throw std::invalid_argument("RunStudy: no estimators");
  std::set<std::string> names;
  int centralized = -1;
  for (size_t e = 0; e < estimators.size(); ++e) {
    if (!names.insert(estimators[e]->name()).second) {
      throw std::invalid_argument("RunStudy: estimator '" + estimators[e]->name() +
                                  "' is listed twice");
    }
    if (estimators[e]->kind() == "centralized") centralized = static_cast<int>(e);
  }
  if (options.trials < 1) {
    throw std::invalid_argument("RunStudy: trials must be >= 1, got " +
                                std::to_string(options.trials));
  }
  if (!options.make_trial) throw std::invalid_argument("RunStudy: no trial function");
  if (options.eval_times.empty()) throw std::invalid_argument("RunStudy: no evaluation time");
  const auto start = Clock::now();
  StudyResult result;
  result.eval_times = options.eval_times;
  result.ranks = options.ranks != nullptr ? options.ranks->size() : 1;
  result.reduced = options.ranks == nullptr || options.ranks->rank() == 0;
  result.threads = ResolveThreads(options.threads);
  const std::vector<double>& times = result.eval_times;
  const int num_times = static_cast<int>(times.size());

  std::mutex on_run_mutex;
  std::ostream* const progress_out = result.reduced ? options.progress : nullptr;
  ProgressLine progress_line(options.trials, progress_out);
  ProgressLine* progress = progress_out != nullptr ? &progress_line : nullptr;
  const std::function<TrialResult(int)> run = [&](int m) {
    if (progress != nullptr) progress->Running(m, "trial data");
    const std::unique_ptr<Trial> trial_data = options.make_trial(m);
    const Trial& trial = *trial_data;
    TrialResult out(estimators.size());
    std::vector<EstimatorOutput> outputs(estimators.size());
    std::map<int, Reference> references;  // by target, made when first needed
    // The centralized estimate first: the others' W2 is measured against it.
    std::vector<size_t> order;
    if (centralized >= 0) order.push_back(centralized);
    for (size_t e = 0; e < estimators.size(); ++e) {
      if (static_cast<int>(e) != centralized) order.push_back(e);
    }
    for (size_t e : order) {
      if (progress != nullptr) progress->Running(m, estimators[e]->name());
      const auto t0 = Clock::now();
      outputs[e] = estimators[e]->Run(trial, times);
      out[e].wall_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
      out[e].communication = outputs[e].communication;
      out[e].rejected = std::move(outputs[e].rejected);
      if (options.on_run) {
        const std::lock_guard<std::mutex> lock(on_run_mutex);
        options.on_run(estimators[e]->name(), m, out[e].wall_time_s);
      }
      for (const TrackedBelief& belief : outputs[e].beliefs) {
        const Reference* reference = nullptr;
        if (centralized >= 0 && static_cast<int>(e) != centralized) {
          const TrackedBelief* of = FindTarget(outputs[centralized], belief.target);
          if (of != nullptr) {
            reference = &references.try_emplace(belief.target, *of).first->second;
          }
        }
        out[e].estimates.push_back(Evaluate(trial, times, belief, reference, m == 0));
      }
    }
    return out;
  };

  std::vector<std::vector<EstimateAccumulator>> accumulators(estimators.size());
  result.estimators.resize(estimators.size());
  const std::function<void(int, TrialResult&&)> reduce = [&](int m, TrialResult&& trial) {
    for (size_t e = 0; e < estimators.size(); ++e) {
      EstimatorSummary& summary = result.estimators[e];
      EstimatorTrial& part = trial[e];
      if (m == 0) {
        summary.name = estimators[e]->name();
        summary.kind = estimators[e]->kind();
        summary.communicates = estimators[e]->communicates();
        for (const EstimateTrial& trial_estimate : part.estimates) {
          EstimateSummary estimate;
          estimate.observer = trial_estimate.observer;
          estimate.target = trial_estimate.target;
          estimate.pose_kind = trial_estimate.pose_kind;
          summary.estimates.push_back(estimate);
          accumulators[e].emplace_back(num_times);
        }
      }
      if (part.estimates.size() != summary.estimates.size()) {
        throw std::logic_error("estimator " + summary.name + " changed its estimates in trial " +
                               std::to_string(m));
      }
      summary.wall_time_s += part.wall_time_s;
      summary.communication += part.communication;
      for (const auto& [reason, count] : part.rejected) summary.rejected[reason] += count;
      for (size_t i = 0; i < part.estimates.size(); ++i) {
        EstimateTrial& estimate = part.estimates[i];
        EstimateAccumulator& acc = accumulators[e][i];
        acc.AddErrors(estimate.pose_kind, estimate.errors);
        acc.nees_trials.push_back(estimate.nees);
        if (estimate.w2_mean) {
          acc.w2_mean_sum += *estimate.w2_mean;
          acc.w2_cov_sum += *estimate.w2_cov;
          ++acc.w2_trials;
        }
        if (m == 0) summary.estimates[i].trial0 = std::move(estimate.rows);
      }
    }
  };

  RunTrials<TrialResult>(options.trials, result.threads, run, reduce, progress, options.ranks,
                         {EncodeTrial, DecodeTrial});
  if (!result.reduced) {
    result.estimators.clear();
    result.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
    return result;
  }

  for (size_t e = 0; e < estimators.size(); ++e) {
    for (size_t i = 0; i < result.estimators[e].estimates.size(); ++i) {
      EstimateSummary& estimate = result.estimators[e].estimates[i];
      const EstimateAccumulator& acc = accumulators[e][i];
      estimate.position_armse_series = acc.position.Series();
      estimate.attitude_armse_series = acc.attitude.Series();
      estimate.position_armse_m = acc.position.TimeAverage();
      estimate.attitude_armse_rad = acc.attitude.TimeAverage();
      if (acc.has_velocity) {
        estimate.velocity_armse_series = acc.velocity.Series();
        estimate.velocity_armse_mps = acc.velocity.TimeAverage();
      }
      estimate.nees_trials = acc.nees_trials;
      double sum = 0.0;
      for (double v : acc.nees_trials) sum += v;
      estimate.nees = sum / acc.nees_trials.size();
      if (acc.w2_trials > 0) {
        estimate.w2_mean = acc.w2_mean_sum / acc.w2_trials;
        estimate.w2_cov = acc.w2_cov_sum / acc.w2_trials;
      }
    }
  }
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

const EstimatorSummary& FindEstimator(const StudyResult& result, const std::string& name) {
  for (const EstimatorSummary& estimator : result.estimators) {
    if (estimator.name == name) return estimator;
  }
  throw std::invalid_argument("the study ran no estimator '" + name + "'");
}

std::vector<BatchVsFilterRow> BatchVsFilter(const StudyResult& result) {
  const EstimatorSummary* ekf = nullptr;
  const EstimatorSummary* batch = nullptr;
  for (const EstimatorSummary& estimator : result.estimators) {
    if (estimator.kind == "centralized") ekf = &estimator;
    if (estimator.kind == "batch") batch = &estimator;
  }
  std::vector<BatchVsFilterRow> rows;
  if (ekf == nullptr || batch == nullptr) return rows;
  for (const EstimateSummary& a : ekf->estimates) {
    for (const EstimateSummary& b : batch->estimates) {
      if (a.target == b.target) rows.push_back({a.target, &a, &b});
    }
  }
  return rows;
}

}  // namespace dclipse::experiments
