// Studies over several processes, without MPI: the runner over ranks
// (in-process stand-ins for an MPI job's ranks, one thread each) reducing
// every trial on rank 0 in trial order, a study over ranks equal to one
// process's, and when the binaries consider themselves MPI ranks.
// test/experiments/mpi_study_test.sh runs the binaries under mpirun.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "experiments/centralized.h"
#include "experiments/distributed.h"
#include "experiments/monte_carlo.h"
#include "experiments/mpi_trials.h"
#include "experiments/simulated_trial.h"
#include "experiments/study.h"
#include "test/experiments/simulated_study.h"

namespace dclipse::experiments {
namespace {

using ::testing::HasSubstr;

// The ranks of a job as threads of this process: messages to rank 0 go
// through one mailbox.
struct Mailbox {
  std::mutex mutex;
  std::condition_variable arrived;
  std::deque<std::vector<std::uint8_t>> messages;
};

class FakeRanks final : public TrialRanks {
 public:
  FakeRanks(int rank, int size, Mailbox* mailbox) : rank_(rank), size_(size), mailbox_(mailbox) {}
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void Send(const std::vector<std::uint8_t>& bytes) override {
    EXPECT_NE(rank_, 0) << "rank 0 sends nothing";
    const std::lock_guard<std::mutex> lock(mailbox_->mutex);
    mailbox_->messages.push_back(bytes);
    mailbox_->arrived.notify_all();
  }
  std::optional<std::vector<std::uint8_t>> Receive(std::chrono::milliseconds wait) override {
    EXPECT_EQ(rank_, 0) << "only rank 0 receives";
    std::unique_lock<std::mutex> lock(mailbox_->mutex);
    if (!mailbox_->arrived.wait_for(lock, wait, [&] { return !mailbox_->messages.empty(); })) {
      return std::nullopt;
    }
    std::vector<std::uint8_t> bytes = std::move(mailbox_->messages.front());
    mailbox_->messages.pop_front();
    return bytes;
  }

 private:
  const int rank_;
  const int size_;
  Mailbox* const mailbox_;
};

const TrialCodec<int> kIntCodec{[](int m, const int& value) {
                                  return std::vector<std::uint8_t>{
                                      static_cast<std::uint8_t>(m),
                                      static_cast<std::uint8_t>(value)};
                                },
                                [](const std::vector<std::uint8_t>& bytes) {
                                  return std::pair<int, int>{bytes.at(0), bytes.at(1)};
                                }};

// Runs `trials` trials over `size` in-process ranks (rank r on its own
// thread, `threads` worker threads each); returns the order in which rank 0
// reduced them, and which rank ran each trial.
std::vector<int> RunOverRanks(int trials, int size, int threads, std::map<int, int>* ran_on) {
  Mailbox mailbox;
  std::mutex mutex;
  std::vector<int> order;
  std::vector<std::thread> others;
  const auto run_rank = [&](int rank) {
    FakeRanks ranks(rank, size, &mailbox);
    RunTrials<int>(
        trials, threads,
        [&](int m) {
          const std::lock_guard<std::mutex> lock(mutex);
          EXPECT_EQ((*ran_on).count(m), 0u) << "trial " << m << " ran twice";
          (*ran_on)[m] = rank;
          return 3 * m + 1;
        },
        [&](int m, int&& value) {
          EXPECT_EQ(rank, 0) << "rank " << rank << " reduced trial " << m;
          EXPECT_EQ(value, 3 * m + 1);
          order.push_back(m);
        },
        nullptr, &ranks, kIntCodec);
  };
  for (int rank = 1; rank < size; ++rank) others.emplace_back(run_rank, rank);
  run_rank(0);
  for (std::thread& thread : others) thread.join();
  return order;
}

// Every trial runs once, on rank m % K, and rank 0 reduces them all in
// trial order: for a trial count that K does not divide, and for more ranks
// than trials.
TEST(RunTrialsTest, OverRanksRankZeroReducesEveryTrialInOrder) {
  for (const auto& [trials, size, threads] :
       {std::tuple{7, 2, 1}, std::tuple{10, 3, 2}, std::tuple{1, 2, 1}, std::tuple{2, 4, 2}}) {
    std::map<int, int> ran_on;
    const std::vector<int> order = RunOverRanks(trials, size, threads, &ran_on);
    ASSERT_EQ(order.size(), static_cast<size_t>(trials)) << trials << " trials on " << size;
    for (int m = 0; m < trials; ++m) {
      EXPECT_EQ(order[m], m);
      EXPECT_EQ(ran_on.at(m), RankOfTrial(m, size));
    }
  }
}

TEST(RunTrialsTest, OverRanksAFailureOrAnUnexpectedTrialIsThrownOnItsRank) {
  Mailbox mailbox;
  FakeRanks rank1(1, 2, &mailbox);
  EXPECT_THROW(RunTrials<int>(
                   6, 1,
                   [](int m) -> int {
                     if (m == 1) throw std::runtime_error("trial 1 failed");
                     return m;
                   },
                   [](int, int&&) {}, nullptr, &rank1, kIntCodec),
               std::runtime_error);
  EXPECT_TRUE(mailbox.messages.empty());
  // Rank 0 is sent its own trial 0 (and not its trial 1): an error, not a
  // result reduced twice or a wait for ever.
  mailbox.messages = {kIntCodec.encode(0, 0)};
  FakeRanks rank0(0, 2, &mailbox);
  try {
    RunTrials<int>(
        2, 1, [](int m) { return m; }, [](int, int&&) {}, nullptr, &rank0, kIntCodec);
    ADD_FAILURE() << "no error";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("rank 0 received trial 0"));
  }
}

void ExpectSameStudy(const StudyResult& a, const StudyResult& b) {
  ASSERT_EQ(a.estimators.size(), b.estimators.size());
  for (size_t e = 0; e < a.estimators.size(); ++e) {
    const EstimatorSummary& x = a.estimators[e];
    const EstimatorSummary& y = b.estimators[e];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.communication.bytes, y.communication.bytes);
    EXPECT_EQ(x.communication.exchanges, y.communication.exchanges);
    EXPECT_EQ(x.rejected, y.rejected);
    ASSERT_EQ(x.estimates.size(), y.estimates.size());
    for (size_t i = 0; i < x.estimates.size(); ++i) {
      const EstimateSummary& p = x.estimates[i];
      const EstimateSummary& q = y.estimates[i];
      EXPECT_EQ(p.observer, q.observer);
      EXPECT_EQ(p.target, q.target);
      EXPECT_EQ(p.position_armse_m, q.position_armse_m);
      EXPECT_EQ(p.attitude_armse_rad, q.attitude_armse_rad);
      EXPECT_EQ(p.position_armse_series, q.position_armse_series);
      EXPECT_EQ(p.attitude_armse_series, q.attitude_armse_series);
      EXPECT_EQ(p.nees_trials, q.nees_trials);
      EXPECT_EQ(p.nees, q.nees);
      EXPECT_EQ(p.w2_mean, q.w2_mean);
      EXPECT_EQ(p.w2_cov, q.w2_cov);
      ASSERT_EQ(p.trial0.size(), q.trial0.size());
      for (size_t k = 0; k < p.trial0.size(); ++k) {
        EXPECT_EQ(p.trial0[k].error, q.trial0[k].error);
        EXPECT_EQ(p.trial0[k].sigma3, q.trial0[k].sigma3);
        EXPECT_EQ(p.trial0[k].w2_mean, q.trial0[k].w2_mean);
      }
    }
  }
}

// A study over two in-process ranks gives rank 0 the very numbers of one
// process; rank 1 holds none.
TEST(StudyOverRanksTest, RankZeroHasTheResultsOfOneProcess) {
  datasets::Sim2dConfig config = datasets::Scenario("S1", 3);
  config.duration_s = 1.0;
  StudyOptions options = SimulatedStudy(config, 7, 3, 1);
  std::vector<std::unique_ptr<Estimator>> estimators;
  estimators.push_back(std::make_unique<CentralizedEkf>());
  estimators.push_back(DistributedEstimator::Make("proposed", consensus::CiOptions{}, {}));
  const StudyResult one = RunStudy(options, estimators);

  Mailbox mailbox;
  FakeRanks rank0(0, 2, &mailbox);
  FakeRanks rank1(1, 2, &mailbox);
  StudyResult other;
  std::thread second([&] {
    StudyOptions mine = options;
    mine.ranks = &rank1;
    other = RunStudy(mine, estimators);
  });
  options.ranks = &rank0;
  const StudyResult two = RunStudy(options, estimators);
  second.join();
  EXPECT_TRUE(two.reduced);
  EXPECT_EQ(two.ranks, 2);
  ExpectSameStudy(one, two);
  EXPECT_FALSE(other.reduced);
  EXPECT_TRUE(other.estimators.empty());
}

TEST(MpiTest, RunsAsARankOnlyWhenALauncherStartedSeveral) {
  const auto env = [](std::map<std::string, std::string> vars) {
    return [vars](const char* name) -> const char* {
      const auto it = vars.find(name);
      return it == vars.end() ? nullptr : it->second.c_str();
    };
  };
  EXPECT_FALSE(mpi::LaunchedAsRank(env({})));
  EXPECT_TRUE(mpi::LaunchedAsRank(env({{"OMPI_COMM_WORLD_SIZE", "2"}, {"PMIX_RANK", "1"}})));
  EXPECT_FALSE(mpi::LaunchedAsRank(env({{"OMPI_COMM_WORLD_SIZE", "1"}, {"PMIX_RANK", "0"}})));
  EXPECT_TRUE(mpi::LaunchedAsRank(env({{"PMIX_RANK", "0"}})));
  // This test is no rank: the runner gets no ranks, and a study one process.
  EXPECT_FALSE(mpi::Active());
  EXPECT_EQ(mpi::Ranks(), nullptr);
  EXPECT_EQ(mpi::Rank(), 0);
  EXPECT_EQ(mpi::Size(), 1);
}

}  // namespace
}  // namespace dclipse::experiments
