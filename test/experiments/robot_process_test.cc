// dclipse_robot (issue 15): a team of robot processes over DDS on the
// loopback interface, started by scripts/run_robots.sh, gives every robot
// the in-process simulation's estimates (the distributed estimator on the
// same streams, which robot_stream_test shows to be the simulated trial's to
// the bit), in lockstep and in real time, and the launcher's summary.json
// scores them as dclipse_sim scores the in-process run; a robot killed in
// real time, messages lost at random and a foreign publisher are survived;
// and the estimates file's reader rejects bad input.
#include "experiments/robot_process.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gflags/gflags.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "comm/dds_node.h"
#include "datasets/csv.h"
#include "experiments/cli.h"
#include "experiments/distributed.h"
#include "experiments/robot_stream.h"
#include "filters/chi_square.h"

namespace dclipse::experiments {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("robot_process_test_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

struct Team {
  std::string scenario = "S1";
  int num_robots = 3;
  double duration_s = 10.0;
  std::string estimator = "proposed";
  std::string omega = "trace";  // dclipse_sim's for the scenario (the launcher's)
};

// Runs the launcher; returns its exit status.
int Launch(const Team& team, const fs::path& dir, const std::string& extra = "") {
  const std::string command = std::string(DCLIPSE_LAUNCHER) + " --build_dir=" DCLIPSE_BUILD_DIR +
                              " --output_dir=" + dir.string() + " --scenario=" + team.scenario +
                              " --num_robots=" + std::to_string(team.num_robots) +
                              " --duration_s=" + std::to_string(team.duration_s) +
                              " --estimator=" + team.estimator + extra + " > " +
                              (dir / "launcher.log").string() + " 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The in-process run on the team's streams, with the estimator the robots
// build from the same flags (dclipse_robot's defaults).
EstimatorOutput InProcess(const Team& team, const fs::path& dir,
                          const std::vector<double>& eval_times) {
  std::vector<RobotStream> streams;
  for (int r = 1; r <= team.num_robots; ++r) {
    streams.push_back(ReadRobotStream(RobotStreamPath((dir / "streams").string(), r)));
  }
  const StreamedTrial trial(std::move(streams));
  gflags::FlagSaver saver;
  FLAGS_estimators = team.estimator;
  FLAGS_omega = team.omega;
  const std::vector<std::unique_ptr<Estimator>> estimators = cli::MakeEstimators("trace");
  return estimators.front()->Run(trial, eval_times);
}

// The largest difference between two estimates of every observer and target
// at every evaluation time (ambient entries and covariance entries).
double LargestDifference(const TrackedBelief& a, const TrackedBelief& b) {
  EXPECT_EQ(a.mean.size(), b.mean.size());
  double largest = 0.0;
  for (size_t k = 0; k < a.mean.size() && k < b.mean.size(); ++k) {
    const int size = lie::AmbientSize(a.mean[k]);
    EXPECT_EQ(size, lie::AmbientSize(b.mean[k]));
    for (int i = 0; i < size; ++i) {
      largest = std::max(largest,
                         std::abs(lie::AmbientData(a.mean[k])[i] - lie::AmbientData(b.mean[k])[i]));
    }
    largest = std::max(largest, (a.covariance[k] - b.covariance[k]).cwiseAbs().maxCoeff());
  }
  return largest;
}

std::vector<RobotEstimates> ReadRobots(const fs::path& dir, int num_robots) {
  std::vector<RobotEstimates> robots;
  for (int r = 1; r <= num_robots; ++r) {
    robots.push_back(
        ReadRobotEstimates((dir / ("robot_" + std::to_string(r) + ".estimates")).string()));
  }
  return robots;
}

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// The launcher's summary.json (the robots' estimates) scores them as
// dclipse_sim scored the in-process run of the same trial (sim/summary.json).
void ExpectTheSameSummary(const fs::path& dir) {
  const nlohmann::json robots = ReadJson(dir / "summary.json")["estimators"][0];
  const nlohmann::json in_process = ReadJson(dir / "sim" / "summary.json")["estimators"][0];
  EXPECT_EQ(robots["name"], in_process["name"]);
  for (const char* key : {"messages", "bytes", "consensus_bytes", "exchanges"}) {
    EXPECT_EQ(robots[key], in_process[key]) << key;
  }
  nlohmann::json rejected = robots["rejected"];
  rejected.erase("sample/foreign");  // a foreign node's samples, which only DDS has
  EXPECT_EQ(rejected, in_process["rejected"]);
  ASSERT_EQ(robots["estimates"].size(), in_process["estimates"].size());
  for (size_t k = 0; k < robots["estimates"].size(); ++k) {
    for (const char* key : {"observer", "target", "nees", "position_armse_m"}) {
      EXPECT_EQ(robots["estimates"][k][key], in_process["estimates"][k][key]) << key << " " << k;
    }
  }
}

// Checks every robot's estimates in `dir`, the messages and the summary
// against the in-process run.
void ExpectRobotsEqualInProcess(const Team& team, const fs::path& dir) {
  const std::vector<RobotEstimates> robots = ReadRobots(dir, team.num_robots);
  const EstimatorOutput expected = InProcess(team, dir, robots.front().times);
  ASSERT_GT(expected.communication.exchanges, 0);
  size_t matched = 0;
  double largest = 0.0;
  for (const TrackedBelief& want : expected.beliefs) {
    const RobotEstimates& robot = robots[want.observer - 1];
    ASSERT_EQ(robot.observer, want.observer);
    for (const TrackedBelief& got : robot.beliefs) {
      if (got.target != want.target) continue;
      const double difference = LargestDifference(got, want);
      EXPECT_LE(difference, 1e-9) << "observer " << want.observer << ", target " << want.target;
      largest = std::max(largest, difference);
      ++matched;
    }
  }
  // Every (observer, target) of the in-process run, and no other.
  EXPECT_EQ(matched, expected.beliefs.size());
  size_t held = 0;
  CommunicationTotals sent;
  for (const RobotEstimates& robot : robots) {
    held += robot.beliefs.size();
    sent += robot.communication;
    EXPECT_EQ(robot.communication.deliveries_lost, 0) << "robot " << robot.observer;
    EXPECT_TRUE(robot.stopped.empty()) << "robot " << robot.observer;
  }
  EXPECT_EQ(held, expected.beliefs.size());
  // The same messages, of the same sizes.
  EXPECT_EQ(sent.messages, expected.communication.messages);
  EXPECT_EQ(sent.bytes, expected.communication.bytes);
  EXPECT_EQ(sent.consensus_bytes, expected.communication.consensus_bytes);
  EXPECT_EQ(sent.exchanges, 2 * expected.communication.exchanges);  // counted by both partners
  ExpectTheSameSummary(dir);
  std::cout << "largest difference to the in-process run: " << largest << "\n";
}

// Runs the team with the launcher's `flags` and checks it against the
// in-process run.
void ExpectEqualsInProcess(const Team& team, const std::string& name,
                           const std::string& flags = "") {
  const fs::path dir = TempDir(name);
  ASSERT_EQ(Launch(team, dir, flags), 0) << "see " << (dir / "launcher.log");
  ExpectRobotsEqualInProcess(team, dir);
  fs::remove_all(dir);
}

TEST(RobotProcess, LockstepS1ThreeRobotsProposedEqualsInProcess) {
  ExpectEqualsInProcess({"S1", 3, 10.0, "proposed"}, "s1_n3_proposed");
}

TEST(RobotProcess, LockstepS1ThreeRobotsSotaEqualsInProcess) {
  ExpectEqualsInProcess({"S1", 3, 10.0, "sota"}, "s1_n3_sota");
}

TEST(RobotProcess, LockstepS1FiveRobotsProposedEqualsInProcess) {
  ExpectEqualsInProcess({"S1", 5, 10.0, "proposed"}, "s1_n5_proposed");
}

TEST(RobotProcess, Lockstep3dEqualsInProcess) {
  ExpectEqualsInProcess({"miluv_0b", 3, 10.0, "proposed", "0.5"}, "miluv_0b_proposed");
}

// dclipse_miluv's experiment (its synthetic one in MILUV's layout): the
// evaluation times are MILUV's inter-robot range times, which the robots
// read from the file beside the streams.
TEST(RobotProcess, LockstepMiluvEqualsInProcess) {
  ExpectEqualsInProcess({"miluv", 3, 10.0, "proposed", "0.5"}, "miluv_proposed");
}

// The NEES of each (observer, target) of `summary` by pair.
std::map<std::pair<int, int>, double> NeesByPair(const nlohmann::json& summary) {
  std::map<std::pair<int, int>, double> nees;
  for (const nlohmann::json& estimate : summary["estimators"][0]["estimates"]) {
    nees[{estimate["observer"].get<int>(), estimate["target"].get<int>()}] =
        estimate["nees"].get<double>();
  }
  return nees;
}

// Every pair's NEES within the 99% bounds of the one trial run (3 degrees
// of freedom: S1's poses).
void ExpectConsistent(const std::map<std::pair<int, int>, double>& nees) {
  const filters::NeesBounds bounds = filters::AverageNeesBounds(1, 3);
  for (const auto& [pair, value] : nees) {
    EXPECT_GT(value, bounds.lower) << pair.first << " of " << pair.second;
    EXPECT_LT(value, bounds.upper) << pair.first << " of " << pair.second;
  }
}

// Real time, 4x the wall clock's rate, with a deadline no sample misses on a
// loaded machine: the same operations in the same order as in lockstep, so
// as consistent as the in-process run.
TEST(RobotProcess, RealTimeS1ThreeRobotsEqualsInProcess) {
  const Team team{"S1", 3, 10.0, "proposed"};
  const fs::path dir = TempDir("s1_n3_real_time");
  ASSERT_EQ(Launch(team, dir,
                   " --clock=real_time --real_time_factor=4 --robot_flags=--message_deadline_s=2"),
            0)
      << "see " << (dir / "launcher.log");
  ExpectRobotsEqualInProcess(team, dir);
  ExpectConsistent(NeesByPair(ReadJson(dir / "summary.json")));
  fs::remove_all(dir);
}

// Robot 3 killed 3.5 s (of about 5.5) into a real-time run at twice the wall clock's rate:
// the others notice its silence, say so, stop fusing measurements of it,
// and carry on as consistent as without the fault.
TEST(RobotProcess, RealTimeRobotsCarryOnWhenOneIsKilled) {
  const fs::path dir = TempDir("killed");
  const Team team{"S1", 3, 10.0, "proposed"};
  // A deadline that a loaded machine's scheduling does not miss: only the
  // killed robot falls silent.
  ASSERT_EQ(Launch(team, dir,
                   " --clock=real_time --real_time_factor=2 --kill=3@3.5"
                   " --robot_flags=--message_deadline_s=0.5"),
            0)
      << "see " << (dir / "launcher.log");
  EXPECT_FALSE(fs::exists(dir / "robot_3.estimates"));
  for (int r = 1; r <= 2; ++r) {
    const RobotEstimates robot =
        ReadRobotEstimates((dir / ("robot_" + std::to_string(r) + ".estimates")).string());
    ASSERT_EQ(robot.stopped.count(3), 1u) << "robot " << r;
    EXPECT_EQ(robot.stopped.size(), 1u) << "robot " << r << ": only robot 3 stopped";
    EXPECT_GT(robot.stopped.at(3), 1.0);
    EXPECT_LT(robot.stopped.at(3), 9.0);
    EXPECT_GT(robot.rejected.at("measurement/robot_stopped"), 0);
    EXPECT_GT(robot.communication.deliveries_lost, 0);
    for (const TrackedBelief& belief : robot.beliefs) {
      for (size_t k = 0; k < belief.mean.size(); ++k) {
        ASSERT_TRUE(belief.covariance[k].allFinite()) << r << " " << belief.target << " " << k;
      }
    }
  }
  const auto with_fault = NeesByPair(ReadJson(dir / "summary.json"));
  const auto without = NeesByPair(ReadJson(dir / "sim" / "summary.json"));
  ASSERT_EQ(with_fault.size(), 5u);  // robots 1 and 2: their full states
  ExpectConsistent(with_fault);
  for (const auto& [pair, nees] : with_fault) {
    const double reference = without.at(pair);
    if (pair.second == 3) {
      // Its belief carried by zero RMIs only: conservative, never overconfident.
      EXPECT_LT(nees, 1.2 * reference) << pair.first << " of 3";
    } else {
      EXPECT_NEAR(nees, reference, 0.2 * reference) << pair.first << " of " << pair.second;
    }
  }
  fs::remove_all(dir);
}

// 10% and 30% of the deliveries lost at random by the receiving robots, in
// lockstep (reproducible): counted, the estimates finite, and consensus
// losses as consistent as no loss (RMI losses are not: README, "Message
// loss").
TEST(RobotProcess, RobotsLoseMessagesAtRandom) {
  const Team team{"S1", 3, 10.0, "proposed"};
  for (const std::string kind : {"consensus", "rmi"}) {
    std::map<int, long> lost_at;  // by percent
    for (int percent : {10, 30}) {
      const std::string name = kind + "_" + std::to_string(percent);
      const fs::path dir = TempDir("loss_" + name);
      const std::string flag =
          " -- --" + kind + "_loss_probability=0." + std::to_string(percent / 10);
      ASSERT_EQ(Launch(team, dir, flag), 0) << "see " << (dir / "launcher.log");
      long lost = 0;
      for (const RobotEstimates& robot : ReadRobots(dir, team.num_robots)) {
        lost += robot.communication.deliveries_lost;
        for (const TrackedBelief& belief : robot.beliefs) {
          for (size_t k = 0; k < belief.mean.size(); ++k) {
            ASSERT_TRUE(belief.covariance[k].allFinite()) << name;
          }
        }
      }
      const nlohmann::json summary = ReadJson(dir / "summary.json");
      EXPECT_EQ(summary["estimators"][0]["deliveries_lost"].get<long>(), lost) << name;
      if (kind == "consensus") {
        const auto lossy = NeesByPair(summary);
        const auto without = NeesByPair(ReadJson(dir / "sim" / "summary.json"));
        for (const auto& [pair, nees] : lossy) {
          EXPECT_NEAR(nees, without.at(pair), 0.25 * without.at(pair)) << name;
        }
      }
      lost_at[percent] = lost;
      std::cout << name << "% lost: " << lost << " deliveries\n";
      fs::remove_all(dir);
    }
    // The same deliveries at either probability: three times as many lost.
    ASSERT_GT(lost_at[10], 0) << kind;
    const double ratio = static_cast<double>(lost_at[30]) / static_cast<double>(lost_at[10]);
    EXPECT_GT(ratio, 2.2) << kind;
    EXPECT_LT(ratio, 3.9) << kind;
  }
}

// Deliveries delayed by 50 ms on average with a 100 ms deadline: exp(-2),
// 13.5%, are late, as many as 13.5% lost at random would lose.
TEST(RobotProcess, RobotsLoseLateMessages) {
  const Team team{"S1", 3, 10.0, "proposed"};
  long lost[2] = {0, 0};
  const std::string flags[2] = {
      " -- --message_delay_s=0.05 --message_deadline_s=0.1",
      " -- --rmi_loss_probability=0.135 --consensus_loss_probability=0.135"};
  for (int k = 0; k < 2; ++k) {
    const fs::path dir = TempDir("late_" + std::to_string(k));
    ASSERT_EQ(Launch(team, dir, flags[k]), 0) << "see " << (dir / "launcher.log");
    for (const RobotEstimates& robot : ReadRobots(dir, team.num_robots)) {
      lost[k] += robot.communication.deliveries_lost;
    }
    fs::remove_all(dir);
  }
  ASSERT_GT(lost[1], 0);
  EXPECT_NEAR(static_cast<double>(lost[0]) / static_cast<double>(lost[1]), 1.0, 0.2);
}

// Every message every robot writes cut short: every receiver rejects each
// one that reaches it with a logged reason, and every belief is the one of
// the in-process run in which every delivery is lost, to the bit.
TEST(RobotProcess, MalformedMessagesAreRejectedAndChangeNothing) {
  Team team{"S1", 3, 10.0, "proposed"};
  const fs::path dir = TempDir("malformed");
  ASSERT_EQ(Launch(team, dir, " --robot_flags=--corrupt_probability=1"), 0)
      << "see " << (dir / "launcher.log");
  const std::vector<RobotEstimates> robots = ReadRobots(dir, team.num_robots);
  std::vector<double> times = robots.front().times;
  EstimatorOutput expected;
  {
    gflags::FlagSaver saver;
    FLAGS_rmi_loss_probability = 1.0;
    FLAGS_consensus_loss_probability = 1.0;
    expected = InProcess(team, dir, times);
  }
  size_t compared = 0;
  for (const RobotEstimates& robot : robots) {
    EXPECT_GT(robot.rejected.at("rmi/undecodable"), 0) << robot.observer;
    EXPECT_GT(robot.rejected.at("consensus/undecodable"), 0) << robot.observer;
    for (const TrackedBelief& got : robot.beliefs) {
      for (const TrackedBelief& want : expected.beliefs) {
        if (want.observer != got.observer || want.target != got.target) continue;
        EXPECT_EQ(LargestDifference(got, want), 0.0) << got.observer << " of " << got.target;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, expected.beliefs.size());
  std::ifstream log(dir / "logs" / "robot_1.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("consensus/undecodable: "), std::string::npos) << text;
  fs::remove_all(dir);
}

// A foreign node (id 9, of no team of 3) publishes garbage on every topic
// of the run's session while it runs: every robot drops it with a logged
// reason and counts it, and the estimates stay the in-process run's.
TEST(RobotProcess, SamplesOfAForeignNodeAreDroppedAndChangeNothing) {
  const fs::path dir = TempDir("foreign");
  const Team team{"S1", 3, 10.0, "proposed"};
  const std::string session = "robot-process-test-foreign-" + std::to_string(getpid());
  int status = -1;
  std::thread launcher([&] { status = Launch(team, dir, " --session=" + session); });
  {
    comm::DdsOptions options;
    options.session = session;
    comm::DdsNode foreign(9, options);
    const std::vector<std::uint8_t> garbage = {0xde, 0xad, 0xbe, 0xef};
    for (int k = 0; k < 400 && !fs::exists(dir / "estimates.list"); ++k) {
      for (comm::DdsTopic topic :
           {comm::DdsTopic::kRmi, comm::DdsTopic::kConsensus, comm::DdsTopic::kClock}) {
        foreign.Write(topic, garbage, {1, 2, 3});
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  launcher.join();
  ASSERT_EQ(status, 0) << "see " << (dir / "launcher.log");
  long foreign = 0;
  for (const RobotEstimates& robot : ReadRobots(dir, team.num_robots)) {
    const auto it = robot.rejected.find("sample/foreign");
    if (it != robot.rejected.end()) foreign += it->second;
  }
  EXPECT_GT(foreign, 0);
  std::ifstream log(dir / "logs" / "robot_1.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("a foreign sender, not of this team"), std::string::npos) << text;
  ExpectRobotsEqualInProcess(team, dir);
  fs::remove_all(dir);
}

TEST(RobotProcess, ALauncherStopsEveryProcessWhenOneFails) {
  const fs::path dir = TempDir("failure");
  // Every robot refuses the flag and exits 2; the coordinator waits for them.
  EXPECT_EQ(Launch({"S1", 3, 10.0, "proposed"}, dir, " --robot_flags=--gate_probability=-1"), 1);
  std::ifstream pids(dir / "logs" / "pids");
  int count = 0;
  for (pid_t pid; pids >> pid; ++count) {
    EXPECT_NE(kill(pid, 0), 0) << "process " << pid << " still runs";
  }
  EXPECT_EQ(count, 4);  // the coordinator and 3 robots
  fs::remove_all(dir);
}

// dclipse_robot's exit status and messages for bad flags: 2, naming the flag
// or the file, before any DDS traffic.
TEST(RobotProcess, BadFlagsAreUsageErrors) {
  const fs::path dir = TempDir("flags");
  const Team team;
  ASSERT_EQ(Launch(team, dir), 0);
  const std::string stream = RobotStreamPath((dir / "streams").string(), 1);
  const std::string times = (dir / "streams" / "evaluation_times").string();
  const std::string robot = " --session=s --output=" + (dir / "out").string();
  const std::string with_times = robot + " --eval_times=" + times;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--mode=x", "--mode=x: expected robot or coordinator"},
      {"--mode=coordinator --session=s", "--num_robots=0: must be >= 1"},
      {"--mode=coordinator --num_robots=2", "--session is required"},
      {with_times, "--stream is required"},
      {with_times + " --stream=" + (dir / "none").string(), "missing file"},
      {with_times + " --stream=" + stream + " --id=2", "--id=2: "},
      {with_times + " --stream=" + stream + " --id=1 --estimators=centralized",
       "a robot runs one distributed estimator"},
      {with_times + " --stream=" + stream + " --id=1 --rmi_loss_probability=2",
       "--rmi_loss_probability=2"},
      {with_times + " --stream=" + stream + " --id=1 --clock=sundial",
       "--clock=sundial: expected lockstep or real_time"},
      {with_times + " --stream=" + stream + " --id=1 --real_time_factor=0", "--real_time_factor=0"},
      {with_times + " --stream=" + stream + " --id=1 --message_deadline_s=0",
       "--message_deadline_s=0"},
      {with_times + " --stream=" + stream + " --id=1 --message_delay_s=-1", "--message_delay_s=-1"},
      {with_times + " --stream=" + stream + " --id=1 --corrupt_probability=-1",
       "--corrupt_probability=-1: must be in [0, 1]"},
      {with_times + " --stream=" + stream + " --id=1 --silent_points=0",
       "--silent_points=0: must be >= 1"},
      {robot + " --stream=" + stream + " --id=1", "--eval_times is required"},
      {robot + " --stream=" + stream + " --id=1 --eval_times=" + stream, "not evaluation times"},
      {with_times + " --stream=" + stream + " --id=1 --timeout_s=-1", "--timeout_s=-1"},
  };
  for (const auto& [flags, message] : cases) {
    const std::string log = (dir / "robot.log").string();
    const int status = std::system(
        (DCLIPSE_BUILD_DIR "/experiments/dclipse_robot " + flags + " 2> " + log).c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << flags;
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find(message), std::string::npos) << flags << ": " << text;
  }
  fs::remove_all(dir);
}

// An estimates file with `line` (1-based) replaced by `text`; the error
// names that line and `field`.
void ExpectRejected(const std::vector<std::string>& good, size_t line, const std::string& text,
                    const std::string& field) {
  const fs::path path = TempDir("bad") / "robot.estimates";
  {
    std::ofstream out(path);
    for (size_t k = 0; k < good.size(); ++k) {
      if (k + 1 == line) {
        if (!text.empty()) out << text << "\n";
      } else {
        out << good[k] << "\n";
      }
    }
  }
  try {
    ReadRobotEstimates(path.string());
    ADD_FAILURE() << "accepted line " << line << " as '" << text << "'";
  } catch (const datasets::DataFileError& e) {
    EXPECT_EQ(e.line(), static_cast<long>(line)) << e.what();
    EXPECT_EQ(e.column(), field) << e.what();
  }
  fs::remove_all(path.parent_path());
}

TEST(RobotProcess, EstimatesReadBackToTheBitAndBadFilesAreRejected) {
  RobotEstimates estimates;
  estimates.observer = 2;
  estimates.key = {123456789, 4};
  estimates.times = {0.0, 0.1};
  estimates.communication = {7, 1200, 520, 3, 2, 0.125};  // messages, bytes, .., lost, exchanges, s
  estimates.rejected["rmi/undecodable"] = 5;
  estimates.stopped[3] = 0.1;
  for (int target : {1, 2}) {
    TrackedBelief belief{2, target, {}, {}};
    for (int k = 0; k < 2; ++k) {
      belief.mean.push_back(
          lie::GroupValue<lie::SE2>{lie::SE2::Exp(Eigen::Vector3d(0.1 * k, 1.0 / 3.0, -2.0))});
      belief.covariance.push_back(Eigen::Matrix3d::Identity() * (0.1 + k) / 7.0);
    }
    estimates.beliefs.push_back(belief);
  }
  const fs::path dir = TempDir("good");
  const std::string path = (dir / "robot_2.estimates").string();
  WriteRobotEstimates(estimates, path);
  const RobotEstimates back = ReadRobotEstimates(path);
  ASSERT_EQ(back.beliefs.size(), 2u);
  EXPECT_EQ(back.observer, 2);
  EXPECT_EQ(back.times, estimates.times);
  EXPECT_EQ(back.key.seed, 123456789u);
  EXPECT_EQ(back.key.index, 4);
  EXPECT_EQ(back.communication.bytes, 1200);
  EXPECT_EQ(back.communication.exchanges, 2);
  EXPECT_EQ(back.communication.deliveries_lost, 3);
  EXPECT_EQ(back.communication.exchange_seconds, 0.125);
  EXPECT_EQ(back.rejected, estimates.rejected);
  EXPECT_EQ(back.stopped, estimates.stopped);
  for (size_t b = 0; b < 2; ++b) {
    EXPECT_EQ(LargestDifference(back.beliefs[b], estimates.beliefs[b]), 0.0);
  }
  std::vector<std::string> good;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) good.push_back(line);
  // header, observer, trial, times, communication, rejected, stopped, 4 estimates, end
  ASSERT_EQ(good.size(), 12u);
  ExpectRejected(good, 1, "dclipse.robot_estimates.v1", "");
  ExpectRejected(good, 2, "observer two", "observer");
  ExpectRejected(good, 3, "trial 1", "index");
  ExpectRejected(good, 4, "times 2 0", "time");
  ExpectRejected(good, 5, "communication 1 2 3 4", "lost");
  ExpectRejected(good, 5, "communication 1 2 3 4 5", "exchange_seconds");
  ExpectRejected(good, 6, "rejected rmi/undecodable", "count");
  ExpectRejected(good, 7, "stopped 3 inf", "time");
  ExpectRejected(good, 8, good[7] + " 1", "");
  ExpectRejected(good, 8, "estimate 1 0 SE4 9 1 0 0 0 1 0 0 0 1 3 1 0 0 0 1 0 0 0 1", "group");
  ExpectRejected(good, 9, "estimate 1 2 SE2 9 1 0 0 0 1 0 0 0 1 3 1 0 0 0 1 0 0 0 1", "k");
  ExpectRejected(good, 9, "estimate 1 1 SE2 9 1 0 0 0 1 0 nan 0 1 3 1 0 0 0 1 0 0 0 1", "value");
  ExpectRejected(good, 9, "", "target");  // target 1 has 1 of 2 estimates at line 9
  ExpectRejected(good, 12, "end 5", "num_estimates");
  ExpectRejected(good, 12, "", "");  // no end record
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dclipse::experiments
