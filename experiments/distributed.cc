#include "experiments/distributed.h"

#include <cmath>
#include <stdexcept>
#include <variant>

#include "consensus/bus.h"
#include "consensus/strategy.h"
#include "datasets/comm_graph.h"
#include "datasets/sim2d_models.h"

namespace dclipse::experiments {
namespace {

using consensus::Agent;
using consensus::SharedStateMessage;

constexpr double kSameTime = 1e-9;

bool Overlaps(const Agent& agent, const SharedStateMessage& message) {
  for (int r : consensus::RobotsOf(message)) {
    if (agent.Holds(r)) return true;
  }
  return false;
}

}  // namespace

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
  const datasets::CommGraph graph(config.num_robots, config.edges);
  const filters::UnicycleModel model = datasets::MakeUnicycleModel(config);
  consensus::AgentOptions agent_options;
  agent_options.ekf = options_.ekf;
  const double max_speed = config.mean_speed_mps * (1.0 + config.speed_variation);
  agent_options.zero_rmi_variance_rate = Eigen::Vector3d(
      config.max_turn_rate * config.max_turn_rate, max_speed * max_speed, max_speed * max_speed);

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
  std::vector<Agent> agents;
  agents.reserve(config.num_robots);
  for (int r = 1; r <= config.num_robots; ++r) {
    const std::vector<int> robots = graph.FullState(r);
    agents.emplace_back(r, config.num_robots, robots, datasets::MakeInitialBelief(trial, robots),
                        model, config, agent_options);
  }
  std::unique_ptr<consensus::ConsensusStrategy> strategy;
  if (options_.method == Method::kProposed) {
    strategy = std::make_unique<consensus::ProposedConsensus>(graph, options_.ci);
  } else {
    strategy = std::make_unique<consensus::SotaConsensus>(options_.sota_weight);
  }
  consensus::MessageBus bus;
  EstimatorOutput out;
  double last_rmi_broadcast = -1.0;

  // Every robot's RMI since its previous broadcast, to every robot that
  // holds it.
  const auto broadcast_rmis = [&](double t) {
    if (std::abs(t - last_rmi_broadcast) < kSameTime) return;
    last_rmi_broadcast = t;
    for (Agent& sender : agents) {
      const std::optional<consensus::RmiMessage> rmi = sender.TakeRmi(t);
      if (!rmi) continue;
      const consensus::RmiMessage received = bus.Broadcast(*rmi);
      for (Agent& receiver : agents) {
        if (receiver.id() != sender.id() && receiver.Holds(sender.id())) {
          receiver.OnRmi(received);
        }
      }
    }
  };

  const auto exchange = [&](int i, int j, double t) {
    Agent& a = agents[i - 1];
    Agent& b = agents[j - 1];
    a.CatchUp(t);
    b.CatchUp(t);
    const SharedStateMessage from_a = bus.Broadcast(strategy->Outgoing(a, j, t));
    const SharedStateMessage from_b = bus.Broadcast(strategy->Outgoing(b, i, t));
    ++out.communication.exchanges;
    // Both robots, and the listeners, fuse the same (decoded) messages.
    strategy->Direct(a, from_a, from_b);
    strategy->Direct(b, from_b, from_a);
    if (!options_.passive_listening) return;
    const SharedStateMessage& first = i < j ? from_a : from_b;
    const SharedStateMessage& second = i < j ? from_b : from_a;
    for (Agent& listener : agents) {
      if (listener.id() == i || listener.id() == j) continue;
      std::vector<SharedStateMessage> heard;
      for (const SharedStateMessage* message : {&first, &second}) {
        if (Overlaps(listener, *message)) heard.push_back(*message);
      }
      if (heard.empty()) continue;
      listener.CatchUp(t);
      strategy->Passive(listener, heard);
    }
  };

  for (int r = 1; r <= config.num_robots; ++r) {
    for (int target : agents[r - 1].robots()) {
      TrackedBelief belief;
      belief.observer = r;
      belief.target = target;
      out.beliefs.push_back(std::move(belief));
    }
  }
  const auto on_event = [&](const datasets::Event& event) {
    const double t = event.time;
    std::visit(
        Overloaded{
            [&](const datasets::Odometry& odometry) {
              agents[odometry.robot - 1].OnOdometry(odometry, t);
            },
            [&](const datasets::RangeMeasurement& range) {
              broadcast_rmis(t);
              agents[range.robot_i - 1].OnRange(range, t);
              if (range.heard_by_j) agents[range.robot_j - 1].OnRange(range, t);
            },
            [&](const datasets::GpsMeasurement& gps) { agents[gps.robot - 1].OnGps(gps, t); },
            [&](const datasets::CommTick& tick) {
              broadcast_rmis(t);
              exchange(tick.robot_i, tick.robot_j, t);
            },
        },
        event.data);
  };
  const auto on_evaluate = [&](int) {
    size_t k = 0;
    for (const Agent& agent : agents) {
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
  out.communication.messages = bus.messages();
  out.communication.bytes = bus.bytes();
  out.communication.consensus_bytes = bus.state_bytes();
  for (const Agent& agent : agents) {
    for (const auto& [reason, count] : agent.rejected()) out.rejected[reason] += count;
  }
  return out;
}

}  // namespace dclipse::experiments
