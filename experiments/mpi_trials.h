// Monte Carlo studies over the processes of an MPI job: `mpirun -n K
// dclipse_sim ...` (or Slurm's srun) starts K ranks of the binary; each runs
// its share of the trials (experiments/monte_carlo.h: trial m on rank
// m % K) and sends their results to rank 0, which reduces them all in trial
// order, prints and writes the result files. Without an MPI launcher nothing
// here calls MPI, and the binary runs as one process.
//
// Every MPI call is made from the main thread (MPI_THREAD_FUNNELED); the
// trials' worker threads never call MPI.
#ifndef DCLIPSE_EXPERIMENTS_MPI_TRIALS_H_
#define DCLIPSE_EXPERIMENTS_MPI_TRIALS_H_

#include <functional>
#include <string>

#include "experiments/monte_carlo.h"

namespace dclipse::experiments::mpi {

// Whether `getenv` describes a process that an MPI launcher started as one
// of several ranks: OMPI_COMM_WORLD_SIZE > 1 (Open MPI's mpirun; `mpirun
// -n 1` is one process), or, without it, PMIX_RANK set (another PMIx
// launcher, such as `srun --mpi=pmix`; the job's size is then MPI's).
bool LaunchedAsRank(const std::function<const char*(const char*)>& getenv);

// Starts MPI if LaunchedAsRank(std::getenv), and nothing otherwise. Call it
// once, from the main thread; throws std::runtime_error if MPI cannot start.
void Init();

// Whether Init started MPI in a job of more than one rank.
bool Active();
int Rank();         // 0 when not Active
int Size();         // 1 when not Active
int RanksOnHost();  // the job's ranks on this host, this one included; 1 when not Active

// The job's ranks as the Monte Carlo runner sees them (StudyOptions::ranks);
// nullptr when not Active. Its calls throw std::runtime_error naming the MPI
// call that failed.
TrialRanks* Ranks();

// Returns once every rank has called it; sleeps while it waits, where an
// MPI_Barrier would spin a core.
void Barrier();

// Ends MPI if Init started it: waits (Barrier) for every rank, then
// MPI_Finalize.
void Finalize();

// Prints "<program>: rank r of K: <message>" on stderr and ends the whole
// job (MPI_Abort): every rank exits, and the launcher with `status`.
[[noreturn]] void Abort(const std::string& program, const std::string& message, int status);

}  // namespace dclipse::experiments::mpi

#endif  // DCLIPSE_EXPERIMENTS_MPI_TRIALS_H_
