#include "experiments/distributed.h"

#include <cmath>
#include <stdexcept>
#include <variant>

#include "consensus/bus.h"
#include "consensus/robot_model.h"
#include "consensus/strategy.h"
#include "datasets/sim2d_models.h"

namespace dclipse::experiments {

std::vector<consensus::Agent> MakeAgents(const datasets::Sim2dTrial& trial,
                                         const consensus::CommGraph& graph,
                                         const consensus::AgentOptions& options) {
  const datasets::Sim2dConfig& config = trial.config;
  // The zero RMI's variance rate: the simulator's motion envelope.
  const double max_speed = config.mean_speed_mps * (1.0 + config.speed_variation);
  const auto robot_model = std::make_shared<consensus::PlanarUnicycleRobot>(
      datasets::MakeUnicycleModel(config),
      Eigen::Vector3d(config.max_turn_rate * config.max_turn_rate, max_speed * max_speed,
                      max_speed * max_speed));
  std::vector<consensus::Agent> agents;
  agents.reserve(config.num_robots);
  for (int r = 1; r <= config.num_robots; ++r) {
    const std::vector<int> robots = graph.FullState(r);
    agents.emplace_back(r, config.num_robots, robots, datasets::MakeInitialBelief(trial, robots),
                        robot_model, options);
  }
  return agents;
}

void Deliver(const datasets::Event& event, const datasets::Sim2dConfig& config,
             consensus::Protocol& protocol) {
  const double t = event.time;
  std::visit(
      Overloaded{
          [&](const datasets::Odometry& odometry) {
            protocol.OnInput(odometry.robot, odometry.input, odometry.dt, t);
          },
          [&](const datasets::RangeMeasurement& range) {
            const auto factor = datasets::MakeRangeFactor(range, config);
            protocol.OnMeasurement(range.robot_i, factor, t);
            if (range.heard_by_j) protocol.OnMeasurement(range.robot_j, factor, t);
          },
          [&](const datasets::GpsMeasurement& gps) {
            protocol.OnMeasurement(gps.robot, datasets::MakeGpsFactor(gps), t);
          },
          [&](const datasets::ExchangeSlot& slot) { protocol.OnExchangeSlot(slot.index, t); },
      },
      event.data);
}

DistributedEstimator::DistributedEstimator(std::string name, DistributedOptions options)
    : name_(std::move(name)), options_(std::move(options)) {
  // The SoTA's consensus pseudomeasurement is not a sensor reading: no gate.
  options_.ekf.gate_probability["prior"] = 1.0;
}

std::unique_ptr<DistributedEstimator> DistributedEstimator::Make(const std::string& name,
                                                                 const consensus::CiOptions& ci,
                                                                 const filters::EkfOptions& ekf) {
  DistributedOptions options;
  options.ci = ci;
  options.ekf = ekf;
  if (name == "proposed" || name == "proposed_no_passive") {
    options.method = Method::kProposed;
  } else if (name == "sota" || name == "sota_no_passive") {
    options.method = Method::kSota;
  } else {
    throw std::invalid_argument("unknown distributed estimator '" + name + "'");
  }
  options.passive_listening = name.find("_no_passive") == std::string::npos;
  return std::make_unique<DistributedEstimator>(name, options);
}

EstimatorOutput DistributedEstimator::Run(const datasets::Sim2dTrial& trial,
                                          const std::vector<double>& eval_times) const {
  const datasets::Sim2dConfig& config = trial.config;
  // Neighbour blocks are current only at the ranging epochs, where every
  // robot broadcasts its RMI: evaluate there (or at t = 0).
  const long steps_per_epoch = std::lround(config.odometry_rate_hz / config.range_rate_hz);
  for (double t : eval_times) {
    if (std::lround(t * config.odometry_rate_hz) % steps_per_epoch != 0) {
      throw std::invalid_argument(
          name_ + ": evaluation time " + std::to_string(t) +
          " s is not a ranging epoch; the evaluation rate must divide the ranging rate " +
          std::to_string(config.range_rate_hz) + " Hz");
    }
  }
  const consensus::CommGraph graph(config.num_robots, config.edges);
  std::unique_ptr<consensus::ConsensusStrategy> strategy;
  if (options_.method == Method::kProposed) {
    strategy = std::make_unique<consensus::ProposedConsensus>(graph, options_.ci);
  } else {
    strategy = std::make_unique<consensus::SotaConsensus>(options_.sota_weight);
  }
  consensus::AgentOptions agent_options;
  agent_options.ekf = options_.ekf;
  consensus::ProtocolOptions protocol_options;
  protocol_options.passive_listening = options_.passive_listening;
  consensus::Protocol protocol(graph, MakeAgents(trial, graph, agent_options), std::move(strategy),
                               std::make_unique<consensus::MessageBus>(), protocol_options);

  EstimatorOutput out;
  for (const consensus::Agent& agent : protocol.agents()) {
    for (int target : agent.robots()) {
      TrackedBelief belief;
      belief.observer = agent.id();
      belief.target = target;
      out.beliefs.push_back(std::move(belief));
    }
  }
  const auto on_event = [&](const datasets::Event& event) { Deliver(event, config, protocol); };
  const auto on_evaluate = [&](int) {
    size_t k = 0;
    for (const consensus::Agent& agent : protocol.agents()) {
      const lie::CompositeState& state = agent.ekf().state();
      for (int target : agent.robots()) {
        const int offset = state.Offset(datasets::PoseKey(target));
        out.beliefs[k].mean.push_back(state.Get<lie::SE2>(datasets::PoseKey(target)));
        out.beliefs[k].covariance.push_back(agent.ekf().covariance().block<3, 3>(offset, offset));
        ++k;
      }
    }
  };
  Replay(trial, eval_times, on_event, on_evaluate);
  const consensus::TransportStats sent = protocol.transport().stats();
  out.communication.messages = sent.messages;
  out.communication.bytes = sent.bytes;
  out.communication.consensus_bytes = sent.state_bytes;
  out.communication.exchanges = protocol.exchanges();
  for (const consensus::Agent& agent : protocol.agents()) {
    for (const auto& [reason, count] : agent.rejected()) out.rejected[reason] += count;
  }
  for (const auto& [reason, count] : protocol.rejected()) out.rejected[reason] += count;
  return out;
}

}  // namespace dclipse::experiments
