// comm_roundtrip: the round trip of a shared-state message over DDS on the
// loopback interface (comm/loopback.xml, selected here unless CYCLONEDDS_URI
// is set) between two processes, as between two robots' computers. Robot 1,
// a node (comm/dds_node.h) in this process, publishes a message's wire bytes
// (consensus/messages.h) on the consensus topic to robot 2, a node in a child
// process (this binary again, with --echo), which publishes the bytes it
// took back to robot 1; a round trip is from robot 1's write to its taking
// the echo. The messages (benchmarks/shared_state_messages.h): the proposed
// method's pair shared state (the same for every N) and the SoTA's full state
// of robot 1 for N = 3 and 17. For comparison, the same with robot 2 in a
// thread of this process. Prints each message's size and the median and 99th
// percentile of the round trips in microseconds, after a warm-up; exits 1 if
// a round trip is lost (2 s) or an echo differs from what was sent.
//
//   comm_roundtrip [--round_trips=5000] [--warmup=500]
//   comm_roundtrip --echo=<session>      (robot 2: echoes until an empty sample)
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "benchmarks/shared_state_messages.h"
#include "comm/dds_node.h"
#include "consensus/messages.h"

extern char** environ;

namespace dclipse::comm {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kDriver = 1;
constexpr int kEcho = 2;
constexpr auto kTimeout = std::chrono::seconds(2);
constexpr auto kDiscovery = std::chrono::seconds(10);

DdsOptions Options(const std::string& session) {
  DdsOptions options;
  options.session = session;
  return options;
}

// Robot 2: takes robot 1's samples in order and publishes each one's bytes
// back, until an empty one. Throws std::runtime_error if robot 1 is not found
// or a sample does not arrive within the discovery time.
void Echo(const std::string& session) {
  DdsNode node(kEcho, Options(session));
  if (node.WaitForReaders(DdsTopic::kConsensus, 1, Clock::now() + kDiscovery) < 1) {
    throw std::runtime_error("echo: robot 1's reader not found");
  }
  std::vector<std::uint8_t> bytes;
  for (std::uint64_t number = 1;; ++number) {
    if (!node.Await(DdsTopic::kConsensus, kDriver, number, Clock::now() + kDiscovery, &bytes)) {
      throw std::runtime_error("echo: robot 1's sample " + std::to_string(number) +
                               " did not arrive");
    }
    if (bytes.empty()) return;
    node.Write(DdsTopic::kConsensus, bytes, {kDriver});
  }
}

// The echo in a child process (this binary with --echo=<session>) or in a
// thread; Join waits for it and reports whether it succeeded.
class EchoSide {
 public:
  EchoSide(const std::string& session, bool in_process, const char* self) {
    if (!in_process) {
      const std::string flag = "--echo=" + session;
      char* argv[] = {const_cast<char*>(self), const_cast<char*>(flag.c_str()), nullptr};
      if (posix_spawn(&child_, "/proc/self/exe", nullptr, nullptr, argv, environ) != 0) {
        throw std::runtime_error("cannot start the echo process");
      }
      return;
    }
    thread_ = std::thread([this, session] {
      try {
        Echo(session);
        ok_ = true;
      } catch (const std::exception& e) {
        std::cerr << "comm_roundtrip: " << e.what() << "\n";
      }
    });
  }
  // A side not joined (the driver failed) is stopped: the child killed, the
  // thread waited for (it ends when its wait for robot 1 times out).
  ~EchoSide() {
    if (thread_.joinable()) thread_.join();
    if (child_ > 0) {
      kill(child_, SIGTERM);
      waitpid(child_, nullptr, 0);
    }
  }
  EchoSide(const EchoSide&) = delete;
  EchoSide& operator=(const EchoSide&) = delete;

  bool Join() {
    if (thread_.joinable()) {
      thread_.join();
      return ok_;
    }
    int status = 0;
    const bool reaped = waitpid(child_, &status, 0) == child_;
    child_ = 0;
    return reaped && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  }

 private:
  pid_t child_ = 0;
  std::thread thread_;
  bool ok_ = false;
};

struct RoundTrips {
  double median_us = 0.0;
  double p99_us = 0.0;
};

// Robot 1's side: `warmup` untimed round trips, then `count` timed ones.
RoundTrips Drive(DdsNode& node, const std::vector<std::uint8_t>& bytes, int warmup, int count) {
  if (node.WaitForReaders(DdsTopic::kConsensus, 1, Clock::now() + kDiscovery) < 1) {
    throw std::runtime_error("robot 2's reader not found");
  }
  std::vector<double> micros;
  std::vector<std::uint8_t> echo;
  for (int k = 0; k < warmup + count; ++k) {
    const auto start = Clock::now();
    const std::uint64_t number = node.Write(DdsTopic::kConsensus, bytes, {kEcho});
    // The first sample may wait for robot 2's writer to find this reader.
    const auto deadline = start + (k == 0 ? kDiscovery : kTimeout);
    if (!node.Await(DdsTopic::kConsensus, kEcho, number, deadline, &echo)) {
      throw std::runtime_error("round trip " + std::to_string(k) + " lost");
    }
    const auto end = Clock::now();
    if (echo != bytes)
      throw std::runtime_error("round trip " + std::to_string(k) + ": echo differs");
    if (k >= warmup)
      micros.push_back(std::chrono::duration<double, std::micro>(end - start).count());
  }
  node.Write(DdsTopic::kConsensus, {}, {kEcho});  // the echo's end
  std::sort(micros.begin(), micros.end());
  const size_t n = micros.size();
  RoundTrips out;
  out.median_us = n % 2 == 1 ? micros[n / 2] : 0.5 * (micros[n / 2 - 1] + micros[n / 2]);
  out.p99_us = micros[static_cast<size_t>(std::ceil(0.99 * static_cast<double>(n))) - 1];
  return out;
}

int Main(int argc, char** argv) {
  int round_trips = 5000;
  int warmup = 500;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    if (arg.rfind("--echo=", 0) == 0) {
      Echo(arg.substr(7));
      return 0;
    }
    if (arg.rfind("--round_trips=", 0) == 0) {
      round_trips = std::stoi(arg.substr(14));
    } else if (arg.rfind("--warmup=", 0) == 0) {
      warmup = std::stoi(arg.substr(9));
    } else {
      std::cerr << "usage: comm_roundtrip [--round_trips=N] [--warmup=N] | --echo=<session>\n";
      return 2;
    }
  }
  if (round_trips < 1 || warmup < 0) {
    std::cerr << "comm_roundtrip: --round_trips must be >= 1 and --warmup >= 0\n";
    return 2;
  }
  struct Case {
    std::string name;
    consensus::SharedStateMessage message;
  };
  const std::vector<Case> cases = {
      {"pair shared state (proposed, N = 3 and 17)", benchmarks::PairSharedState()},
      {"full state of robot 1 (SoTA, N = 3)", benchmarks::FullSharedState(3)},
      {"full state of robot 1 (SoTA, N = 17)", benchmarks::FullSharedState(17)},
  };
  std::printf("%-44s %6s %-8s %10s %8s %8s\n", "message", "bytes", "echo", "round trips", "median",
              "p99 [us]");
  int session = 0;
  for (const bool in_process : {false, true}) {
    for (const Case& c : cases) {
      const std::string name =
          "dclipse-rtt-" + std::to_string(getpid()) + "-" + std::to_string(session++);
      const std::vector<std::uint8_t> bytes = consensus::Serialize(c.message);
      DdsNode node(kDriver, Options(name));
      EchoSide echo(name, in_process, argv[0]);
      const RoundTrips result = Drive(node, bytes, warmup, round_trips);
      if (!echo.Join()) throw std::runtime_error("the echo failed");
      std::printf("%-44s %6zu %-8s %10d %8.1f %8.1f\n", c.name.c_str(), bytes.size(),
                  in_process ? "thread" : "process", round_trips, result.median_us, result.p99_us);
      std::fflush(stdout);
    }
  }
  return 0;
}

}  // namespace
}  // namespace dclipse::comm

int main(int argc, char** argv) {
  setenv("CYCLONEDDS_URI", DCLIPSE_DDS_LOOPBACK_URI, /*overwrite=*/0);
  try {
    return dclipse::comm::Main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "comm_roundtrip: " << e.what() << "\n";
    return 1;
  }
}
