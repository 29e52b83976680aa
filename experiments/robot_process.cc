#include "experiments/robot_process.h"

#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

#include <glog/logging.h>

#include "comm/lockstep.h"
#include "consensus/agent.h"
#include "consensus/comm_graph.h"
#include "consensus/robot_protocol.h"
#include "datasets/csv.h"

namespace dclipse::experiments {
namespace {

using comm::DdsSample;
using comm::DdsTopic;
using comm::SyncPoint;

constexpr std::int64_t kAll = std::numeric_limits<std::int64_t>::max();

bool Addressed(const DdsSample& sample, int robot) {
  for (int r : sample.receivers) {
    if (r == robot) return true;
  }
  return false;
}

class LockstepRobot {
 public:
  LockstepRobot(const RobotStream& stream, const DistributedEstimator& estimator,
                const RobotProcessOptions& options);
  RobotEstimates Run();

 private:
  int id() const { return rules_.id(); }
  // Processes the own events before sequence number `sequence`.
  void AdvanceTo(std::int64_t sequence);
  // Every evaluation before an event at t (Replay's rule).
  void EvaluateBefore(double t);
  void Evaluate();
  void Process(const TeamEvent& event);
  void OnTick(const SyncPoint& tick);
  void RmiRound(double t);
  void Exchange(long slot, double t);
  // The consensus sample of `sender` for this exchange, decoded, if it is
  // addressed to this robot and decodes.
  std::optional<consensus::SharedStateMessage> AwaitConsensus(int sender);
  SyncPoint NextPoint() const;
  void Acknowledge(const SyncPoint& next);
  void Count(const std::vector<std::uint8_t>& bytes, bool consensus);

  const RobotStream& stream_;
  const DistributedEstimator& estimator_;
  const RobotProcessOptions& options_;
  consensus::CommGraph graph_;
  consensus::Agent agent_;
  consensus::RobotProtocol rules_;
  comm::DdsNode node_;
  comm::Mailbox mailbox_;
  size_t cursor_ = 0;
  size_t next_eval_ = 0;
  std::uint64_t rmi_rounds_ = 0;
  std::map<int, std::uint64_t> consensus_sent_;  // per sender, what every robot counted
  RobotEstimates out_;
};

LockstepRobot::LockstepRobot(const RobotStream& stream, const DistributedEstimator& estimator,
                             const RobotProcessOptions& options)
    : stream_(stream),
      estimator_(estimator),
      options_(options),
      graph_(stream.start.num_robots, stream.start.edges),
      agent_(stream.start.robot, graph_.FullState(stream.start.robot), stream.start.initial,
             stream.start.models, estimator.agent_options()),
      rules_(stream.start.robot, graph_, estimator.MakeStrategy(graph_),
             estimator.protocol_options()),
      node_(stream.start.robot, options.dds),
      mailbox_(node_, options.start_timeout, [](DdsTopic topic, int sender) {
        return topic != DdsTopic::kClock || sender == comm::kCoordinator;
      }) {
  if (estimator.lossy()) {
    throw std::invalid_argument(
        "a robot process does not lose messages at random (the loss probabilities must be 0)");
  }
  out_.observer = id();
  out_.times = options.eval_times;
  out_.beliefs = EmptyBeliefs(id(), agent_.robots(), options.eval_times.size());
}

void LockstepRobot::Count(const std::vector<std::uint8_t>& bytes, bool consensus) {
  ++out_.communication.messages;
  out_.communication.bytes += static_cast<long>(bytes.size());
  if (consensus) out_.communication.consensus_bytes += static_cast<long>(bytes.size());
}

void LockstepRobot::Evaluate() {
  const filters::Belief belief =
      estimator_.BeliefToEvaluate(agent_, options_.eval_times[next_eval_]);
  for (TrackedBelief& tracked : out_.beliefs) Record(belief.mean, belief.covariance, tracked);
  ++next_eval_;
}

void LockstepRobot::EvaluateBefore(double t) {
  while (next_eval_ < options_.eval_times.size() &&
         options_.eval_times[next_eval_] < t - consensus::kSameInstant) {
    Evaluate();
  }
}

void LockstepRobot::Process(const TeamEvent& event) {
  const double t = event.time;
  std::visit(Overloaded{
                 [&](const RobotInput& input) { agent_.OnInput(input.u, input.dt, t); },
                 [&](const RobotMeasurement& measurement) {
                   agent_.OnMeasurement(*measurement.factor, t);
                 },
                 [&](const ExchangeSlot& slot) {
                   if (!graph_.edges().empty()) {
                     throw std::logic_error("robot " + std::to_string(id()) + ": slot " +
                                            std::to_string(slot.index) + " passed without a tick");
                   }
                 },
             },
             event.data);
}

void LockstepRobot::AdvanceTo(std::int64_t sequence) {
  while (cursor_ < stream_.events.size() && stream_.events[cursor_].sequence < sequence) {
    const TeamEvent& event = stream_.events[cursor_].event;
    EvaluateBefore(event.time);
    Process(event);
    ++cursor_;
  }
}

SyncPoint LockstepRobot::NextPoint() const {
  for (size_t k = cursor_; k < stream_.events.size(); ++k) {
    const StreamEvent& next = stream_.events[k];
    const auto* slot = std::get_if<ExchangeSlot>(&next.event.data);
    const auto* measurement = std::get_if<RobotMeasurement>(&next.event.data);
    const bool sync = (slot != nullptr && !graph_.edges().empty()) ||
                      (measurement != nullptr &&
                       consensus::RobotProtocol::IsInterRobot(id(), *measurement->factor) &&
                       rules_.RmiRoundDue(next.event.time));
    if (sync) return {next.sequence, next.event.time};
  }
  return {};
}

void LockstepRobot::RmiRound(double t) {
  const std::optional<consensus::RmiMessage> rmi = rules_.StartRmiRound(agent_, t);
  ++rmi_rounds_;
  std::vector<std::uint8_t> bytes;
  if (rmi) {
    bytes = consensus::Serialize(*rmi);
    Count(bytes, false);
  }
  node_.Write(DdsTopic::kRmi, bytes, rmi ? rules_.RmiReceivers() : std::vector<int>{});
  for (int sender = 1; sender <= graph_.num_robots(); ++sender) {
    if (sender == id()) continue;
    const DdsSample sample = mailbox_.Await(DdsTopic::kRmi, sender, rmi_rounds_);
    if (sample.bytes.empty() || !Addressed(sample, id())) continue;
    try {
      agent_.OnRmi(consensus::DeserializeRmi(sample.bytes));
    } catch (const std::invalid_argument& e) {
      ++out_.rejected["rmi/undecodable"];
      LOG_FIRST_N(WARNING, 20) << "robot " << id() << ": rmi/undecodable: " << e.what();
    }
  }
}

std::optional<consensus::SharedStateMessage> LockstepRobot::AwaitConsensus(int sender) {
  const DdsSample sample = mailbox_.Await(DdsTopic::kConsensus, sender, ++consensus_sent_[sender]);
  if (!Addressed(sample, id())) return std::nullopt;
  try {
    return consensus::DeserializeSharedState(sample.bytes);
  } catch (const std::invalid_argument& e) {
    ++out_.rejected["consensus/undecodable"];
    LOG_FIRST_N(WARNING, 20) << "robot " << id() << ": consensus/undecodable: " << e.what();
    return std::nullopt;
  }
}

void LockstepRobot::Exchange(long slot, double t) {
  const consensus::Edge& edge = graph_.EdgeOfSlot(slot);
  std::optional<consensus::SharedStateMessage> heard[2];
  const int partners[2] = {edge.first, edge.second};
  for (int k = 0; k < 2; ++k) {
    if (partners[k] != id()) continue;
    const int partner = partners[1 - k];
    const consensus::SharedStateMessage out = rules_.Outgoing(agent_, partner, t);
    const std::vector<std::uint8_t> bytes = consensus::Serialize(out);
    Count(bytes, true);
    node_.Write(DdsTopic::kConsensus, bytes, rules_.ConsensusReceivers(out, partner));
    ++consensus_sent_[id()];
    heard[k] = consensus::DeserializeSharedState(bytes);  // the copy its receivers get
  }
  for (int k = 0; k < 2; ++k) {
    if (partners[k] != id()) heard[k] = AwaitConsensus(partners[k]);
  }
  if (id() == edge.first || id() == edge.second) ++out_.communication.exchanges;
  rules_.OnExchange(agent_, edge, heard[0] ? &*heard[0] : nullptr, heard[1] ? &*heard[1] : nullptr,
                    t);
}

void LockstepRobot::OnTick(const SyncPoint& tick) {
  AdvanceTo(tick.sequence);
  EvaluateBefore(tick.time);
  if (rules_.RmiRoundDue(tick.time)) RmiRound(tick.time);
  if (cursor_ < stream_.events.size() && stream_.events[cursor_].sequence == tick.sequence) {
    const auto* slot = std::get_if<ExchangeSlot>(&stream_.events[cursor_].event.data);
    if (slot != nullptr) {
      Exchange(slot->index, tick.time);
      ++cursor_;
    }
  }
}

void LockstepRobot::Acknowledge(const SyncPoint& next) {
  node_.Write(DdsTopic::kClock, comm::EncodeAck(next), {comm::kCoordinator});
}

RobotEstimates LockstepRobot::Run() {
  comm::WaitForNodes(node_, static_cast<std::uint32_t>(graph_.num_robots()),
                     options_.start_timeout);
  Acknowledge(NextPoint());
  for (std::uint64_t n = 1;; ++n) {
    const SyncPoint tick =
        comm::DecodeTick(mailbox_.Await(DdsTopic::kClock, comm::kCoordinator, n).bytes);
    if (n == 1) mailbox_.set_timeout(options_.timeout);
    out_.ticks = static_cast<long>(n);
    if (tick.none()) break;
    OnTick(tick);
    Acknowledge(NextPoint());
  }
  AdvanceTo(kAll);
  while (next_eval_ < options_.eval_times.size()) Evaluate();
  for (const auto& [reason, count] : agent_.rejected()) out_.rejected[reason] += count;
  Acknowledge({});  // the finish's: this robot's replay is done
  return std::move(out_);
}

constexpr const char* kEstimatesHeader = "dclipse.robot_estimates.v1";

// One line of an estimates file, read field by field.
class Line {
 public:
  Line(const std::string& path, long number, const std::string& text)
      : path_(path), number_(number), in_(text) {}

  std::string Word(const std::string& field) {
    std::string word;
    if (!(in_ >> word)) Fail(field, "missing (a truncated record)");
    return word;
  }
  void Expect(const std::string& tag) {
    const std::string found = Word("tag");
    if (found != tag) Fail("tag", "\"" + found + "\" where \"" + tag + "\" was expected");
  }
  long Integer(const std::string& field) {
    return datasets::ParseInteger(Word(field), {path_, number_, field});
  }
  double Double(const std::string& field) {
    return datasets::ParseFinite(Word(field), {path_, number_, field});
  }
  void Done() {
    std::string extra;
    if (in_ >> extra) Fail("", "extra field \"" + extra + "\"");
  }
  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw datasets::DataFileError(path_, number_, field, problem);
  }

 private:
  const std::string& path_;
  long number_;
  std::istringstream in_;
};

lie::GroupKind GroupOf(Line& line) {
  const std::string name = line.Word("group");
  for (int k = 0; k <= static_cast<int>(lie::GroupKind::kEuclidean); ++k) {
    if (name == lie::GroupName(static_cast<lie::GroupKind>(k)))
      return static_cast<lie::GroupKind>(k);
  }
  line.Fail("group", "unknown group \"" + name + "\"");
}

void ReadEstimate(Line& line, RobotEstimates& estimates) {
  line.Expect("estimate");
  const long target = line.Integer("target");
  const long k = line.Integer("k");
  const size_t num_times = estimates.times.size();
  if (estimates.beliefs.empty() || estimates.beliefs.back().mean.size() == num_times) {
    // The next target's estimates, after every time of the previous one's.
    if (!estimates.beliefs.empty() && target <= estimates.beliefs.back().target) {
      line.Fail("target", "targets must ascend");
    }
    estimates.beliefs.push_back({estimates.observer, static_cast<int>(target), {}, {}});
  } else if (estimates.beliefs.back().target != target) {
    line.Fail("target", "target " + std::to_string(estimates.beliefs.back().target) + " has " +
                            std::to_string(estimates.beliefs.back().mean.size()) + " of " +
                            std::to_string(num_times) + " estimates");
  }
  TrackedBelief& belief = estimates.beliefs.back();
  if (k != static_cast<long>(belief.mean.size())) {
    line.Fail("k",
              std::to_string(k) + " where " + std::to_string(belief.mean.size()) + " was expected");
  }
  const lie::GroupKind kind = GroupOf(line);
  const long size = line.Integer("ambient_size");
  lie::BlockValue value = lie::BlankValue(kind, size);
  if (size < 1 || size != lie::AmbientSize(value)) line.Fail("ambient_size", "wrong size");
  for (long i = 0; i < size; ++i) lie::MutableAmbientData(value)[i] = line.Double("value");
  const long dim = line.Integer("dim");
  if (dim != lie::TangentDim(value)) line.Fail("dim", "not the group's tangent dimension");
  Eigen::MatrixXd covariance(dim, dim);
  for (long i = 0; i < dim * dim; ++i) covariance(i / dim, i % dim) = line.Double("covariance");
  line.Done();
  belief.mean.push_back(std::move(value));
  belief.covariance.push_back(std::move(covariance));
}

}  // namespace

void WriteRobotEstimates(const RobotEstimates& estimates, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw datasets::DataFileError(path, 0, "", "cannot be written");
  out << kEstimatesHeader << "\nobserver " << estimates.observer << "\ntimes "
      << estimates.times.size();
  for (double t : estimates.times) out << ' ' << datasets::FormatDouble(t);
  const CommunicationTotals& sent = estimates.communication;
  out << "\nsent " << sent.messages << ' ' << sent.bytes << ' ' << sent.consensus_bytes << ' '
      << sent.exchanges << '\n';
  long count = 0;
  for (const TrackedBelief& belief : estimates.beliefs) {
    for (size_t k = 0; k < belief.mean.size(); ++k, ++count) {
      const lie::BlockValue& value = belief.mean[k];
      out << "estimate " << belief.target << ' ' << k << ' ' << lie::GroupName(value) << ' '
          << lie::AmbientSize(value);
      for (int i = 0; i < lie::AmbientSize(value); ++i) {
        out << ' ' << datasets::FormatDouble(lie::AmbientData(value)[i]);
      }
      const Eigen::MatrixXd& p = belief.covariance[k];
      out << ' ' << p.rows();
      for (Eigen::Index i = 0; i < p.size(); ++i) {
        out << ' ' << datasets::FormatDouble(p(i / p.cols(), i % p.cols()));
      }
      out << '\n';
    }
  }
  out << "end " << count << '\n';
  if (!out.flush()) throw datasets::DataFileError(path, 0, "", "cannot be written");
}

RobotEstimates ReadRobotEstimates(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw datasets::DataFileError(path, 0, "", "cannot be read");
  RobotEstimates estimates;
  std::string text;
  long number = 0;
  const auto next = [&]() {
    if (!std::getline(in, text)) {
      throw datasets::DataFileError(path, number + 1, "", "truncated: no end record");
    }
    return Line(path, ++number, text);
  };
  {
    Line header = next();
    header.Expect(kEstimatesHeader);
    header.Done();
  }
  {
    Line observer = next();
    observer.Expect("observer");
    estimates.observer = static_cast<int>(observer.Integer("observer"));
    observer.Done();
  }
  {
    Line times = next();
    times.Expect("times");
    const long count = times.Integer("count");
    for (long k = 0; k < count; ++k) estimates.times.push_back(times.Double("time"));
    times.Done();
  }
  {
    Line sent = next();
    sent.Expect("sent");
    CommunicationTotals& totals = estimates.communication;
    totals.messages = sent.Integer("messages");
    totals.bytes = sent.Integer("bytes");
    totals.consensus_bytes = sent.Integer("consensus_bytes");
    totals.exchanges = sent.Integer("exchanges");
    sent.Done();
  }
  long count = 0;
  for (;;) {
    Line line = next();
    if (text.rfind("end", 0) == 0) {
      line.Expect("end");
      if (line.Integer("num_estimates") != count) line.Fail("num_estimates", "differs");
      if (!estimates.beliefs.empty() &&
          estimates.beliefs.back().mean.size() != estimates.times.size()) {
        line.Fail("", "the last target's estimates are incomplete");
      }
      line.Done();
      break;
    }
    ReadEstimate(line, estimates);
    ++count;
  }
  if (std::getline(in, text)) throw datasets::DataFileError(path, number + 1, "", "after the end");
  return estimates;
}

RobotEstimates RunLockstepRobot(const RobotStream& stream, const DistributedEstimator& estimator,
                                const RobotProcessOptions& options) {
  LockstepRobot robot(stream, estimator, options);
  RobotEstimates estimates = robot.Run();
  return estimates;
}

}  // namespace dclipse::experiments
