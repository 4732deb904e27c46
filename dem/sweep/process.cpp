// Starting a sweep's child runs (chute/sweep/process.hpp).
#include "chute/sweep/process.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>

#include "chute/common/error.hpp"
#include "chute/process/child.hpp"

namespace chute::sweep {

pid_t spawn_child(const ChildSpec& spec) {
  process::Command c;
  c.program = "/proc/self/exe";
  c.argv = {process::self_exe(), "sweep", "_exec", std::to_string(::getpid()), spec.lock, "--"};
  c.argv.insert(c.argv.end(), spec.args.begin(), spec.args.end());
  // The environment, less the MPI launcher's variables (the child is no MPI process), with the
  // run's thread count.
  for (const std::string& v : process::environment()) {
    if (v.rfind("OMPI_", 0) == 0 || v.rfind("PMIX_", 0) == 0 || v.rfind("PMI_", 0) == 0) continue;
    if (spec.threads > 0 && v.rfind("OMP_NUM_THREADS=", 0) == 0) continue;
    c.env.push_back(v);
  }
  if (spec.threads > 0) c.env.push_back("OMP_NUM_THREADS=" + std::to_string(spec.threads));
  c.out = spec.log;
  c.append = true;
  // The child starts with the default signal dispositions and an empty mask, whatever the
  // sweep has installed.
  c.default_signals = true;
  std::string why;
  const pid_t pid = process::spawn(c, why);
  if (pid < 0) throw RunError("cannot start a child run (" + why + "), log " + spec.log);
  return pid;
}

int exec_child(long parent_pid, const std::string& lock, const std::vector<std::string>& args) {
#ifdef __linux__
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
#endif
  if (parent_pid > 0 && ::getppid() != static_cast<pid_t>(parent_pid)) {
    std::cerr << "chute sweep: the sweep (pid " << parent_pid << ") ended before this run "
              << "started; not starting it\n";
    return 128 + SIGTERM;
  }
  int keep = -1;
  if (!lock.empty()) {
    keep = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644); // no O_CLOEXEC: held across the exec
    if (keep < 0) {
      std::cerr << "chute sweep: cannot open the run lock " << lock << ": " << std::strerror(errno)
                << "\n";
      return 1;
    }
    while (::flock(keep, LOCK_EX) != 0 && errno == EINTR) {
    }
  }
  // Close what the sweep's process (MPI, HDF5) left open, except stdio and the lock.
  std::vector<int> fds;
  if (DIR* d = ::opendir("/proc/self/fd")) {
    const int self = ::dirfd(d);
    while (dirent* e = ::readdir(d)) {
      const int fd = std::atoi(e->d_name);
      if (e->d_name[0] == '.' || fd <= 2 || fd == keep || fd == self) continue;
      fds.push_back(fd);
    }
    ::closedir(d);
  }
  for (int fd : fds) ::close(fd);
  const std::string exe = process::self_exe();
  std::vector<std::string> argv_s = {exe};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  ::execv("/proc/self/exe", argv.data());
  std::cerr << "chute sweep: cannot exec " << exe << ": " << std::strerror(errno) << "\n";
  return 127;
}

} // namespace chute::sweep
