#include "experiments/estimators.h"

#include <algorithm>
#include <stdexcept>

#include "experiments/centralized.h"
#include "experiments/distributed.h"

namespace dclipse::experiments {

const std::vector<std::string>& EstimatorNames() {
  static const std::vector<std::string> names = {"centralized",         "batch", "proposed",
                                                 "proposed_no_passive", "sota",  "sota_no_passive",
                                                 "proposed_window"};
  return names;
}

std::unique_ptr<Estimator> MakeEstimator(const std::string& name,
                                         const EstimatorSettings& settings) {
  if (name == "centralized") {
    return std::make_unique<CentralizedEkf>(settings.ekf, settings.centralized_update);
  }
  if (name == "batch") {
    return std::make_unique<CentralizedBatch>(
        CentralizedBatch::Gated(settings.batch_gate_probability),
        settings.batch_initializer_period_s);
  }
  const std::vector<std::string>& known = EstimatorNames();
  if (std::find(known.begin(), known.end(), name) == known.end()) {
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    throw std::invalid_argument("unknown estimator '" + name + "' (known: " + list + ")");
  }
  return DistributedEstimator::Make(name, settings.ci, settings.ekf, settings.passive,
                                    settings.message_loss, settings.transport, settings.window,
                                    settings.message_delay);
}

std::vector<std::unique_ptr<Estimator>> MakeEstimators(const std::vector<std::string>& names,
                                                       const EstimatorSettings& settings) {
  std::vector<std::unique_ptr<Estimator>> estimators;
  for (const std::string& name : names) estimators.push_back(MakeEstimator(name, settings));
  return estimators;
}

}  // namespace dclipse::experiments
