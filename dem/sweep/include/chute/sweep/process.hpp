#pragma once
// Child processes of a sweep. Each run is `chute dem run ...` in its own process, so a run that
// crashes or trips never takes the sweep down. The child is started (posix_spawn of
// /proc/self/exe) through a small hidden step, `chute sweep _exec`, that
//   - asks the kernel for SIGTERM when the sweep dies (PR_SET_PDEATHSIG): a sweep killed with
//     SIGKILL leaves no orphan running on, each child checkpoints and exits 143;
//   - takes an flock on runs/<id>.lock and keeps it across the exec, so "this run is running"
//     is a lock anyone can test (`sweep status`, a restarted sweep waiting for old children);
//   - closes every other inherited descriptor (MPI's sockets) and execs `chute dem run`.
#include <sys/types.h>

#include <string>
#include <vector>

namespace chute::sweep {

struct ChildSpec {
  std::vector<std::string> args; ///< after the program name: dem run ...
  std::string log;               ///< stdout and stderr, appended
  std::string lock;              ///< runs/<id>.lock
  int threads = 0;               ///< > 0: OMP_NUM_THREADS in the child's environment
};

/// Starts a child (chute/process/child.hpp); returns its pid. Throws RunError when it cannot be
/// started.
pid_t spawn_child(const ChildSpec& spec);

/// `chute sweep _exec PARENT LOCK -- ARGS...`: the child side described above. Returns only on
/// failure (with the exit code to use).
int exec_child(long parent_pid, const std::string& lock, const std::vector<std::string>& args);

} // namespace chute::sweep
