#pragma once
// Helpers for the run-driver tests: small scenes, scratch directories, and the real `chute`
// binary run as a child process (for signals and exit codes).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "chute/dem/io/h5.hpp"
#include "chute/dem/run_session.hpp"
#include "test_helpers.hpp"

namespace chute::test {

namespace fs = std::filesystem;

/// In-process run options: output file, scene overrides, no progress output.
inline dem::RunOptions run_options(const fs::path& out, std::vector<std::string> sets) {
  dem::RunOptions o;
  o.output = out.string();
  o.overrides = std::move(sets);
  o.quiet = true;
  return o;
}

/// The run control of an in-process run: no hooks (the library installs no signal handlers).
inline dem::RunControl quiet_control() {
  return {};
}

/// A whole dataset of a run file.
template <class T>
std::vector<T> dataset(const fs::path& file, const std::string& name) {
  dem::h5::Quiet q;
  auto f = dem::h5::open_file(file.string(), false);
  return dem::h5::read<T>(f.id(), name);
}

/// Exact equality of two double arrays, NaN-safe (bitwise).
inline bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

/// A small channel with side walls: L = W = 6, H = 1 (69 grains), serial.
inline std::vector<std::string> tiny_channel(double duration) {
  return {"geometry.length=6", "geometry.width=6", "geometry.holdup=1", "run.threads=1",
          "run.duration=" + std::to_string(duration)};
}

/// A pile at rest in the tiny channel (angle 0, a small initial speed) run until steady: steady
/// after a few time units through the detector's absolute floors, then averaged for 0.5.
inline std::vector<std::string> settling_pile() {
  auto sets = tiny_channel(1);
  for (const char* s :
       {"geometry.angle_deg=0", "run.mode=\"until_steady\"", "run.steady_window=1.0",
        "run.steady_tolerance=0.05", "run.average_window=0.5", "run.max_duration=30",
        "output.series_interval=0.05", "initial.speed=0.1"})
    sets.push_back(s);
  return sets;
}

/// A fresh scratch directory per test (removed and recreated).
inline fs::path scratch(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("chute_test_run_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

inline std::vector<std::string> with_sets(std::vector<std::string> args,
                                          const std::vector<std::string>& sets) {
  for (const auto& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return args;
}

/// Starts CHUTE_BINARY with `args`, stdout+stderr into `log`.
inline pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    FILE* f = std::fopen(log.c_str(), "w");
    if (f) {
      ::dup2(fileno(f), 1);
      ::dup2(fileno(f), 2);
    }
    std::vector<char*> argv;
    std::string bin = CHUTE_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(bin.c_str(), argv.data());
    std::_Exit(127);
  }
  return pid;
}

/// Exit code of a finished child: its status, or 128 + signal when it was killed.
inline int wait_code(pid_t pid) {
  int st = 0;
  ::waitpid(pid, &st, 0);
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
  return -1;
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

/// Runs the binary to completion; returns the exit code and puts its output in `out`.
inline int run_cli(const std::vector<std::string>& args, const fs::path& dir,
                   std::string* out = nullptr) {
  static int n = 0;
  const fs::path log = dir / ("cli_" + std::to_string(n++) + ".log");
  const int rc = wait_code(spawn(args, log));
  if (out) *out = slurp(log);
  return rc;
}

/// The step of the checkpoint in a run file, or -1 when it cannot be read (yet).
inline long long checkpoint_step(const fs::path& file) {
  try {
    dem::h5::Quiet q;
    if (!fs::exists(file)) return -1;
    auto f = dem::h5::open_file(file.string(), false);
    if (!dem::h5::exists(f.id(), "checkpoint")) return -1;
    auto g = dem::h5::open_group(f.id(), "checkpoint");
    long long s = -1;
    dem::h5::read_attr(g.id(), "step", s);
    return s;
  } catch (...) {
    return -1;
  }
}

/// Waits (up to `timeout_s`) until the file's checkpoint is past step `after`.
inline long long wait_for_checkpoint(const fs::path& file, long long after, double timeout_s = 60) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    const long long s = checkpoint_step(file);
    if (s > after) return s;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return -1;
}

} // namespace chute::test
