#include "experiments/distributed.h"

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <variant>

#include "comm/dds_transport.h"
#include "consensus/bus.h"
#include "consensus/robot_model.h"
#include "consensus/strategy.h"

namespace dclipse::experiments {

std::vector<consensus::Agent> MakeAgents(const Trial& trial, const consensus::CommGraph& graph,
                                         const consensus::AgentOptions& options) {
  const consensus::TeamModels models = trial.robot_models();
  std::vector<consensus::Agent> agents;
  agents.reserve(trial.num_robots());
  for (int r = 1; r <= trial.num_robots(); ++r) {
    const std::vector<int> robots = graph.FullState(r);
    agents.emplace_back(r, robots, trial.InitialBelief(robots), models, options);
  }
  return agents;
}

void Deliver(const TeamEvent& event, consensus::Protocol& protocol) {
  const double t = event.time;
  std::visit(
      Overloaded{
          [&](const RobotInput& input) { protocol.OnInput(input.robot, input.u, input.dt, t); },
          [&](const RobotMeasurement& measurement) {
            for (int observer : measurement.observers) {
              protocol.OnMeasurement(observer, *measurement.factor, t);
            }
          },
          [&](const ExchangeSlot& slot) { protocol.OnExchangeSlot(slot.index, t); },
      },
      event.data);
}

DistributedEstimator::DistributedEstimator(std::string name, DistributedOptions options)
    : name_(std::move(name)), options_(std::move(options)) {
  // The SoTA's consensus pseudomeasurement is not a sensor reading: no gate.
  options_.ekf.gate_probability["prior"] = 1.0;
}

std::unique_ptr<DistributedEstimator> DistributedEstimator::Make(
    const std::string& name, const consensus::CiOptions& ci, const filters::EkfOptions& ekf,
    const consensus::PassiveOptions& passive, consensus::LossProbabilities message_loss,
    TransportKind transport, const consensus::WindowOptions& window,
    const consensus::DelayModel& message_delay) {
  DistributedOptions options;
  options.message_loss = message_loss;
  options.message_delay = message_delay;
  options.transport = transport;
  options.ci = ci;
  options.passive = passive;
  options.ekf = ekf;
  if (name == "proposed" || name == "proposed_no_passive") {
    options.method = Method::kProposed;
  } else if (name == "proposed_window") {
    options.method = Method::kProposed;
    options.window = window;
  } else if (name == "sota" || name == "sota_no_passive") {
    options.method = Method::kSota;
  } else {
    throw std::invalid_argument("unknown distributed estimator '" + name + "'");
  }
  options.passive_listening = name.find("_no_passive") == std::string::npos;
  return std::make_unique<DistributedEstimator>(name, options);
}

TransportKind ParseTransportKind(const std::string& text) {
  if (text == "bus") return TransportKind::kBus;
  if (text == "dds") return TransportKind::kDds;
  throw std::invalid_argument("unknown transport '" + text + "' (known: bus, dds)");
}

std::unique_ptr<consensus::Transport> DistributedEstimator::MakeTransport(
    const Trial& trial) const {
  std::unique_ptr<consensus::Transport> link;
  if (options_.transport == TransportKind::kDds) {
    std::vector<int> robots;
    for (int r = 1; r <= trial.num_robots(); ++r) robots.push_back(r);
    link = std::make_unique<comm::DdsTransport>(robots);
  } else {
    link = std::make_unique<consensus::MessageBus>();
  }
  if (!Lossy()) return link;
  const Trial::Key& key = trial.key();
  constexpr std::uint64_t kMessageLossPurpose = 1;
  std::seed_seq seed{static_cast<std::uint64_t>(key.seed), static_cast<std::uint64_t>(key.index),
                     kMessageLossPurpose};
  return std::make_unique<consensus::LossyTransport>(std::move(link), options_.message_loss,
                                                     std::mt19937_64(seed), options_.message_delay);
}

std::unique_ptr<consensus::ConsensusStrategy> DistributedEstimator::MakeStrategy(
    const consensus::CommGraph& graph) const {
  if (options_.method == Method::kProposed) {
    return std::make_unique<consensus::ProposedConsensus>(graph, options_.ci, options_.passive);
  }
  return std::make_unique<consensus::SotaConsensus>(options_.sota_weight);
}

consensus::AgentOptions DistributedEstimator::agent_options() const {
  consensus::AgentOptions agent_options;
  agent_options.ekf = options_.ekf;
  agent_options.window = options_.window;
  return agent_options;
}

consensus::ProtocolOptions DistributedEstimator::protocol_options() const {
  consensus::ProtocolOptions protocol_options;
  protocol_options.passive_listening = options_.passive_listening;
  return protocol_options;
}

filters::Belief DistributedEstimator::BeliefToEvaluate(const consensus::Agent& agent, double t,
                                                       bool messages_may_be_missed) const {
  bool behind = false;
  for (int target : agent.robots()) {
    // A neighbour's block is brought forward only by its RMIs (at the
    // inter-robot measurements and exchanges): a belief held at another
    // time than the evaluation's would be compared with the wrong truth.
    // One behind it is a lost RMI when messages are lost, and is then
    // evaluated at its zero-RMI prediction (Agent::BeliefAt).
    const double block_time = agent.BlockTime(target);
    const bool late = block_time < t - consensus::kSameInstant;
    behind |= late;
    if (block_time > t + consensus::kSameInstant || (late && !messages_may_be_missed)) {
      throw std::invalid_argument(
          name_ + ": at evaluation time " + std::to_string(t) + " s robot " +
          std::to_string(agent.id()) + "'s belief of robot " + std::to_string(target) + " is at " +
          std::to_string(block_time) +
          " s; evaluate at times of inter-robot measurements (the evaluation rate must "
          "divide their rate)");
    }
  }
  return behind ? agent.BeliefAt(t) : agent.FullBelief();
}

EstimatorOutput DistributedEstimator::Run(const Trial& trial,
                                          const std::vector<double>& eval_times) const {
  const consensus::CommGraph graph(trial.num_robots(), trial.edges());
  consensus::Protocol protocol(graph, MakeAgents(trial, graph, agent_options()),
                               MakeStrategy(graph), MakeTransport(trial), protocol_options());

  EstimatorOutput out;
  for (const consensus::Agent& agent : protocol.agents()) {
    std::vector<TrackedBelief> beliefs =
        EmptyBeliefs(agent.id(), agent.robots(), eval_times.size());
    out.beliefs.insert(out.beliefs.end(), beliefs.begin(), beliefs.end());
  }
  const auto on_event = [&](const TeamEvent& event) { Deliver(event, protocol); };
  const auto on_evaluate = [&](int k) {
    size_t b = 0;
    for (const consensus::Agent& agent : protocol.agents()) {
      const filters::Belief belief = BeliefToEvaluate(agent, eval_times[k], Lossy());
      for (size_t i = 0; i < agent.robots().size(); ++i) {
        Record(belief.mean, belief.covariance, out.beliefs[b++]);
      }
    }
  };
  Replay(trial, eval_times, on_event, on_evaluate);
  const consensus::TransportStats sent = protocol.transport().stats();
  out.communication.messages = sent.messages;
  out.communication.bytes = sent.bytes;
  out.communication.consensus_bytes = sent.state_bytes;
  out.communication.deliveries_lost = sent.lost;
  out.communication.exchanges = protocol.exchanges();
  out.communication.exchange_seconds = protocol.exchange_seconds();
  for (const consensus::Agent& agent : protocol.agents()) {
    for (const auto& [reason, count] : agent.rejected()) out.rejected[reason] += count;
  }
  for (const auto& [reason, count] : protocol.rejected()) out.rejected[reason] += count;
  return out;
}

}  // namespace dclipse::experiments
