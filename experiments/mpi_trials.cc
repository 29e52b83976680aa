#include "experiments/mpi_trials.h"

#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <mpi.h>

namespace dclipse::experiments::mpi {
namespace {

// The tag of a trial's result (the only message there is).
constexpr int kTrialTag = 1;
// How long a waiting rank sleeps between two looks at its messages.
constexpr std::chrono::milliseconds kPollInterval(1);

bool initialized = false;  // by Init
int rank = 0;
int size = 1;
int ranks_on_host = 1;

// Throws std::runtime_error naming `call` and MPI's reason unless `code` is
// MPI_SUCCESS (MPI_COMM_WORLD returns its errors: MPI_ERRORS_RETURN).
void Check(int code, const char* call) {
  if (code == MPI_SUCCESS) return;
  char reason[MPI_MAX_ERROR_STRING];
  int length = 0;
  if (MPI_Error_string(code, reason, &length) != MPI_SUCCESS) length = 0;
  throw std::runtime_error(
      std::string(call) +
      " failed: " + (length > 0 ? std::string(reason, length) : "error " + std::to_string(code)));
}

// Tests `request` until it completes, sleeping in between.
void WaitSleeping(MPI_Request* request, const char* call) {
  for (;;) {
    int done = 0;
    Check(MPI_Test(request, &done, MPI_STATUS_IGNORE), call);
    if (done) return;
    std::this_thread::sleep_for(kPollInterval);
  }
}

class MpiTrialRanks final : public TrialRanks {
 public:
  int rank() const override { return mpi::rank; }
  int size() const override { return mpi::size; }

  void Send(const std::vector<std::uint8_t>& bytes) override {
    if (bytes.size() > static_cast<std::size_t>(INT_MAX)) {
      throw std::runtime_error("a trial's result of " + std::to_string(bytes.size()) +
                               " bytes is more than one MPI message holds");
    }
    // Sent without blocking and waited for sleeping: a large message waits
    // for rank 0 to take it.
    MPI_Request request;
    Check(MPI_Isend(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, 0, kTrialTag,
                    MPI_COMM_WORLD, &request),
          "MPI_Isend");
    WaitSleeping(&request, "MPI_Isend");
  }

  std::optional<std::vector<std::uint8_t>> Receive(std::chrono::milliseconds wait) override {
    const auto deadline = std::chrono::steady_clock::now() + wait;
    for (;;) {
      int arrived = 0;
      MPI_Message message;
      MPI_Status status;
      Check(MPI_Improbe(MPI_ANY_SOURCE, kTrialTag, MPI_COMM_WORLD, &arrived, &message, &status),
            "MPI_Improbe");
      if (arrived) {
        int count = 0;
        Check(MPI_Get_count(&status, MPI_BYTE, &count), "MPI_Get_count");
        std::vector<std::uint8_t> bytes(static_cast<std::size_t>(count));
        Check(MPI_Mrecv(bytes.data(), count, MPI_BYTE, &message, MPI_STATUS_IGNORE), "MPI_Mrecv");
        return bytes;
      }
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(kPollInterval);
    }
  }
};

MpiTrialRanks trial_ranks;

}  // namespace

bool LaunchedAsRank(const std::function<const char*(const char*)>& getenv) {
  if (const char* world_size = getenv("OMPI_COMM_WORLD_SIZE")) {
    return std::atoi(world_size) > 1;
  }
  return getenv("PMIX_RANK") != nullptr;
}

void Init() {
  if (initialized || !LaunchedAsRank([](const char* name) { return std::getenv(name); })) return;
  int provided = 0;
  if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
    throw std::runtime_error("MPI_Init_thread failed");
  }
  initialized = true;
  if (provided < MPI_THREAD_FUNNELED) {
    throw std::runtime_error("the MPI library gives thread level " + std::to_string(provided) +
                             " where MPI_THREAD_FUNNELED is needed");
  }
  Check(MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN), "MPI_Comm_set_errhandler");
  Check(MPI_Comm_rank(MPI_COMM_WORLD, &rank), "MPI_Comm_rank");
  Check(MPI_Comm_size(MPI_COMM_WORLD, &size), "MPI_Comm_size");
  MPI_Comm host;
  Check(MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &host),
        "MPI_Comm_split_type");
  Check(MPI_Comm_size(host, &ranks_on_host), "MPI_Comm_size");
  Check(MPI_Comm_free(&host), "MPI_Comm_free");
}

bool Active() { return initialized && size > 1; }
int Rank() { return rank; }
int Size() { return size; }
int RanksOnHost() { return ranks_on_host; }

TrialRanks* Ranks() { return Active() ? &trial_ranks : nullptr; }

void Barrier() {
  if (!Active()) return;
  MPI_Request request;
  Check(MPI_Ibarrier(MPI_COMM_WORLD, &request), "MPI_Ibarrier");
  WaitSleeping(&request, "MPI_Ibarrier");
}

void Finalize() {
  if (!initialized) return;
  // The ranks that are done wait here, sleeping, for the others: a rank
  // that fails meanwhile (rank 0 writing the results) aborts the job while
  // none is inside MPI_Finalize, where Open MPI 4.1's mpirun was seen to
  // crash tearing the job down (exit status 139 instead of the rank's).
  Barrier();
  initialized = false;
  MPI_Finalize();
}

void Abort(const std::string& program, const std::string& message, int status) {
  // One write of the whole line: every rank aborts at once, and pieces
  // written one by one interleave with the other ranks' on a shared stderr.
  const std::string line = program + ": rank " + std::to_string(rank) + " of " +
                           std::to_string(size) + ": " + message + "\n";
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, status);
  std::_Exit(status);  // MPI_Abort does not return; if it did, this rank still ends
}

}  // namespace dclipse::experiments::mpi
