// The paper's claims on the simulation, on reduced trial counts: the
// proposed method (as the paper's EKF and as the sliding window) is
// consistent and closer to the centralized estimate than the SoTA, passive listening keeps the
// neighbours' estimate of robot 1 at its self-estimate while without it the gap grows with N, and
// the proposed method's exchanges are smaller. Each claim is checked with the default sensors and
// with the paper profile (experiments/profiles/paper.flags, the noise levels and ranging pattern
// fitted to the paper's Table I).
#include "experiments/distributed.h"

#include <cmath>
#include <iostream>
#include <map>

#include <gflags/gflags.h>
#include <gtest/gtest.h>

#include "experiments/centralized.h"
#include "experiments/results.h"
#include "experiments/sim2d_flags.h"
#include "experiments/simulated_trial.h"
#include "experiments/study.h"
#include "filters/chi_square.h"
#include "test/experiments/simulated_study.h"

// The default run checks the claims on reduced trial counts; the
// `montecarlo` build of this file (paper_claims_test) at the paper's 200.
#ifndef DCLIPSE_CLAIMS_TRIALS
#define DCLIPSE_CLAIMS_TRIALS 30
#define DCLIPSE_CLAIMS_DURATION_S 15.0
#define DCLIPSE_PASSIVE_TRIALS 10
#define DCLIPSE_PASSIVE_DURATION_S 10.0
#define DCLIPSE_PASSIVE_TEAM_SIZES 3, 9
#endif

namespace dclipse::experiments {
namespace {

// S1 with the sensors of `profile`: "defaults" or a flagfile of
// experiments/profiles read as dclipse_sim reads it.
datasets::Sim2dConfig S1(const std::string& profile, int num_robots) {
  datasets::Sim2dConfig config = datasets::Scenario("S1", num_robots);
  const gflags::FlagSaver restores_the_flags;
  if (profile != "defaults") {
    const std::string path = std::string(DCLIPSE_PROFILES_DIR) + "/" + profile + ".flags";
    if (!gflags::ReadFromFlagsFile(path, "distributed_test", /*errors_are_fatal=*/false)) {
      ADD_FAILURE() << "cannot read the profile " << path;
    }
    // A profile that sets none of the sensors would test the defaults twice.
    int set = 0;
    for (const std::string& flag : cli::Sim2dFlagNames()) {
      set += !gflags::GetCommandLineFlagInfoOrDie(flag.c_str()).is_default;
    }
    EXPECT_GT(set, 0) << path << " sets no sensor flag";
  }
  cli::ApplySim2dFlags(&config);
  return config;
}

StudyResult RunS1(const std::string& profile, int num_robots, int trials, double duration_s,
                  const std::vector<std::string>& names, consensus::LossProbabilities loss = {},
                  int threads = 0) {
  datasets::Sim2dConfig config = S1(profile, num_robots);
  config.duration_s = duration_s;
  const StudyOptions options = SimulatedStudy(config, 7, trials, threads);
  std::vector<std::unique_ptr<Estimator>> estimators;
  estimators.push_back(std::make_unique<CentralizedEkf>());
  for (const std::string& name : names) {
    estimators.push_back(DistributedEstimator::Make(name, consensus::CiOptions{}, {}, {}, loss));
  }
  StudyResult result = RunStudy(options, estimators);
  std::ostringstream report;
  PrintReport(result, report);
  std::cout << "S1 (" << profile << "), N = " << num_robots << ", " << trials << " trials of "
            << duration_s << " s\n"
            << report.str();
  return result;
}

struct Robot1 {
  double self = 0.0;
  double neighbours = 0.0;  // mean over the other observers
};

Robot1 Robot1Armse(const EstimatorSummary& estimator) {
  Robot1 out;
  int count = 0;
  for (const EstimateSummary& e : estimator.estimates) {
    if (e.target != 1) continue;
    if (e.observer == 1) {
      out.self = e.position_armse_m;
    } else {
      out.neighbours += e.position_armse_m;
      ++count;
    }
  }
  out.neighbours /= count;
  return out;
}

class DistributedTest : public ::testing::TestWithParam<std::string> {};

// The paper's claims for the proposed method as `proposed` runs it (its
// EKF, or the sliding window of consensus/window_estimator.h).
void ExpectConsistentAndCloserToCentralizedThanSota(const std::string& profile,
                                                    const std::string& proposed_name) {
  const int trials = DCLIPSE_CLAIMS_TRIALS;
  const StudyResult result =
      RunS1(profile, 3, trials, DCLIPSE_CLAIMS_DURATION_S, {proposed_name, "sota"});
  const filters::NeesBounds bounds = filters::AverageNeesBounds(trials, 3);
  const EstimatorSummary& proposed = FindEstimator(result, proposed_name);
  const EstimatorSummary& sota = FindEstimator(result, "sota");
  ASSERT_EQ(proposed.estimates.size(), sota.estimates.size());
  double proposed_nees_gap = 0.0, sota_nees_gap = 0.0;
  double proposed_w2_mean = 0.0, sota_w2_mean = 0.0, proposed_w2_cov = 0.0, sota_w2_cov = 0.0;
  for (size_t k = 0; k < proposed.estimates.size(); ++k) {
    const EstimateSummary& p = proposed.estimates[k];
    const EstimateSummary& s = sota.estimates[k];
    ASSERT_EQ(p.observer, s.observer);
    ASSERT_EQ(p.target, s.target);
    EXPECT_GT(p.nees, bounds.lower) << "observer " << p.observer << ", target " << p.target;
    EXPECT_LT(p.nees, bounds.upper) << "observer " << p.observer << ", target " << p.target;
    proposed_nees_gap += std::abs(p.nees - 1.0);
    sota_nees_gap += std::abs(s.nees - 1.0);
    proposed_w2_mean += *p.w2_mean;
    sota_w2_mean += *s.w2_mean;
    proposed_w2_cov += *p.w2_cov;
    sota_w2_cov += *s.w2_cov;
    // Every neighbour estimate's covariance is closer to the centralized one.
    if (p.observer != p.target) {
      EXPECT_LT(*p.w2_cov, *s.w2_cov) << "observer " << p.observer << ", target " << p.target;
    }
  }
  std::cout << "sum |NEES - 1|: proposed " << proposed_nees_gap << ", SoTA " << sota_nees_gap
            << "; sum W2 mean " << proposed_w2_mean << " vs " << sota_w2_mean << ", W2 cov "
            << proposed_w2_cov << " vs " << sota_w2_cov << "; 99% bounds [" << bounds.lower << ", "
            << bounds.upper << "]\n";
  EXPECT_LT(proposed_nees_gap, sota_nees_gap);
  EXPECT_LT(proposed_w2_mean, sota_w2_mean);
  EXPECT_LT(proposed_w2_cov, sota_w2_cov);
}

TEST_P(DistributedTest, ProposedIsConsistentAndCloserToCentralizedThanSota) {
  ExpectConsistentAndCloserToCentralizedThanSota(GetParam(), "proposed");
}

TEST_P(DistributedTest, TheClaimsHoldForTheSlidingWindow) {
  ExpectConsistentAndCloserToCentralizedThanSota(GetParam(), "proposed_window");
}

TEST_P(DistributedTest, PassiveListeningKeepsNeighboursAtTheSelfEstimate) {
  const std::vector<int> team_sizes = {DCLIPSE_PASSIVE_TEAM_SIZES};
  std::map<int, Robot1> with, without;
  std::map<int, double> proposed_bytes, sota_bytes;
  for (int n : team_sizes) {
    const StudyResult result =
        RunS1(GetParam(), n, DCLIPSE_PASSIVE_TRIALS, DCLIPSE_PASSIVE_DURATION_S,
              {"proposed", "proposed_no_passive", "sota", "sota_no_passive"});
    with[n] = Robot1Armse(FindEstimator(result, "proposed"));
    without[n] = Robot1Armse(FindEstimator(result, "proposed_no_passive"));
    const auto per_exchange = [](const EstimatorSummary& e) {
      return static_cast<double>(e.communication.consensus_bytes) / e.communication.exchanges;
    };
    proposed_bytes[n] = per_exchange(FindEstimator(result, "proposed"));
    sota_bytes[n] = per_exchange(FindEstimator(result, "sota"));
    std::cout << "N = " << n << ": robot 1 self " << with[n].self << " m, neighbours with passive "
              << with[n].neighbours << " m (" << 100 * (with[n].neighbours / with[n].self - 1)
              << "%), without " << without[n].neighbours << " m ("
              << 100 * (without[n].neighbours / without[n].self - 1)
              << "%); bytes per exchange: proposed " << proposed_bytes[n] << ", SoTA "
              << sota_bytes[n] << "\n";
    EXPECT_LT(std::abs(with[n].neighbours / with[n].self - 1.0), 0.05) << "N = " << n;
    EXPECT_GT(without[n].neighbours, with[n].neighbours) << "N = " << n;
    EXPECT_LT(proposed_bytes[n], sota_bytes[n]) << "N = " << n;
  }
  // Without passive listening the neighbours wait a whole schedule: the gap
  // to the self-estimate grows with the team. The proposed exchange (robot 1
  // and j share robots 1 and j) does not grow with N; the SoTA's full state
  // does.
  for (size_t k = 1; k < team_sizes.size(); ++k) {
    const int small = team_sizes[k - 1], large = team_sizes[k];
    EXPECT_GT(without[large].neighbours / without[large].self,
              without[small].neighbours / without[small].self)
        << "N = " << small << " -> " << large;
    EXPECT_EQ(proposed_bytes[small], proposed_bytes[large]);
    EXPECT_GT(sota_bytes[large], 1.5 * sota_bytes[small]);
  }
}

// Lost consensus messages (10% and 30% of the deliveries, partners' and
// listeners' alike) cost exchanges, not consistency: every (observer,
// target) NEES of the proposed method stays within the bounds. Lost RMIs
// are bridged by zero RMIs: counted, every estimate finite (their
// consistency is reported in the README, not claimed).
TEST(MessageLossTest, LostConsensusMessagesKeepTheProposedMethodConsistent) {
  const int trials = DCLIPSE_CLAIMS_TRIALS;
  const filters::NeesBounds bounds = filters::AverageNeesBounds(trials, 3);
  for (const consensus::LossProbabilities loss :
       {consensus::LossProbabilities{0.0, 0.1}, consensus::LossProbabilities{0.0, 0.3},
        consensus::LossProbabilities{0.1, 0.0}}) {
    // Finiteness needs fewer trials than the NEES bounds.
    const StudyResult result = RunS1("defaults", 3, loss.rmi > 0.0 ? 5 : trials,
                                     DCLIPSE_CLAIMS_DURATION_S, {"proposed", "sota"}, loss);
    for (const std::string name : {"proposed", "sota"}) {
      const EstimatorSummary& estimator = FindEstimator(result, name);
      EXPECT_GT(estimator.communication.deliveries_lost, 0) << name;
      for (const EstimateSummary& e : estimator.estimates) {
        ASSERT_TRUE(std::isfinite(e.nees) && std::isfinite(e.position_armse_m))
            << name << ", observer " << e.observer << ", target " << e.target;
        if (name != "proposed" || loss.rmi > 0.0) continue;
        EXPECT_GT(e.nees, bounds.lower) << "observer " << e.observer << ", target " << e.target;
        EXPECT_LT(e.nees, bounds.upper) << "observer " << e.observer << ", target " << e.target;
      }
    }
  }
}

// The losses are drawn from (seed, trial): a study gives the same numbers on
// one thread and on two.
TEST(MessageLossTest, LossesDoNotDependOnTheThreadCount) {
  const consensus::LossProbabilities loss{0.1, 0.3};
  const StudyResult one = RunS1("defaults", 3, 4, 5.0, {"proposed"}, loss, 1);
  const StudyResult two = RunS1("defaults", 3, 4, 5.0, {"proposed"}, loss, 2);
  const EstimatorSummary& a = FindEstimator(one, "proposed");
  const EstimatorSummary& b = FindEstimator(two, "proposed");
  EXPECT_EQ(a.communication.deliveries_lost, b.communication.deliveries_lost);
  ASSERT_EQ(a.estimates.size(), b.estimates.size());
  for (size_t k = 0; k < a.estimates.size(); ++k) {
    EXPECT_EQ(a.estimates[k].nees_trials, b.estimates[k].nees_trials);
    EXPECT_EQ(a.estimates[k].position_armse_m, b.estimates[k].position_armse_m);
  }
}

INSTANTIATE_TEST_SUITE_P(Profiles, DistributedTest, ::testing::Values("defaults", "paper"),
                         [](const ::testing::TestParamInfo<std::string>& profile) {
                           return profile.param;
                         });

}  // namespace
}  // namespace dclipse::experiments
