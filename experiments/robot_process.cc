#include "experiments/robot_process.h"

#include <algorithm>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <variant>

#include <glog/logging.h>

#include "comm/lockstep.h"
#include "comm/real_time.h"
#include "consensus/agent.h"
#include "consensus/comm_graph.h"
#include "consensus/robot_protocol.h"
#include "datasets/csv.h"
#include "experiments/text_records.h"

namespace dclipse::experiments {
namespace {

using Clock = std::chrono::steady_clock;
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

// What a robot does at its synchronization points, in either clock mode
// (the header's rules); a mode says when a point is processed and how long
// a sample is awaited.
class RobotReplay {
 public:
  // `real_time`: the other robots' clock samples (their ready samples) are
  // awaited, not only the coordinator's.
  RobotReplay(const RobotStream& stream, const DistributedEstimator& estimator,
              const RobotProcessOptions& options, bool real_time);
  virtual ~RobotReplay() = default;

 protected:
  int id() const { return rules_.id(); }
  // Another robot's sample: lockstep waits for it, real time until the
  // point's deadline (nullopt: missed).
  virtual std::optional<DdsSample> Receive(DdsTopic topic, int sender, std::uint64_t number) = 0;
  // Before an event or point at trial time t is processed: real time waits
  // for its wall time.
  virtual void WaitFor(double /*t*/) {}
  // Whether a measurement is fused: real time rejects one of a stopped robot.
  virtual bool Usable(const factors::Factor& /*factor*/) { return true; }
  // A delivery delayed by `delay` s after the point's instant: real time
  // waits for it.
  virtual void Arrive(double /*delay*/) {}
  // Whether a block of a neighbour may be behind at an evaluation.
  virtual bool MessagesMayBeMissed() const { return lossy_; }

  // Processes the own events before sequence number `sequence`.
  void AdvanceTo(std::int64_t sequence);
  // The point (s, t): the own events before s, then its RMI round and its
  // exchange.
  void AtPoint(const SyncPoint& point);
  // The next round or exchange slot, or none.
  SyncPoint NextPoint() const;
  // The rest of the events and evaluations; the output.
  RobotEstimates Finish();
  // Counts a rejected input under `key` and logs why (the first 20).
  void Reject(const std::string& key, const std::string& detail);

  const RobotStream& stream_;
  const DistributedEstimator& estimator_;
  const RobotProcessOptions& options_;
  consensus::CommGraph graph_;
  consensus::Agent agent_;
  consensus::RobotProtocol rules_;
  comm::DdsNode node_;
  comm::Mailbox mailbox_;
  RobotEstimates out_;

 private:
  void EvaluateBefore(double t);
  void Evaluate();
  void Process(const TeamEvent& event);
  void RmiRound(double t);
  void Exchange(long slot, double t);
  // The consensus sample of `sender` for this exchange, decoded, if it is
  // addressed to this robot, reached it and decodes.
  std::optional<consensus::SharedStateMessage> AwaitConsensus(int sender);
  // Whether a delivery to this robot is lost at random or late (the
  // header's "Loss and delay").
  bool Lose(double probability);
  void Count(const std::vector<std::uint8_t>& bytes, bool consensus);
  // The bytes to write: with probability options_.corrupt_probability a
  // message (not an empty RMI sample) cut short by its last byte, which no
  // receiver decodes (the header's "Faults").
  std::vector<std::uint8_t> MaybeCorrupt(std::vector<std::uint8_t> bytes);

  size_t cursor_ = 0;      // the next own event
  size_t next_round_ = 0;  // the next round record
  size_t next_eval_ = 0;
  std::uint64_t rmi_rounds_ = 0;
  std::map<int, std::uint64_t> consensus_sent_;  // per sender, what every robot counted
  bool lossy_;
  std::mt19937_64 rng_;
  std::mt19937_64 corrupt_rng_;
};

// A robot's generator for one purpose, from the trial's key and its id.
std::mt19937_64 RobotGenerator(const Trial::Key& key, int robot, std::uint64_t purpose) {
  std::seed_seq seed{static_cast<std::uint64_t>(key.seed), static_cast<std::uint64_t>(key.index),
                     purpose, static_cast<std::uint64_t>(robot)};
  return std::mt19937_64(seed);
}
constexpr std::uint64_t kRobotLossPurpose = 2;  // DistributedEstimator's is 1
constexpr std::uint64_t kRobotCorruptionPurpose = 3;

RobotReplay::RobotReplay(const RobotStream& stream, const DistributedEstimator& estimator,
                         const RobotProcessOptions& options, bool real_time)
    : stream_(stream),
      estimator_(estimator),
      options_(options),
      graph_(stream.start.num_robots, stream.start.edges),
      agent_(stream.start.robot, graph_.FullState(stream.start.robot), stream.start.initial,
             stream.start.models, estimator.agent_options()),
      rules_(stream.start.robot, graph_, estimator.MakeStrategy(graph_),
             estimator.protocol_options()),
      node_(stream.start.robot, options.dds),
      mailbox_(node_, options.start_timeout, stream.start.num_robots,
               [real_time](DdsTopic topic, int sender) {
                 // The coordinator writes ticks only; real-time robots, ready samples too.
                 return topic == DdsTopic::kClock ? sender == comm::kCoordinator || real_time
                                                  : sender != comm::kCoordinator;
               }),
      lossy_(estimator.lossy() || options.corrupt_probability > 0.0),
      rng_(RobotGenerator(stream.start.key, stream.start.robot, kRobotLossPurpose)),
      corrupt_rng_(RobotGenerator(stream.start.key, stream.start.robot, kRobotCorruptionPurpose)) {
  if (!(options.corrupt_probability >= 0.0 && options.corrupt_probability <= 1.0)) {
    throw std::invalid_argument("the corruption probability must be in [0, 1]");
  }
  out_.observer = id();
  out_.key = stream.start.key;
  out_.times = options.eval_times;
  out_.beliefs = EmptyBeliefs(id(), agent_.robots(), options.eval_times.size());
}

void RobotReplay::Count(const std::vector<std::uint8_t>& bytes, bool consensus) {
  ++out_.communication.messages;
  out_.communication.bytes += static_cast<long>(bytes.size());
  if (consensus) out_.communication.consensus_bytes += static_cast<long>(bytes.size());
}

std::vector<std::uint8_t> RobotReplay::MaybeCorrupt(std::vector<std::uint8_t> bytes) {
  if (bytes.empty() || !(options_.corrupt_probability > 0.0)) return bytes;
  if (consensus::Uniform53(corrupt_rng_) < options_.corrupt_probability) bytes.pop_back();
  return bytes;
}

void RobotReplay::Reject(const std::string& key, const std::string& detail) {
  ++out_.rejected[key];
  LOG_FIRST_N(WARNING, 20) << "robot " << id() << ": " << key << ": " << detail;
}

bool RobotReplay::Lose(double probability) {
  const consensus::DelayModel& delay = estimator_.message_delay();
  const bool lost = probability > 0.0 && consensus::Uniform53(rng_) < probability;
  const double delayed = lost ? 0.0 : consensus::DrawDelay(delay, rng_);
  if (lost || delayed > delay.deadline_s) {
    ++out_.communication.deliveries_lost;
    return true;
  }
  if (delayed > 0.0) Arrive(delayed);
  return false;
}

void RobotReplay::Evaluate() {
  const filters::Belief belief =
      estimator_.BeliefToEvaluate(agent_, options_.eval_times[next_eval_], MessagesMayBeMissed());
  for (TrackedBelief& tracked : out_.beliefs) Record(belief.mean, belief.covariance, tracked);
  ++next_eval_;
}

void RobotReplay::EvaluateBefore(double t) {
  while (next_eval_ < options_.eval_times.size() &&
         options_.eval_times[next_eval_] < t - consensus::kSameInstant) {
    Evaluate();
  }
}

void RobotReplay::Process(const TeamEvent& event) {
  const double t = event.time;
  std::visit(Overloaded{
                 [&](const RobotInput& input) { agent_.OnInput(input.u, input.dt, t); },
                 [&](const RobotMeasurement& measurement) {
                   if (Usable(*measurement.factor)) agent_.OnMeasurement(*measurement.factor, t);
                 },
                 [&](const ExchangeSlot& slot) {
                   if (!graph_.edges().empty()) {
                     throw std::logic_error("robot " + std::to_string(id()) + ": slot " +
                                            std::to_string(slot.index) + " passed without a point");
                   }
                 },
             },
             event.data);
}

void RobotReplay::AdvanceTo(std::int64_t sequence) {
  while (cursor_ < stream_.events.size() && stream_.events[cursor_].sequence < sequence) {
    const TeamEvent& event = stream_.events[cursor_].event;
    WaitFor(event.time);
    EvaluateBefore(event.time);
    Process(event);
    ++cursor_;
  }
}

SyncPoint RobotReplay::NextPoint() const {
  SyncPoint next;
  if (next_round_ < stream_.rounds.size()) {
    next = {stream_.rounds[next_round_].sequence, stream_.rounds[next_round_].time};
  }
  if (graph_.edges().empty()) return next;
  for (size_t k = cursor_; k < stream_.events.size(); ++k) {
    const StreamEvent& event = stream_.events[k];
    if (!next.none() && event.sequence >= next.sequence) break;  // the round first
    if (std::holds_alternative<ExchangeSlot>(event.event.data)) {
      return {event.sequence, event.event.time};
    }
  }
  return next;
}

void RobotReplay::RmiRound(double t) {
  const std::optional<consensus::RmiMessage> rmi = rules_.StartRmiRound(agent_, t);
  ++rmi_rounds_;
  std::vector<std::uint8_t> bytes;
  if (rmi) {
    bytes = consensus::Serialize(*rmi);
    Count(bytes, false);
  }
  node_.Write(DdsTopic::kRmi, MaybeCorrupt(bytes),
              rmi ? rules_.RmiReceivers() : std::vector<int>{});
  for (int sender = 1; sender <= graph_.num_robots(); ++sender) {
    if (sender == id()) continue;
    const std::optional<DdsSample> sample = Receive(DdsTopic::kRmi, sender, rmi_rounds_);
    if (!sample || sample->bytes.empty() || !Addressed(*sample, id())) continue;
    if (Lose(estimator_.message_loss().rmi)) continue;
    try {
      agent_.OnRmi(consensus::DeserializeRmi(sample->bytes));
    } catch (const std::invalid_argument& e) {
      Reject("rmi/undecodable", e.what());
    }
  }
}

std::optional<consensus::SharedStateMessage> RobotReplay::AwaitConsensus(int sender) {
  const std::optional<DdsSample> sample =
      Receive(DdsTopic::kConsensus, sender, ++consensus_sent_[sender]);
  if (!sample || !Addressed(*sample, id())) return std::nullopt;
  if (Lose(estimator_.message_loss().consensus)) return std::nullopt;
  try {
    return consensus::DeserializeSharedState(sample->bytes);
  } catch (const std::invalid_argument& e) {
    Reject("consensus/undecodable", e.what());
    return std::nullopt;
  }
}

void RobotReplay::Exchange(long slot, double t) {
  const consensus::Edge& edge = graph_.EdgeOfSlot(slot);
  std::optional<consensus::SharedStateMessage> heard[2];
  const int partners[2] = {edge.first, edge.second};
  for (int k = 0; k < 2; ++k) {
    if (partners[k] != id()) continue;
    const int partner = partners[1 - k];
    const consensus::SharedStateMessage message = rules_.Outgoing(agent_, partner, t);
    const std::vector<std::uint8_t> bytes = consensus::Serialize(message);
    Count(bytes, true);
    node_.Write(DdsTopic::kConsensus, MaybeCorrupt(bytes),
                rules_.ConsensusReceivers(message, partner));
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

void RobotReplay::AtPoint(const SyncPoint& point) {
  AdvanceTo(point.sequence);
  WaitFor(point.time);
  EvaluateBefore(point.time);
  ++out_.points;
  if (rules_.RmiRoundDue(point.time)) RmiRound(point.time);
  if (next_round_ < stream_.rounds.size() &&
      stream_.rounds[next_round_].sequence == point.sequence) {
    ++next_round_;
    return;  // a round precedes its event, which is no slot
  }
  if (cursor_ < stream_.events.size() && stream_.events[cursor_].sequence == point.sequence) {
    const auto* slot = std::get_if<ExchangeSlot>(&stream_.events[cursor_].event.data);
    if (slot != nullptr) {
      const auto start = Clock::now();
      Exchange(slot->index, point.time);
      out_.communication.exchange_seconds +=
          std::chrono::duration<double>(Clock::now() - start).count();
      ++out_.slots;
      ++cursor_;
    }
  }
}

RobotEstimates RobotReplay::Finish() {
  AdvanceTo(kAll);
  while (next_eval_ < options_.eval_times.size()) Evaluate();
  for (const auto& [reason, count] : agent_.rejected()) out_.rejected[reason] += count;
  const std::pair<const char*, long> samples[] = {{"sample/foreign", mailbox_.foreign()},
                                                  {"sample/late", mailbox_.late()}};
  for (const auto& [reason, count] : samples) {
    if (count > 0) out_.rejected[reason] = count;
  }
  return std::move(out_);
}

// Lockstep (comm/lockstep.h): a point on the coordinator's tick.
class LockstepRobot final : public RobotReplay {
 public:
  LockstepRobot(const RobotStream& stream, const DistributedEstimator& estimator,
                const RobotProcessOptions& options)
      : RobotReplay(stream, estimator, options, false) {}

  RobotEstimates Run() {
    comm::WaitForNodes(node_, comm::OtherNodes(id(), graph_.num_robots(), true),
                       options_.start_timeout);
    Acknowledge(NextPoint());
    for (std::uint64_t n = 1;; ++n) {
      const SyncPoint tick =
          comm::DecodeTick(mailbox_.Await(DdsTopic::kClock, comm::kCoordinator, n).bytes);
      if (n == 1) mailbox_.set_timeout(options_.timeout);
      if (tick.none()) break;
      AtPoint(tick);
      Acknowledge(NextPoint());
    }
    RobotEstimates estimates = Finish();
    Acknowledge({});  // the finish's: this robot's replay is done
    return estimates;
  }

 private:
  std::optional<DdsSample> Receive(DdsTopic topic, int sender, std::uint64_t number) override {
    return mailbox_.Await(topic, sender, number);
  }
  void Acknowledge(const SyncPoint& next) {
    node_.Write(DdsTopic::kClock, comm::EncodeAck(next), {comm::kCoordinator});
  }
};

// Real time (comm/real_time.h): a point at its wall time, samples until its
// deadline.
class RealTimeRobot final : public RobotReplay {
 public:
  RealTimeRobot(const RobotStream& stream, const DistributedEstimator& estimator,
                const RobotProcessOptions& options)
      : RobotReplay(stream, estimator, options, true) {
    if (!(options.real_time_factor > 0.0) || options.silent_points < 1) {
      throw std::invalid_argument(
          "RunRealTimeRobot: real_time_factor and silent_points must be positive");
    }
  }

  RobotEstimates Run() {
    comm::WaitForNodes(node_, comm::OtherNodes(id(), graph_.num_robots(), false),
                       options_.start_timeout);
    start_ = comm::AgreeOnStart(node_, mailbox_, graph_.num_robots(), options_.start_margin);
    auto last_report = Clock::now();
    for (SyncPoint point = NextPoint(); !point.none(); point = NextPoint()) {
      time_ = point.time;
      AtPoint(point);
      if (options_.progress != nullptr && Clock::now() - last_report > std::chrono::seconds(1)) {
        last_report = Clock::now();
        *options_.progress << "robot " << id() << ": t = " << time_ << " s, at most " << out_.lag_s
                           << " s late" << std::endl;
      }
    }
    RobotEstimates estimates = Finish();
    // A stopped robot's reader never acknowledges: wait a little only.
    node_.WaitForAcknowledgements(
        std::chrono::duration_cast<std::chrono::milliseconds>(10 * Deadline()));
    return estimates;
  }

 private:
  std::chrono::system_clock::time_point WallTime(double t) const {
    return start_ + std::chrono::duration_cast<std::chrono::system_clock::duration>(
                        std::chrono::duration<double>(t / options_.real_time_factor));
  }
  std::chrono::system_clock::duration Deadline() const {
    return std::chrono::duration_cast<std::chrono::system_clock::duration>(
        std::chrono::duration<double>(estimator_.message_delay().deadline_s));
  }
  void Arrive(double delay) override {
    std::this_thread::sleep_until(WallTime(time_ + delay * options_.real_time_factor));
  }
  void WaitFor(double t) override {
    const auto wall = WallTime(t);
    const auto now = std::chrono::system_clock::now();
    if (now < wall) {
      std::this_thread::sleep_until(wall);
    } else {
      out_.lag_s = std::max(out_.lag_s, std::chrono::duration<double>(now - wall).count());
    }
  }
  std::optional<DdsSample> Receive(DdsTopic topic, int sender, std::uint64_t number) override {
    if (out_.stopped.count(sender) > 0) {
      ++out_.communication.deliveries_lost;
      return std::nullopt;
    }
    // The point's deadline on the steady clock (a wall-clock step does not
    // stretch it).
    const auto remaining = WallTime(time_) + Deadline() - std::chrono::system_clock::now();
    mailbox_.DropLate(topic, sender, number);
    std::optional<DdsSample> sample =
        mailbox_.AwaitUntil(topic, sender, number,
                            Clock::now() + std::chrono::duration_cast<Clock::duration>(remaining));
    if (sample) {
      silent_[sender] = 0;
      return sample;
    }
    ++out_.communication.deliveries_lost;
    LOG_FIRST_N(WARNING, 20) << "robot " << id() << ": missed sample " << number << " of robot "
                             << sender << " on " << comm::TopicName(topic) << " at t = " << time_
                             << " s";
    if (++silent_[sender] >= options_.silent_points) {
      out_.stopped[sender] = time_;
      LOG(WARNING) << "robot " << id() << ": robot " << sender << " has been silent for "
                   << silent_[sender] << " samples: taken to have stopped at t = " << time_ << " s";
    }
    return std::nullopt;
  }
  bool Usable(const factors::Factor& factor) override {
    for (const factors::BlockSpec& spec : factor.blocks()) {
      if (out_.stopped.count(spec.key.robot) > 0) {
        Reject("measurement/robot_stopped", "robot " + std::to_string(spec.key.robot) +
                                                " has stopped: " + factor.type() +
                                                " at t = " + std::to_string(time_) + " s");
        return false;
      }
    }
    return true;
  }
  bool MessagesMayBeMissed() const override { return true; }

  std::chrono::system_clock::time_point start_;
  double time_ = 0.0;  // the point being processed
  std::map<int, int> silent_;
};

constexpr const char* kEstimatesHeader = "dclipse.robot_estimates.v2";

void ReadEstimate(TextRecord& line, RobotEstimates& estimates) {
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
  const lie::GroupKind kind = ReadGroup(line, "group");
  const long size = line.Integer("ambient_size");
  lie::BlockValue value = lie::BlankValue(kind, size);
  if (size < 1 || size != lie::AmbientSize(value)) line.Fail("ambient_size", "wrong size");
  for (long i = 0; i < size; ++i) lie::MutableAmbientData(value)[i] = line.Finite("value");
  const long dim = line.Integer("dim");
  if (dim != lie::TangentDim(value)) line.Fail("dim", "not the group's tangent dimension");
  Eigen::MatrixXd covariance(dim, dim);
  for (long i = 0; i < dim * dim; ++i) covariance(i / dim, i % dim) = line.Finite("covariance");
  line.Done();
  belief.mean.push_back(std::move(value));
  belief.covariance.push_back(std::move(covariance));
}

}  // namespace

void WriteRobotEstimates(const RobotEstimates& estimates, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw datasets::DataFileError(path, 0, "", "cannot be written");
  out << kEstimatesHeader << "\nobserver " << estimates.observer << "\ntrial " << estimates.key.seed
      << ' ' << estimates.key.index << "\ntimes " << estimates.times.size();
  for (double t : estimates.times) out << ' ' << datasets::FormatDouble(t);
  const CommunicationTotals& sent = estimates.communication;
  out << "\ncommunication " << sent.messages << ' ' << sent.bytes << ' ' << sent.consensus_bytes
      << ' ' << sent.exchanges << ' ' << sent.deliveries_lost << ' '
      << datasets::FormatDouble(sent.exchange_seconds) << '\n';
  for (const auto& [reason, count] : estimates.rejected) {
    out << "rejected " << reason << ' ' << count << '\n';
  }
  for (const auto& [robot, time] : estimates.stopped) {
    out << "stopped " << robot << ' ' << datasets::FormatDouble(time) << '\n';
  }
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
  TextRecordSource source(path);
  source.ExpectMagic(kEstimatesHeader, "a robot's estimates");
  RobotEstimates estimates;
  {
    TextRecord observer = source.Expect("observer");
    estimates.observer = static_cast<int>(observer.Integer("observer"));
    observer.Done();
  }
  {
    TextRecord trial = source.Expect("trial");
    estimates.key.seed = trial.Unsigned("seed");
    estimates.key.index = static_cast<int>(trial.Integer("index"));
    trial.Done();
  }
  {
    TextRecord times = source.Expect("times");
    const long count = times.Integer("count", 0);
    for (long k = 0; k < count; ++k) estimates.times.push_back(times.Finite("time"));
    times.Done();
  }
  {
    TextRecord sent = source.Expect("communication");
    CommunicationTotals& totals = estimates.communication;
    totals.messages = sent.Integer("messages");
    totals.bytes = sent.Integer("bytes");
    totals.consensus_bytes = sent.Integer("consensus_bytes");
    totals.exchanges = sent.Integer("exchanges");
    totals.deliveries_lost = sent.Integer("lost");
    totals.exchange_seconds = sent.Finite("exchange_seconds");
    sent.Done();
  }
  while (std::optional<TextRecord> rejected = source.NextIf("rejected")) {
    const std::string reason(rejected->Next("reason"));
    estimates.rejected[reason] = rejected->Integer("count");
    rejected->Done();
  }
  while (std::optional<TextRecord> stopped = source.NextIf("stopped")) {
    const long robot = stopped->Integer("robot");
    estimates.stopped[static_cast<int>(robot)] = stopped->Finite("time");
    stopped->Done();
  }
  for (long count = 0;; ++count) {
    std::optional<TextRecord> line = source.Next();
    if (!line) {
      throw datasets::DataFileError(path, source.line() + 1, "", "truncated: no end record");
    }
    if (line->tag() == "end") {
      if (line->Integer("num_estimates") != count) line->Fail("num_estimates", "differs");
      if (!estimates.beliefs.empty() &&
          estimates.beliefs.back().mean.size() != estimates.times.size()) {
        line->Fail("", "the last target's estimates are incomplete");
      }
      line->Done();
      break;
    }
    if (line->tag() != "estimate") {
      line->Fail("", "expected an \"estimate\" or \"end\" record, found \"" + line->tag() + "\"");
    }
    ReadEstimate(*line, estimates);
  }
  if (std::optional<TextRecord> after = source.Next()) after->Fail("", "after the end");
  return estimates;
}

RobotProcessesEstimator::RobotProcessesEstimator(std::string name, std::vector<std::string> paths)
    : name_(std::move(name)), paths_(std::move(paths)) {}

EstimatorOutput RobotProcessesEstimator::Run(const Trial& trial,
                                             const std::vector<double>& eval_times) const {
  EstimatorOutput out;
  std::set<int> observers;
  for (const std::string& path : paths_) {
    RobotEstimates robot = ReadRobotEstimates(path);
    const auto refuse = [&](const std::string& problem) {
      throw std::invalid_argument(path + ": " + problem);
    };
    if (robot.key.seed != trial.key().seed || robot.key.index != trial.key().index) {
      refuse("the estimates of trial (" + std::to_string(robot.key.seed) + ", " +
             std::to_string(robot.key.index) + "), not of this one (" +
             std::to_string(trial.key().seed) + ", " + std::to_string(trial.key().index) + ")");
    }
    if (robot.times != eval_times) refuse("evaluation times other than the study's");
    if (robot.observer < 1 || robot.observer > trial.num_robots()) {
      refuse("observer " + std::to_string(robot.observer) + " is not a robot of the team");
    }
    if (!observers.insert(robot.observer).second) {
      refuse("a second file of robot " + std::to_string(robot.observer));
    }
    for (TrackedBelief& belief : robot.beliefs) out.beliefs.push_back(std::move(belief));
    out.communication += robot.communication;
    for (const auto& [reason, count] : robot.rejected) out.rejected[reason] += count;
    for (const auto& [stopped, time] : robot.stopped) {
      ++out.rejected["stopped/robot_" + std::to_string(stopped)];
    }
  }
  out.communication.exchanges /= 2;  // counted by both partners
  std::sort(out.beliefs.begin(), out.beliefs.end(),
            [](const TrackedBelief& a, const TrackedBelief& b) {
              return std::make_pair(a.observer, a.target) < std::make_pair(b.observer, b.target);
            });
  return out;
}

RobotEstimates RunLockstepRobot(const RobotStream& stream, const DistributedEstimator& estimator,
                                const RobotProcessOptions& options) {
  return LockstepRobot(stream, estimator, options).Run();
}

RobotEstimates RunRealTimeRobot(const RobotStream& stream, const DistributedEstimator& estimator,
                                const RobotProcessOptions& options) {
  return RealTimeRobot(stream, estimator, options).Run();
}

}  // namespace dclipse::experiments
