#pragma once
// Child processes: the one place that starts and waits for them (posix_spawn, waitpid). The
// sweep runs each grid point as a child `chute dem run` (chute/sweep/process.hpp), the demo runs
// `chute calibrate` and `chute compare` as children; both go through here.
#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

namespace chute::process {

struct Command {
  std::string program;           ///< the file to execute
  std::vector<std::string> argv; ///< argv[0] first
  std::vector<std::string> env;  ///< the whole environment, NAME=value
  std::string out;               ///< stdout goes to this file (stdin is /dev/null)
  std::string err;               ///< stderr goes to this file; empty: with stdout
  bool append = false;           ///< append to out and err instead of truncating them
  std::string dir{};             ///< working directory of the child; empty: this one's
  /// Start the child with the default disposition of every signal and an empty mask, whatever
  /// this process has installed or ignores.
  bool default_signals = false;
};

/// The running executable (readlink /proc/self/exe).
std::string self_exe();

/// This process's environment, NAME=value.
std::vector<std::string> environment();

/// The variable, NAME=value, that says an MPI launcher started this process (mpirun/mpiexec of
/// OpenMPI or MPICH, srun with PMI/PMIx: OMPI_COMM_WORLD_SIZE, PMIX_RANK, PMI_RANK, PMI_SIZE);
/// empty when none did.
std::string mpi_launch_variable();

/// `env` without what ties a process to the MPI job that started this one (OMPI_*, PMIX_*,
/// PMI_*): an MPI program started with it initialises as a job of its own (a singleton)
/// instead of trying to join this job as one of its ranks.
std::vector<std::string> without_mpi_job(const std::vector<std::string>& env);

/// Starts `c`; returns its pid, or -1 with the reason in `why` when it cannot be started.
pid_t spawn(const Command& c, std::string& why);

/// Exit code of a waitpid status: the exit status, or 128 + signal when killed; -1 otherwise.
int exit_code_of(int wait_status) noexcept;

/// Waits for `pid` to end; returns its exit code (exit_code_of), -1 when it cannot be waited for.
int wait_exit_code(pid_t pid) noexcept;

/// The exit code of `pid` if it has ended (-1 when it cannot be waited for), nothing while it
/// runs. Does not block.
std::optional<int> poll_exit_code(pid_t pid) noexcept;

} // namespace chute::process
