#include "experiments/cli.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <set>

#include <glog/logging.h>
#ifdef __GLIBC__
#include <malloc.h>
#include <sys/auxv.h>
#include <unistd.h>
#endif

#include "consensus/ci.h"
#include "datasets/csv.h"
#include "experiments/centralized.h"
#include "experiments/estimators.h"
#include "experiments/monte_carlo.h"
#include "experiments/mpi_trials.h"
#include "experiments/robot_process.h"
#include "experiments/robot_stream.h"

DEFINE_string(estimators, "centralized,batch,proposed,proposed_no_passive,sota,sota_no_passive",
              "comma list of: centralized, batch, proposed, proposed_no_passive, sota, "
              "sota_no_passive");
DEFINE_string(omega, "",
              "CI weight of the proposed method: trace or logdet (minimize the fused "
              "covariance's trace or log-determinant), or a fixed value in (0, 1); empty: the "
              "paper's choice (its simulations S1, S2: trace; its experiment, miluv_0b and "
              "dclipse_miluv: 0.5)");
DEFINE_string(passive_fusion, "overlap",
              "how a proposed-method listener fuses an overheard exchange: overlap (its belief "
              "of the whole overlap with the pair's), neighbours_only (the overlap without its "
              "own blocks), adopt (takes the pair's consensus over the overlap); see README");
DEFINE_string(passive_omega, "",
              "the proposed listener's CI weight (trace, logdet or a value in (0, 1)); empty: "
              "the method's (--omega)");
DEFINE_double(gate_probability, 0.99,
              "chi-square gate probability of the EKF updates (>= 1 disables gating)");
DEFINE_double(batch_gate_probability, 0.9999,
              "chi-square gate probability of the batch's measurements, tested at its first "
              "solution (>= 1 disables it; see experiments/centralized.h)");
DEFINE_double(batch_initializer_period_s,
              dclipse::experiments::CentralizedBatch::kInitializerPeriodS,
              "the batch's initial values come from a centralized EKF that fuses each robot "
              "pair's inter-robot measurements at one instant per this period, s (0: every "
              "instant; the batch's factors hold them all; see experiments/centralized.h)");
DEFINE_string(centralized_update, "sequential",
              "how the centralized EKF applies the measurements of one instant: sequential "
              "(one update after another, the paper's) or joint (one information-form update, "
              "O(n^3) per instant: for teams far larger than the paper's)");
DEFINE_double(rmi_loss_probability, 0.0,
              "probability that an RMI does not reach one of its receivers, each delivery "
              "independently, drawn from (seed, trial) (consensus/lossy_transport.h); 0: none");
DEFINE_double(consensus_loss_probability, 0.0,
              "the same for the consensus (shared-state) messages of the exchanges");
DEFINE_double(message_delay_s, 0.0,
              "mean of each delivery's extra delay, exponential, s (consensus/lossy_transport.h); "
              "0: none");
DEFINE_double(message_deadline_s, 0.1,
              "how long a robot waits for a message of an RMI round or an exchange, s: a "
              "delivery delayed beyond it is late and lost; a real-time robot process's deadline "
              "for every sample");
DEFINE_string(write_robot_streams, "",
              "if set, a directory into which trial 0's per-robot event streams are written "
              "(robot_<k>.stream, experiments/robot_stream.h) with the study's evaluation times "
              "(evaluation_times) before the study runs");
DEFINE_string(robot_estimates, "",
              "a file listing robot processes' estimates files of trial 0 (one path a line, "
              "scripts/run_robots.sh's estimates.list): they are scored as the estimator "
              "--estimators names instead of running it (--trials=1)");
DEFINE_string(transport, "bus",
              "how the distributed estimators' messages travel: bus (in process) or dds (Cyclone "
              "DDS, every robot a node of this process, CYCLONEDDS_URI's configuration; the same "
              "results)");
DEFINE_int32(window_nodes, 10,
             "proposed_window: the key nodes K each robot keeps in its fixed-lag smoother");
DEFINE_double(window_rate_hz, 50.0,
              "proposed_window: the key nodes' rate (nodes off its grid are marginalized when the "
              "next comes)");
DEFINE_int32(window_iterations, 10, "proposed_window: Gauss-Newton iterations per solve");
DEFINE_int32(threads, 0,
             "worker threads for the trials (0: all cores; under mpirun, per rank, and 0 shares "
             "the host's cores among its ranks)");
DEFINE_double(batch_memory_gib, 0.0,
              "memory the batch's trials may use at once, GiB (0: what the system has available, "
              "MemAvailable in /proc/meminfo); a study that needs more stops before it starts");
DEFINE_string(output_dir, "", "result directory (default: results/<scenario or experiment>)");
DEFINE_bool(plot, true, "draw the figures with experiments/plots/plot_results.py");
DEFINE_bool(progress, true, "print a progress line on stderr");
DEFINE_uint64(seed, 1, "seed of every random draw; trial m of a simulation uses (seed, m)");

namespace dclipse::experiments::cli {
namespace {

std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> items;
  std::stringstream stream(list);
  std::string item;
  while (std::getline(stream, item, ',')) items.push_back(item);
  return items;
}

consensus::CiOptions CiOptionsOf(const std::string& flag, const std::string& value) {
  try {
    return consensus::ParseCiOptions(value);
  } catch (const std::invalid_argument& e) {
    throw UsageError{Show(flag, value) + ": " + e.what()};
  }
}

consensus::PassiveOptions PassiveOptionsOfFlags() {
  consensus::PassiveOptions passive;
  try {
    passive.fusion = consensus::ParsePassiveFusion(FLAGS_passive_fusion);
  } catch (const std::invalid_argument& e) {
    throw UsageError{Show("passive_fusion", FLAGS_passive_fusion) + ": " + e.what()};
  }
  if (!FLAGS_passive_omega.empty()) {
    if (passive.fusion == consensus::PassiveFusion::kAdopt) {
      throw UsageError{Show("passive_omega", FLAGS_passive_omega) +
                       ": a listener that adopts the pair's consensus uses no CI weight (" +
                       Show("passive_fusion", FLAGS_passive_fusion) + ")"};
    }
    passive.ci = CiOptionsOf("passive_omega", FLAGS_passive_omega);
  }
  return passive;
}

std::map<std::string, std::string> FlagsOf(const std::vector<std::string>& files) {
  std::vector<gflags::CommandLineFlagInfo> all;
  gflags::GetAllFlags(&all);
  std::map<std::string, std::string> flags;
  for (const gflags::CommandLineFlagInfo& flag : all) {
    for (const std::string& file : files) {
      if (flag.filename.find(file) != std::string::npos) flags[flag.name] = flag.current_value;
    }
  }
  return flags;
}

std::string Quote(const std::string& path) {
  std::string quoted = "'";
  for (char c : path) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// MemAvailable of /proc/meminfo in bytes, or nothing where it cannot be read.
std::optional<double> AvailableMemoryBytes() {
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  double kib = 0.0;
  std::string unit;
  while (meminfo >> key >> kib >> unit) {
    if (key == "MemAvailable:") return kib * 1024.0;
  }
  return std::nullopt;
}

double GiB(double bytes) { return bytes / (1024.0 * 1024.0 * 1024.0); }

// Throws UsageError if a batch estimator is asked for and its trials, as
// many at a time as there are worker threads, would need more memory than
// --batch_memory_gib (or the system's available memory) allows: a study
// then stops before it starts instead of being killed by the system hours
// into it.
void RequireBatchMemory(const StudyOptions& options,
                        const std::vector<std::unique_ptr<Estimator>>& estimators) {
  const bool has_batch = std::any_of(estimators.begin(), estimators.end(), [](const auto& e) {
    return dynamic_cast<const CentralizedBatch*>(e.get()) != nullptr;
  });
  if (!has_batch) return;
  const std::optional<double> available = FLAGS_batch_memory_gib > 0.0
                                              ? FLAGS_batch_memory_gib * 1024.0 * 1024.0 * 1024.0
                                              : AvailableMemoryBytes();
  if (!available) return;  // no way to tell: run
  const long measurements = CentralizedBatch::CountMeasurements(*options.make_trial(0));
  const double per_trial = CentralizedBatch::kBytesPerMeasurement * measurements;
  // Every rank of an MPI job on this host runs as many trials at a time.
  const int ranks = mpi::Size();
  const int rank_trials = (options.trials + ranks - 1) / ranks;
  const int ranks_here = std::min(mpi::RanksOnHost(), options.trials);
  const int at_once = std::max(1, std::min(options.threads, rank_trials)) * ranks_here;
  if (per_trial * at_once <= *available) return;
  const std::string how = ranks_here > 1 ? Show("threads", FLAGS_threads) + " on each of " +
                                               std::to_string(ranks_here) + " ranks on this host"
                                         : Show("threads", FLAGS_threads);
  char text[512];
  std::snprintf(text, sizeof(text),
                ": the batch of one trial needs about %.3g GiB (%ld measurements at about %.0f "
                "KiB each), %d trials at a time (%s) about %.3g GiB, and %.3g GiB are available "
                "(%s). Leave batch out of --estimators, or run fewer trials at a time "
                "(--threads), fewer robots or a shorter trial.",
                GiB(per_trial), measurements, CentralizedBatch::kBytesPerMeasurement / 1024.0,
                at_once, how.c_str(), GiB(per_trial * at_once), GiB(*available),
                FLAGS_batch_memory_gib > 0.0
                    ? Show("batch_memory_gib", FLAGS_batch_memory_gib).c_str()
                    : "MemAvailable in /proc/meminfo");
  throw UsageError{Show("estimators", FLAGS_estimators) + text};
}

}  // namespace

void RequirePositive(const std::string& flag, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw UsageError{Show(flag, value) + ": must be finite and > 0"};
  }
}

namespace {

void RequireProbability(const std::string& flag, double value) {
  if (!(value >= 0.0 && value <= 1.0)) throw UsageError{Show(flag, value) + ": must be in [0, 1]"};
}

}  // namespace

std::vector<std::unique_ptr<Estimator>> MakeEstimators(const std::string& default_omega) {
  RequirePositive("gate_probability", FLAGS_gate_probability);
  RequirePositive("batch_gate_probability", FLAGS_batch_gate_probability);
  EstimatorSettings settings;
  settings.ci = CiOptionsOf("omega", FLAGS_omega.empty() ? default_omega : FLAGS_omega);
  settings.passive = PassiveOptionsOfFlags();
  settings.ekf.default_gate_probability = FLAGS_gate_probability;
  settings.batch_gate_probability = FLAGS_batch_gate_probability;
  try {
    internal::InitializerThinning::RequireValidPeriod(FLAGS_batch_initializer_period_s);
  } catch (const std::invalid_argument& e) {
    throw UsageError{Show("batch_initializer_period_s", FLAGS_batch_initializer_period_s) + ": " +
                     e.what()};
  }
  settings.batch_initializer_period_s = FLAGS_batch_initializer_period_s;
  try {
    settings.centralized_update = ParseCentralizedUpdate(FLAGS_centralized_update);
  } catch (const std::invalid_argument& e) {
    throw UsageError{Show("centralized_update", FLAGS_centralized_update) + ": " + e.what()};
  }
  RequireProbability("rmi_loss_probability", FLAGS_rmi_loss_probability);
  RequireProbability("consensus_loss_probability", FLAGS_consensus_loss_probability);
  settings.message_loss = {FLAGS_rmi_loss_probability, FLAGS_consensus_loss_probability};
  if (!(FLAGS_message_delay_s >= 0.0) || !std::isfinite(FLAGS_message_delay_s)) {
    throw UsageError{Show("message_delay_s", FLAGS_message_delay_s) + ": must be >= 0"};
  }
  RequirePositive("message_deadline_s", FLAGS_message_deadline_s);
  settings.message_delay = {FLAGS_message_delay_s, FLAGS_message_deadline_s};
  try {
    settings.transport = ParseTransportKind(FLAGS_transport);
  } catch (const std::invalid_argument& e) {
    throw UsageError{Show("transport", FLAGS_transport) + ": " + e.what()};
  }
  if (FLAGS_window_nodes < 1)
    throw UsageError{Show("window_nodes", FLAGS_window_nodes) + ": must be >= 1"};
  if (FLAGS_window_iterations < 1) {
    throw UsageError{Show("window_iterations", FLAGS_window_iterations) + ": must be >= 1"};
  }
  RequirePositive("window_rate_hz", FLAGS_window_rate_hz);
  settings.window = {FLAGS_window_nodes, FLAGS_window_rate_hz, FLAGS_window_iterations};
  const std::vector<std::string> names = SplitList(FLAGS_estimators);
  if (names.empty()) throw UsageError{Show("estimators", FLAGS_estimators) + ": empty list"};
  std::set<std::string> seen;
  for (const std::string& name : names) {
    if (!seen.insert(name).second) {
      throw UsageError{Show("estimators", FLAGS_estimators) + ": '" + name + "' is listed twice"};
    }
  }
  try {
    return experiments::MakeEstimators(names, settings);
  } catch (const std::invalid_argument& e) {
    throw UsageError{Show("estimators", FLAGS_estimators) + ": " + e.what()};
  }
}

void WriteRobotStreamsIfAsked(const std::string& program,
                              const std::function<std::unique_ptr<Trial>()>& trial_zero,
                              const std::vector<double>& eval_times) {
  if (FLAGS_write_robot_streams.empty() || mpi::Rank() != 0) return;
  try {
    const std::unique_ptr<Trial> trial = trial_zero();
    WriteRobotStreams(*trial, FLAGS_write_robot_streams);
    WriteEvaluationTimes(eval_times, EvaluationTimesPath(FLAGS_write_robot_streams));
    Messages() << program << ": trial 0's robot streams in " << FLAGS_write_robot_streams
               << " (robot_1.stream .. robot_" << trial->num_robots()
               << ".stream, evaluation_times)\n";
  } catch (const datasets::DataFileError& e) {
    throw UsageError{Show("write_robot_streams", FLAGS_write_robot_streams) + ": " + e.what()};
  }
}

std::vector<std::unique_ptr<Estimator>> EstimatorsToRun(const std::string& default_omega,
                                                        int trials) {
  std::vector<std::unique_ptr<Estimator>> named = MakeEstimators(default_omega);
  if (FLAGS_robot_estimates.empty()) return named;
  if (trials != 1) {
    throw UsageError{Show("robot_estimates", FLAGS_robot_estimates) +
                     ": robot processes' estimates are of trial 0 only (--trials=1)"};
  }
  if (named.size() != 1 || named.front()->kind() != "distributed") {
    throw UsageError{Show("estimators", FLAGS_estimators) +
                     ": the robots' estimator, one distributed estimator"};
  }
  std::ifstream list(FLAGS_robot_estimates);
  if (!list) throw UsageError{Show("robot_estimates", FLAGS_robot_estimates) + ": not readable"};
  std::vector<std::string> paths;
  for (std::string line; std::getline(list, line);) {
    if (!line.empty()) paths.push_back(line);
  }
  if (paths.empty()) throw UsageError{Show("robot_estimates", FLAGS_robot_estimates) + ": empty"};
  std::vector<std::unique_ptr<Estimator>> estimators;
  estimators.push_back(std::make_unique<RobotProcessesEstimator>(named.front()->name(), paths));
  return estimators;
}

StudyResult Run(StudyOptions options, const std::vector<std::unique_ptr<Estimator>>& estimators) {
  if (FLAGS_threads < 0) throw UsageError{Show("threads", FLAGS_threads) + ": must be >= 0"};
  if (FLAGS_batch_memory_gib < 0.0 || !std::isfinite(FLAGS_batch_memory_gib)) {
    throw UsageError{Show("batch_memory_gib", FLAGS_batch_memory_gib) + ": must be >= 0"};
  }
  options.threads = ResolveThreads(FLAGS_threads, mpi::RanksOnHost());
  options.progress = FLAGS_progress ? &std::cerr : nullptr;
  options.ranks = mpi::Ranks();
  RequireBatchMemory(options, estimators);
  return RunStudy(options, estimators);
}

int Report(const std::string& program, const StudyResult& result, RunInfo info,
           const std::string& output_dir) {
  if (!result.reduced) return 0;
  info.flags = FlagsOf({program + ".cc", "experiments/cli.cc", "experiments/sim2d_flags.cc"});
  WriteResults(output_dir, info, result);
  PrintReport(result, std::cout);
  std::cout << "\nwall time " << result.wall_time_s << " s on ";
  if (result.ranks > 1) std::cout << result.ranks << " processes x ";
  std::cout << result.threads << " threads; results in " << output_dir << "\n";
  if (!FLAGS_plot) return 0;
  const std::string command =
      Quote(DCLIPSE_PYTHON) + " " + Quote(DCLIPSE_PLOT_SCRIPT) + " " + Quote(output_dir);
  if (std::system(command.c_str()) != 0) {
    std::cerr << program << ": plotting failed (" << command << ")\n";
    return 1;
  }
  std::cout << "figures in " << output_dir << "/figures\n";
  return 0;
}

std::ostream& Messages() {
  static std::ostream nowhere(nullptr);  // no buffer: discards what it is given
  return mpi::Rank() == 0 ? std::cerr : nowhere;
}

namespace {

// glibc serves a block of 128 KiB or more with mmap and unmaps it at free,
// and trims the heap's top above 128 KiB, so that a large temporary made and
// freed in a loop (the n x n products of the centralized EKF's joint update
// with 65 robots, and Eigen's packing buffers for them) is zero-filled page
// by page every time. glibc raises both limits by itself once it frees such
// a block, which a trial's growing event vector happened to do; they are set
// here so that the cost does not depend on it. Measured (S1, N = 65, one
// trial, joint update): 17.8 s for the centralized EKF before, 12.3 s after.
// The top pad (what an arena takes beyond a request when it grows, and keeps
// when it trims) lets a worker thread's arena keep the memory of one trial's
// batch for the next: S1, N = 17, two threads, 4 batch trials, 16.4 -> 13.4
// s and 285,000 -> 10,000 page faults; 20 trials of every estimator 105 ->
// 100 s; the same bits.
void KeepLargeTemporariesInTheHeap() {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
  mallopt(M_TOP_PAD, 256 << 20);
#endif
}

// Transparent huge pages for malloc's memory, through glibc's tunable
// glibc.malloc.hugetlb=1 (glibc 2.35 and later; older ones ignore it). glibc
// reads its tunables when the program starts, hence the program's
// re-execution with the variable set, once, before anything else runs. The
// batch touches its 1.3 GB problem and its solver's buffers in 4 KiB pages
// otherwise: measured on this machine, whose THP setting is "madvise" (S1,
// N = 17, two trials, every estimator), the batch took 10.0 s per trial
// with 974,000 page faults and 7.2 s with 23,000; the other estimators are
// unchanged. Where the system's setting is "always" this changes nothing.
// The program is left as it is where GLIBC_TUNABLES names the tunable
// already (=0 turns it off), where it has been re-executed once (glibc
// drops tunables for a secure-execution program), where it runs under
// valgrind (which does not follow exec by default) or was started through
// the dynamic loader, and where it cannot be re-executed (the environment
// is then restored).
void UseHugePagesForTheHeap(char** argv) {
#ifdef __GLIBC__
  constexpr char kMarker[] = "DCLIPSE_REEXECUTED_FOR_HUGE_PAGES";
  const auto has = [](const char* variable, const char* part) {
    const char* value = std::getenv(variable);
    return value != nullptr && std::string(value).find(part) != std::string::npos;
  };
  if (std::getenv(kMarker) != nullptr || has("GLIBC_TUNABLES", "glibc.malloc.hugetlb") ||
      has("LD_PRELOAD", "vgpreload") || getauxval(AT_SECURE) != 0) {
    return;
  }
  // The executable's own path, so that the process keeps its name; it is
  // the loader's where the program was started through ld.so.
  char path[4096];
  const ssize_t length = readlink("/proc/self/exe", path, sizeof(path) - 1);
  if (length <= 0) return;
  path[length] = '\0';
  const std::string exe = path, invoked = argv[0];
  const auto base = [](const std::string& p) { return p.substr(p.find_last_of('/') + 1); };
  if (base(exe) != base(invoked)) return;

  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const std::string old = tunables == nullptr ? "" : tunables;
  const std::string wanted = (old.empty() ? "" : old + ":") + "glibc.malloc.hugetlb=1";
  if (setenv("GLIBC_TUNABLES", wanted.c_str(), 1) != 0 || setenv(kMarker, "1", 1) != 0) return;
  execv(exe.c_str(), argv);  // returns only if it failed
  if (tunables == nullptr) {
    unsetenv("GLIBC_TUNABLES");
  } else {
    setenv("GLIBC_TUNABLES", old.c_str(), 1);
  }
  unsetenv(kMarker);
#else
  (void)argv;
#endif
}

}  // namespace

int Main(int argc, char** argv, const std::string& program, const std::string& usage,
         const std::function<int()>& main,
         const std::function<bool(const std::exception&)>& is_usage_error) {
  UseHugePagesForTheHeap(argv);
  KeepLargeTemporariesInTheHeap();
  gflags::SetUsageMessage(usage);
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  if (argc > 1) {
    std::cerr << program << ": unexpected argument '" << argv[1] << "' (flags are --name=value)\n";
    return 2;
  }
  std::string message;
  int status = 1;
  try {
    mpi::Init();
    status = main();
    mpi::Finalize();
    return status;
  } catch (const UsageError& e) {
    message = e.message;
    status = 2;
  } catch (const std::exception& e) {
    const bool usage_error = is_usage_error && is_usage_error(e);
    message = (usage_error ? "" : "error: ") + std::string(e.what());
    status = usage_error ? 2 : 1;
  }
  if (mpi::Active()) mpi::Abort(program, message, status);
  std::cerr << program << ": " << message << "\n";
  mpi::Finalize();
  return status;
}

}  // namespace dclipse::experiments::cli
