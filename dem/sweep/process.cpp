// Starting a sweep's child runs (chute/sweep/process.hpp).
#include "chute/sweep/process.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <unistd.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif

#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>

#include "chute/common/error.hpp"

extern char** environ;

namespace chute::sweep {

std::string self_exe() {
  char buf[PATH_MAX + 1] = {0};
  const ssize_t n = ::readlink("/proc/self/exe", buf, PATH_MAX);
  if (n <= 0) return "/proc/self/exe";
  return std::string(buf, static_cast<std::size_t>(n));
}

pid_t spawn_child(const ChildSpec& spec) {
  const std::string exe = self_exe();
  std::vector<std::string> argv_s = {exe,       "sweep", "_exec", std::to_string(::getpid()),
                                     spec.lock, "--"};
  argv_s.insert(argv_s.end(), spec.args.begin(), spec.args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);

  // The environment, less the MPI launcher's variables (the child is no MPI process), with the
  // run's thread count.
  std::vector<std::string> env_s;
  for (char** e = environ; e && *e; ++e) {
    const std::string v = *e;
    if (v.rfind("OMPI_", 0) == 0 || v.rfind("PMIX_", 0) == 0 || v.rfind("PMI_", 0) == 0) continue;
    if (spec.threads > 0 && v.rfind("OMP_NUM_THREADS=", 0) == 0) continue;
    env_s.push_back(v);
  }
  if (spec.threads > 0) env_s.push_back("OMP_NUM_THREADS=" + std::to_string(spec.threads));
  std::vector<char*> envp;
  for (auto& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, spec.log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  // The child starts with the default signal dispositions and an empty mask, whatever the
  // sweep has installed.
  posix_spawnattr_t at;
  posix_spawnattr_init(&at);
  sigset_t all, none;
  sigfillset(&all);
  sigemptyset(&none);
  posix_spawnattr_setsigdefault(&at, &all);
  posix_spawnattr_setsigmask(&at, &none);
  posix_spawnattr_setflags(&at, POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, "/proc/self/exe", &fa, &at, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&at);
  if (rc != 0)
    throw RunError("cannot start a child run (" + std::string(std::strerror(rc)) + "), log " +
                   spec.log);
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
  const std::string exe = self_exe();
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
