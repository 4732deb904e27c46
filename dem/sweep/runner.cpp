// `chute sweep run`: validate the whole grid, lay out the sweep directory, then schedule one
// child `chute dem run` per combination over a local pool of workers or over MPI ranks.
//
// MPI protocol (dynamic scheduling; rank 0 schedules and also runs its own children):
//   rank r -> 0  kRequest            a slot of rank r is free
//   0 -> rank r  kAssign  job | ""   the next run, or "" (no more work: stop asking)
//   rank r -> 0  kResult  result     a child of rank r ended
//   rank r -> 0  kBye                rank r has no child left and will ask for nothing more
//   0 -> rank r  kSignal  signal     the sweep was told to stop: forward it to your children
// Only rank 0 writes records, the index and progress lines; every rank appends the header and
// footer of its own children's logs.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#ifdef CHUTE_HAVE_MPI
#include <mpi.h>
#endif

#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_cast<void>(0) // see dem/src/scene.cpp
#endif
#include <toml++/toml.h>

#include "chute/common/error.hpp"
#include "chute/common/provenance.hpp"
#include "chute/common/version.hpp"
#include "chute/process/child.hpp"
#include "chute/process/stop_signals.hpp"
#include "chute/sweep/process.hpp"
#include "chute/sweep/sweep.hpp"
#include "sweep_internal.hpp"

namespace chute::sweep {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

const char* signal_name(int s) {
  return s == SIGINT ? "SIGINT" : s == SIGTERM ? "SIGTERM" : "a signal";
}

/// Started by mpirun/mpiexec (OpenMPI, MPICH) or srun with PMI/PMIx.
bool launched_by_mpi() { return !process::mpi_launch_variable().empty(); }

[[maybe_unused]] int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

enum Tag { kRequest = 11, kAssign = 12, kResult = 13, kBye = 14, kSignal = 15 };

/// The process's MPI world, or a world of one when not launched by MPI (or built without it).
class Comm {
public:
  explicit Comm(bool want) {
#ifdef CHUTE_HAVE_MPI
    if (want) {
      // The sweep's children are started with posix_spawn (no fork handlers run); silence
      // OpenMPI's fork warning anyway in case a transport would print it.
      ::setenv("OMPI_MCA_mpi_warn_on_fork", "0", 0);
      int inited = 0;
      MPI_Initialized(&inited);
      if (!inited) MPI_Init(nullptr, nullptr);
      MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
      MPI_Comm_size(MPI_COMM_WORLD, &size_);
      mpi_ = true;
    }
#else
    (void)want;
#endif
  }
  ~Comm() {
    finalize();
  }
  Comm(const Comm&) = delete;
  Comm& operator=(const Comm&) = delete;

  int rank() const noexcept {
    return rank_;
  }
  int size() const noexcept {
    return size_;
  }
  bool mpi() const noexcept {
    return mpi_;
  }

  void finalize() {
#ifdef CHUTE_HAVE_MPI
    if (mpi_ && !finalized_) {
      MPI_Finalize();
      finalized_ = true;
    }
#endif
  }
  void send(int dest, int tag, const std::string& payload) {
#ifdef CHUTE_HAVE_MPI
    MPI_Send(payload.data(), static_cast<int>(payload.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
#else
    (void)dest, (void)tag, (void)payload;
#endif
  }
  /// A waiting message from `source` (-1: any) with `tag` (-1: any)?
  bool probe(int source, int tag, int& src_out, int& tag_out) {
#ifdef CHUTE_HAVE_MPI
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(source < 0 ? MPI_ANY_SOURCE : source, tag < 0 ? MPI_ANY_TAG : tag, MPI_COMM_WORLD,
               &flag, &st);
    if (!flag) return false;
    src_out = st.MPI_SOURCE;
    tag_out = st.MPI_TAG;
    return true;
#else
    (void)source, (void)tag, (void)src_out, (void)tag_out;
    return false;
#endif
  }
  std::string recv(int source, int tag) {
#ifdef CHUTE_HAVE_MPI
    MPI_Status st;
    MPI_Probe(source, tag, MPI_COMM_WORLD, &st);
    int n = 0;
    MPI_Get_count(&st, MPI_CHAR, &n);
    std::string s(static_cast<std::size_t>(n), '\0');
    MPI_Recv(s.data(), n, MPI_CHAR, source, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return s;
#else
    (void)source, (void)tag;
    return {};
#endif
  }
  void abort(int code) {
#ifdef CHUTE_HAVE_MPI
    if (mpi_ && size_ > 1 && !finalized_) MPI_Abort(MPI_COMM_WORLD, code);
#endif
    (void)code;
  }
  int bcast(int v) {
#ifdef CHUTE_HAVE_MPI
    if (mpi_) MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
#endif
    return v;
  }

private:
  int rank_ = 0, size_ = 1;
  bool mpi_ = false, finalized_ = false;
};

// ---- jobs and results travel as '\0'-separated fields ------------------------------------

std::string join0(const std::vector<std::string>& f) {
  std::string s;
  for (const auto& x : f) s += x + '\0';
  return s;
}

std::vector<std::string> split0(const std::string& s) {
  std::vector<std::string> f;
  std::size_t b = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s[i] == '\0') {
      f.push_back(s.substr(b, i - b));
      b = i + 1;
    }
  return f;
}

struct Job {
  std::size_t index = 0;
  std::string id;
  std::string header; ///< appended to the log before the child starts
  ChildSpec spec;
};

std::string pack(const Job& j) {
  std::vector<std::string> f = {
      std::to_string(j.index),       j.id, j.header, j.spec.log, j.spec.lock,
      std::to_string(j.spec.threads)};
  f.insert(f.end(), j.spec.args.begin(), j.spec.args.end());
  return join0(f);
}

Job unpack_job(const std::string& s) {
  const auto f = split0(s);
  if (f.size() < 6) throw RunError("chute sweep: a damaged job message");
  Job j;
  j.index = std::stoull(f[0]);
  j.id = f[1];
  j.header = f[2];
  j.spec.log = f[3];
  j.spec.lock = f[4];
  j.spec.threads = std::stoi(f[5]);
  j.spec.args.assign(f.begin() + 6, f.end());
  return j;
}

struct Result {
  std::size_t index = 0;
  int exit_code = -1;
  double wall = 0;
  int rank = 0;
  std::string host;
};

std::string pack(const Result& r) {
  std::ostringstream w;
  w << std::setprecision(17) << r.wall;
  return join0({std::to_string(r.index), std::to_string(r.exit_code), w.str(),
                std::to_string(r.rank), r.host});
}

Result unpack_result(const std::string& s) {
  const auto f = split0(s);
  if (f.size() < 5) throw RunError("chute sweep: a damaged result message");
  return {std::stoull(f[0]), std::stoi(f[1]), std::stod(f[2]), std::stoi(f[3]), f[4]};
}

void append_to(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::app);
  out << text;
}

std::string seconds_text(double s) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(s < 10 ? 2 : 1) << s << " s";
  return os.str();
}

void sleep_for(double seconds) {
  timespec ts{static_cast<time_t>(seconds),
              static_cast<long>((seconds - std::floor(seconds)) * 1e9)};
  ::nanosleep(&ts, nullptr); // a signal cuts it short, as wanted
}

/// The children a rank is running.
class Pool {
public:
  struct Child {
    Job job;
    Clock::time_point t0;
  };

  void start(const Job& job, int rank) {
    std::ostringstream h;
    h << job.header << "# rank " << rank << " on " << host_name() << ", started " << utc_now_iso()
      << "\n";
    append_to(job.spec.log, h.str());
    const pid_t pid = spawn_child(job.spec);
    children_[pid] = {job, Clock::now()};
  }

  /// Children that ended since the last call.
  std::vector<Result> reap(int rank) {
    std::vector<Result> done;
    for (auto it = children_.begin(); it != children_.end();) {
      const std::optional<int> code = process::poll_exit_code(it->first);
      if (!code) {
        ++it;
        continue;
      }
      Result res;
      res.index = it->second.job.index;
      res.exit_code = *code;
      res.wall = std::chrono::duration<double>(Clock::now() - it->second.t0).count();
      res.rank = rank;
      res.host = host_name();
      std::ostringstream f;
      f << "# chute sweep: " << it->second.job.id << " ended with exit " << res.exit_code
        << " after " << seconds_text(res.wall) << ", " << utc_now_iso() << "\n";
      append_to(it->second.job.spec.log, f.str());
      done.push_back(res);
      it = children_.erase(it);
    }
    return done;
  }

  void signal_all(int sig) {
    for (const auto& [pid, _] : children_) ::kill(pid, sig);
  }
  std::size_t size() const noexcept { return children_.size(); }
  bool empty() const noexcept { return children_.empty(); }

private:
  std::map<pid_t, Child> children_;
};

/// DIR/.lock, held by the sweep that works in DIR (not inherited by its children).
class DirLock {
public:
  explicit DirLock(const fs::path& path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw InputError("cannot create the sweep lock '" + path.string() + "'");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      std::string holder = detail::read_file(path);
      while (!holder.empty() && (holder.back() == '\n' || holder.back() == '\r')) holder.pop_back();
      ::close(fd_);
      fd_ = -1;
      throw InputError("another chute sweep is working in '" + path.parent_path().string() + "' (" +
                       (holder.empty() ? std::string("see ") + path.string() : holder) +
                       "); wait for it to end or stop it (SIGTERM) first");
    }
    const std::string me = "pid " + std::to_string(::getpid()) + " on " + host_name() + "\n";
    if (::ftruncate(fd_, 0) == 0) (void)!::write(fd_, me.data(), me.size());
  }
  ~DirLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

private:
  int fd_ = -1;
};

std::string last_chute_line(const std::string& log) {
  std::ifstream in(log, std::ios::binary);
  if (!in) return {};
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(std::max<std::streamoff>(0, size - 8192));
  std::string line, last;
  while (std::getline(in, line))
    if (line.rfind("chute: ", 0) == 0 || line.rfind("chute dem run: ", 0) == 0) last = line;
  return last;
}

void write_text_atomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw RunError("cannot write '" + tmp.string() + "'");
    out << text;
    if (!out) throw RunError("cannot write '" + tmp.string() + "' (disk full?)");
  }
  fs::rename(tmp, path);
}

// Quotes a string for TOML (a basic string; the escapes TOML and JSON share).
std::string json_like(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\')
      out += '\\', out += static_cast<char>(c);
    else if (c == '\n')
      out += "\\n";
    else if (c == '\t')
      out += "\\t";
    else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else
      out += static_cast<char>(c);
  }
  return out + "\"";
}

/// The scene part of a runs/<id>.toml (after the comment header).
std::string scene_body(const std::string& text) {
  static const std::string marker = "# Written by chute sweep: edit the grid, not this file.\n";
  const auto p = text.find(marker);
  return p == std::string::npos ? text : text.substr(p + marker.size());
}

/// "_holdup-4_angle_deg-30" of "r0003_holdup-4_angle_deg-30".
std::string suffix_of(const std::string& id) {
  const auto p = id.find('_');
  return p == std::string::npos ? std::string() : id.substr(p);
}

// ---- workers on ranks > 0 -----------------------------------------------------------------

int worker_loop(Comm& comm, const SweepOptions& o) {
  Pool pool;
  bool asking = true;
  int stop = 0;
  while (true) {
    int src = 0, tag = 0;
    if (comm.probe(0, kSignal, src, tag)) {
      const std::string s = comm.recv(0, kSignal);
      const int sig = std::atoi(s.c_str());
      pool.signal_all(sig);
      asking = false;
    }
    if (process::StopSignals::received() && !stop) {
      stop = process::StopSignals::received();
      pool.signal_all(stop);
      asking = false;
    }
    for (const Result& r : pool.reap(comm.rank())) comm.send(0, kResult, pack(r));
    if (asking && pool.size() < static_cast<std::size_t>(o.workers)) {
      comm.send(0, kRequest, "");
      const std::string job = comm.recv(0, kAssign);
      if (job.empty())
        asking = false;
      else
        pool.start(unpack_job(job), comm.rank());
      continue;
    }
    if (!asking && pool.empty()) {
      comm.send(0, kBye, "");
      return stop ? 128 + stop : 0;
    }
    sleep_for(o.poll_seconds);
  }
}

// ---- the scheduler (rank 0) ---------------------------------------------------------------

class Scheduler {
public:
  Scheduler(const SweepOptions& o, Comm& comm) : o_(o), comm_(comm) {}

  /// Validates, lays out DIR and decides what each run needs. Returns false for --dry-run.
  bool prepare();
  SweepResult run();

private:
  Job make_job(std::size_t i);
  /// What to do with run i now, from its files on disk (the ladder included).
  Decision decide_run(std::size_t i, const RunFileState& f) const;
  void adopt_renumbered_runs();
  void started(const Job& job, int rank);
  void finished(const Result& r);
  void write_index();
  void log(const std::string& line) const { std::cerr << "chute sweep: " << line << "\n"; }
  std::string where(int rank) const {
    return comm_.size() > 1 ? " on rank " + std::to_string(rank) : std::string();
  }

  const SweepOptions& o_;
  Comm& comm_;
  Grid grid_;
  std::vector<ExpandedRun> runs_;
  SweepPaths paths_;
  std::unique_ptr<DirLock> lock_;
  std::vector<RunView> views_;
  std::vector<Action> actions_;
  std::vector<std::string> reasons_;
  std::vector<Decision> decisions_;
  std::deque<std::size_t> queue_;
  std::vector<std::size_t> only_; ///< --only, as run indices in the user's order
  std::size_t to_do_ = 0, started_ = 0;
};

bool Scheduler::prepare() {
  if (o_.workers < 1)
    throw InputError(out_of_range_message("--workers", std::to_string(o_.workers), ">= 1"));
  if (o_.threads < 0)
    throw InputError(out_of_range_message("--threads", std::to_string(o_.threads),
                                          ">= 0 (0: the scene's run.threads)"));
  // 1. The whole grid is parsed and every combination validated before anything is written.
  grid_ = load_grid_file(o_.grid_path);
  runs_ = expand(grid_);
  // A LAMMPS point of K > 1 ranks starts mpirun: inside an MPI job (this sweep's ranks) OpenMPI
  // cannot start a second one from a rank's child. K = 1 runs lmp alone (run-lammps strips the
  // job's variables, so lmp is a job of its own).
  if (const std::string mpi = process::mpi_launch_variable(); !mpi.empty() && grid_.lammps_ranks > 1)
    for (const auto& r : runs_)
      if (engine_of(grid_, r.combination) == "lammps")
        throw InputError(
            o_.grid_path + ": [lammps] ranks = " + std::to_string(grid_.lammps_ranks) +
            " under an MPI launcher (" + mpi + "): each LAMMPS point would start mpirun -np " +
            std::to_string(grid_.lammps_ranks) +
            " inside this MPI job (nested mpirun), which OpenMPI does not allow. Either run the "
            "sweep without mpirun (chute sweep run GRID --workers N: N points at a time, each "
            "on its ranks' cores) or set [lammps] ranks = 1 (lmp alone in each point)");
  for (const auto& k : grid_.overridden)
    log("note: " + k + " is set in the base scene and varied; the [vary] values are used");
  paths_.dir = o_.out_dir.empty() ? default_sweep_dir(o_.grid_path) : fs::path(o_.out_dir);
  const std::size_t n = runs_.size();
  // --only names a run by its id or by the id's number alone (r0007).
  std::map<std::string, std::size_t> index_of;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string& id = runs_[i].combination.id;
    index_of[id] = i;
    index_of[id.substr(0, id.find('_'))] = i;
  }
  std::set<std::string> selected;
  for (const std::string& name : o_.only) {
    if (!index_of.count(name))
      throw InputError("--only: no run '" + name + "' in grid '" + o_.grid_path +
                       "' (its ids are " + runs_.front().combination.id + " ... " +
                       runs_.back().combination.id +
                       ", or their numbers alone; `chute sweep run GRID --dry-run` lists them)");
    const std::string& id = runs_[index_of.at(name)].combination.id;
    if (!selected.insert(id).second) throw InputError("--only: run '" + id + "' is listed twice");
    only_.push_back(index_of.at(name));
  }

  // 2. Which runs' scenes differ from those on disk (a changed grid or base). Only the scene
  // counts, not the comment header (which numbers the run among all of them).
  const bool existed = fs::exists(paths_.grid());
  const bool grid_changed = existed && detail::read_file(paths_.grid()) != grid_.text;
  if (grid_changed && o_.force && !o_.dry_run && fs::is_directory(paths_.runs()))
    adopt_renumbered_runs();
  std::vector<bool> changed(n, false);
  std::size_t n_changed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const fs::path p = paths_.scene(runs_[i].combination.id);
    if (fs::exists(p) && scene_body(detail::read_file(p)) != scene_body(runs_[i].scene_file_text)) {
      changed[i] = true;
      ++n_changed;
    }
  }
  if ((grid_changed || n_changed) && o_.dry_run)
    log("warning: the grid or its base changed since " + paths_.dir.string() +
        " was made; a real start needs --force");
  if ((grid_changed || n_changed) && !o_.force && !o_.dry_run) {
    std::ostringstream os;
    os << (grid_changed
               ? "the grid " + o_.grid_path + " changed since " + paths_.dir.string() +
                     " was made from it (its copy: " + paths_.grid().string() + ")"
               : std::string("the base scene changed since ") + paths_.dir.string() + " was made");
    if (n_changed)
      os << "; " << n_changed << " of " << n << " runs would get a different scene (e.g. "
         << paths_
                .scene(runs_[std::find(changed.begin(), changed.end(), true) - changed.begin()]
                           .combination.id)
                .string()
         << ")";
    os << ". Rerun with --force to accept it (runs whose scene changed start again from "
          "scratch; the others are kept), or give a new --out directory";
    throw InputError(os.str());
  }

  // 3. The directory: created, locked, the grid and every run's scene written.
  if (!o_.dry_run) {
    fs::create_directories(paths_.runs());
    lock_ = std::make_unique<DirLock>(paths_.lock());
    if (!existed || grid_changed) write_text_atomic(paths_.grid(), grid_.text);
    const detail::SweepMeta old = detail::read_meta(paths_.dir);
    std::ostringstream meta;
    auto q = [](const std::string& s) { return json_like(s); };
    meta << "# chute sweep: what this directory was made from\n"
         << "name = " << q(grid_.name) << "\ngrid = " << q(fs::absolute(o_.grid_path).string())
         << "\ncreated = " << q(old.created.empty() ? utc_now_iso() : old.created)
         << "\nlast_command = " << q(command_line())
         << "\ncode_version = " << q(std::string(kVersion) + " (" + kGitVersion + ")") << "\n";
    write_text_atomic(paths_.dir / "sweep.toml", meta.str());
    for (std::size_t i = 0; i < n; ++i) {
      const fs::path p = paths_.scene(runs_[i].combination.id);
      if (!fs::exists(p) || detail::read_file(p) != runs_[i].scene_file_text)
        write_text_atomic(p, runs_[i].scene_file_text);
    }
  }

  // 4. Runs an earlier sweep left running (its children outlive it briefly: they checkpoint
  // on the SIGTERM they get when it dies) are waited for, so each run has one writer.
  std::vector<bool> busy(n, false);
  std::size_t n_busy = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (lock_held(paths_.run_lock(runs_[i].combination.id))) busy[i] = true, ++n_busy;
  if (n_busy && !o_.dry_run) {
    log("waiting (up to " + seconds_text(o_.lock_wait_seconds) + ") for " + std::to_string(n_busy) +
        " runs still running from an earlier start to stop");
    const auto t0 = Clock::now();
    while (n_busy && !process::StopSignals::received() &&
           std::chrono::duration<double>(Clock::now() - t0).count() < o_.lock_wait_seconds) {
      sleep_for(0.2);
      n_busy = 0;
      for (std::size_t i = 0; i < n; ++i)
        if (busy[i])
          busy[i] = lock_held(paths_.run_lock(runs_[i].combination.id)), n_busy += busy[i];
    }
  }

  // 5. Decide.
  views_.resize(n);
  actions_.assign(n, Action::Skip);
  reasons_.assign(n, "");
  decisions_.assign(n, Decision{});
  std::map<Action, std::size_t> counts;
  std::size_t left_out = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string& id = runs_[i].combination.id;
    RunView& v = views_[i];
    v.combination = runs_[i].combination;
    v.record = read_record(paths_.record(id));
    RunFileState f;
    detail::read_run(paths_.run_file(id), f, v.summary);
    if (busy[i]) {
      v.status = RunStatus::Running;
      reasons_[i] = "still running (another process holds " + paths_.run_lock(id).string() + ")";
      continue;
    }
    const Decision d = changed[i] ? decide(f, v.record, o_.retry_failed, true) : decide_run(i, f);
    decisions_[i] = d;
    v.status = d.status;
    actions_[i] = d.action;
    reasons_[i] = d.reason;
    if (!o_.only.empty() && !selected.count(id)) {
      if (d.action != Action::Skip) ++left_out;
      actions_[i] = Action::Skip;
      reasons_[i] = "not in --only";
      continue;
    }
    ++counts[d.action];
    if (d.action != Action::Skip && o_.only.empty()) queue_.push_back(i);
  }
  // --only: the queue takes the listed order (the user's priority), not the grid's.
  for (const std::size_t i : only_)
    if (actions_[i] != Action::Skip) queue_.push_back(i);
  to_do_ = queue_.size();
  std::size_t done = 0, failed = 0;
  for (const auto& v : views_)
    done += v.status == RunStatus::Done, failed += v.status == RunStatus::Failed;

  std::ostringstream plan;
  plan << "\"" << grid_.name << "\": " << n << " runs in " << paths_.dir.string() << ": "
       << counts[Action::Fresh] << " to start, " << counts[Action::Resume] << " to resume, "
       << counts[Action::Overwrite] << " to restart, " << done << " done";
  if (!o_.retry_failed && failed)
    plan << ", " << failed << " failed (kept; --retry-failed retries)";
  if (n_busy) plan << ", " << n_busy << " still running elsewhere";
  if (left_out) plan << ", " << left_out << " left for later (not in --only)";
  if (comm_.size() > 1)
    plan << "; MPI, " << comm_.size() << " ranks x " << o_.workers << " worker"
         << (o_.workers > 1 ? "s" : "");
  else
    plan << "; " << o_.workers << " local worker" << (o_.workers > 1 ? "s" : "");
  plan << ", threads per run: "
       << (o_.threads > 0 ? std::to_string(o_.threads) : std::string("run.threads"));
  log(plan.str());
  if (o_.workers > 1 && o_.threads == 0)
    for (const auto& r : runs_)
      if (r.scene.threads == 0) {
        log("note: run.threads = 0 lets every run use all cores; with --workers > 1 give "
            "--threads");
        break;
      }
  if (o_.dry_run) {
    for (std::size_t i = 0; i < n; ++i)
      std::cout << std::left << std::setw(40) << runs_[i].combination.id << " " << std::setw(8)
                << action_name(actions_[i]) << " " << reasons_[i] << "  ("
                << describe(grid_, runs_[i].combination) << ")\n";
    return false;
  }
  write_index();
  return true;
}

// A grid whose lists grew renumbers the runs after the new values: a new id whose files do not
// exist takes over the files of an old id with the same values and the same scene (--force
// only), so no finished run is redone for its new number.
void Scheduler::adopt_renumbered_runs() {
  std::set<std::string> ids;
  for (const auto& r : runs_) ids.insert(r.combination.id);
  std::map<std::string, std::vector<std::string>> old_by_suffix;
  for (const auto& e : fs::directory_iterator(paths_.runs())) {
    if (e.path().extension() != ".toml") continue;
    const std::string id = e.path().stem().string();
    if (!ids.count(id)) old_by_suffix[suffix_of(id)].push_back(id);
  }
  for (const auto& r : runs_) {
    const std::string& id = r.combination.id;
    if (fs::exists(paths_.scene(id)) || fs::exists(paths_.run_file(id))) continue;
    auto& candidates = old_by_suffix[suffix_of(id)];
    for (auto it = candidates.begin(); it != candidates.end(); ++it) {
      if (lock_held(paths_.run_lock(*it)) ||
          scene_body(detail::read_file(paths_.scene(*it))) != scene_body(r.scene_file_text))
        continue;
      for (const auto& [from, to] : {std::pair{paths_.run_file(*it), paths_.run_file(id)},
                                     std::pair{paths_.log(*it), paths_.log(id)},
                                     std::pair{paths_.record(*it), paths_.record(id)},
                                     std::pair{paths_.scene(*it), paths_.scene(id)}})
        if (fs::exists(from)) fs::rename(from, to);
      log("note: " + *it + " is now " + id + " (same values and scene; its files were renamed)");
      candidates.erase(it);
      break;
    }
  }
}

Decision Scheduler::decide_run(std::size_t i, const RunFileState& f) const {
  const std::string& id = runs_[i].combination.id;
  RunFileState last;
  if (const int k = paths_.segments(id); k > 0 && !grid_.stiffen_ladder.empty()) {
    std::optional<runfile::RunSummary> ignored;
    detail::read_run(paths_.segment(id, k), last, ignored);
  }
  return decide(f, views_[i].record, o_.retry_failed, false, grid_.stiffen_ladder, last);
}

Job Scheduler::make_job(std::size_t i) {
  const std::string& id = runs_[i].combination.id;
  Job j;
  j.index = i;
  j.id = id;
  const std::string scene = fs::absolute(paths_.scene(id)).string();
  const std::string h5 = fs::absolute(paths_.run_file(id)).string();
  const bool lammps = engine_of(grid_, runs_[i].combination) == "lammps";
  if (actions_[i] == Action::Resume && !lammps) {
    j.spec.args = {"dem", "run", "--resume", h5};
  } else if (actions_[i] == Action::Stiffen) {
    // The tripped file becomes the next segment (kept: its series and provenance are part of
    // the run's history), and the new run file starts from its state.
    int k = paths_.segments(id);
    if (!decisions_[i].from_segment) {
      ++k;
      std::error_code ec;
      fs::rename(paths_.run_file(id), paths_.segment(id, k), ec);
      if (ec)
        throw RunError("cannot rename " + paths_.run_file(id).string() + " to " +
                       paths_.segment(id, k).string() + ": " + ec.message());
    }
    toml::table quoted;
    quoted.insert("v", fs::absolute(paths_.segment(id, k)).string());
    std::ostringstream q;
    q << quoted;
    j.spec.args = {"dem",
                   "run",
                   scene,
                   "-o",
                   h5,
                   "--set",
                   "contact.stiffness=" + detail::number(decisions_[i].stiffness),
                   "--set",
                   "initial.run_file=" + q.str().substr(q.str().find('=') + 1)};
  } else if (lammps) {
    // Export, LAMMPS, import in one child. Interrupted, it goes on from its folder (run-lammps:
    // LAMMPS resumes from its last restart, or a finished LAMMPS run is imported again); a run
    // file an interrupted import left is written again from the dumps (--overwrite).
    j.spec.args = {"dem",
                   "run-lammps",
                   scene,
                   "-o",
                   h5,
                   "--ranks",
                   std::to_string(grid_.lammps_ranks),
                   "--lmp",
                   grid_.lammps_lmp,
                   "--mpirun",
                   grid_.lammps_mpirun};
    for (const auto& a : grid_.lammps_accept)
      j.spec.args.insert(j.spec.args.end(), {"--accept", a});
    if (actions_[i] == Action::Resume) j.spec.args.push_back("--overwrite");
  } else {
    j.spec.args = {"dem", "run", scene, "-o", h5};
  }
  if (actions_[i] == Action::Overwrite) j.spec.args.push_back("--overwrite");
  if (o_.threads > 0)
    j.spec.args.insert(j.spec.args.end(), {"--threads", std::to_string(o_.threads)});
  j.spec.log = fs::absolute(paths_.log(id)).string();
  j.spec.lock = fs::absolute(paths_.run_lock(id)).string();
  j.spec.threads = o_.threads;
  std::ostringstream h;
  const int attempt = (views_[i].record ? views_[i].record->attempts : 0) + 1;
  h << "\n# ==== chute sweep \"" << grid_.name << "\": run " << id << " (" << i + 1 << " of "
    << runs_.size() << "), attempt " << attempt << ": " << action_name(actions_[i]) << " ("
    << reasons_[i] << ")\n# " << describe(grid_, runs_[i].combination) << "\n# command: chute";
  for (const auto& a : j.spec.args) h << " " << a;
  h << "\n";
  j.header = h.str();
  return j;
}

void Scheduler::started(const Job& job, int rank) {
  RunView& v = views_[job.index];
  RunRecord r = v.record.value_or(RunRecord{});
  r.status = RunStatus::Running;
  r.rank = rank;
  r.host = rank == 0 ? host_name() : std::string();
  r.started = utc_now_iso();
  r.ended.clear();
  r.wall_seconds = std::nan("");
  r.exit_code = -1;
  r.attempts += 1;
  r.message.clear();
  write_record(paths_.record(job.id), r);
  v.record = r;
  v.status = RunStatus::Running;
  ++started_;
  log("start  " + job.id + where(rank) + " (" + action_name(actions_[job.index]) + ", " +
      std::to_string(started_) + "/" + std::to_string(to_do_) + ")");
  write_index();
}

void Scheduler::finished(const Result& res) {
  RunView& v = views_[res.index];
  const std::string& id = runs_[res.index].combination.id;
  RunFileState f;
  detail::read_run(paths_.run_file(id), f, v.summary);
  v.status = outcome_status(res.exit_code, f);
  RunRecord r = v.record.value_or(RunRecord{});
  r.status = v.status;
  r.rank = res.rank;
  r.host = res.host;
  r.ended = utc_now_iso();
  r.wall_seconds = res.wall;
  r.exit_code = res.exit_code;
  std::ostringstream what;
  what << status_name(v.status);
  if (v.status == RunStatus::Done && v.summary) {
    what << " (" << v.summary->state;
    auto it = v.summary->scalars.find("V_L");
    if (it != v.summary->scalars.end())
      what << ", V_L = " << std::setprecision(5) << it->second.value;
    what << ")";
  } else if (v.status == RunStatus::Interrupted) {
    r.message = "exit " + std::to_string(res.exit_code) + ", checkpointed";
    if (v.summary) r.message += " at t = " + detail::number(v.summary->duration);
    what << " (" << r.message << ")";
  } else if (v.status != RunStatus::Done) {
    const std::string why = last_chute_line(paths_.log(id).string());
    r.message = "exit " + std::to_string(res.exit_code) + (why.empty() ? "" : ": " + why);
    what << " (" << r.message << "; log " << paths_.log(id).string() << ")";
  }
  write_record(paths_.record(id), r);
  v.record = r;
  log("finish " + id + where(res.rank) + " after " + seconds_text(res.wall) + ": " + what.str());
  if (v.status == RunStatus::Failed && !process::StopSignals::received()) {
    const Decision d = decide_run(res.index, f);
    if (d.action == Action::Stiffen) {
      decisions_[res.index] = d;
      actions_[res.index] = d.action;
      reasons_[res.index] = d.reason;
      queue_.push_front(res.index);
      ++to_do_;
      log("note: " + id + " " + d.reason);
    }
  }
  write_index();
}

void Scheduler::write_index() {
  IndexMeta meta;
  meta.command = command_line();
  meta.created = utc_now_iso();
  meta.grid_toml = grid_.text;
  SweepView sv;
  sv.grid = grid_;
  sv.paths = paths_;
  sv.runs = views_;
  const IndexTable t = build_index(vary_keys(grid_), sweep_entries(sv, paths_.dir));
  try {
    write_index_csv(paths_.index_csv(), t);
    write_index_h5(paths_.index_h5(), t, meta);
  } catch (const std::exception& e) {
    log(std::string("warning: cannot write the index: ") + e.what());
  }
}

SweepResult Scheduler::run() {
  Pool pool;
  int stop = 0;
  int byes = 0;
  const int others = comm_.size() - 1;
  auto next_job = [&]() -> std::optional<Job> {
    if (stop || queue_.empty()) return std::nullopt;
    const std::size_t i = queue_.front();
    queue_.pop_front();
    return make_job(i);
  };
  while (true) {
    if (process::StopSignals::received() && !stop) {
      stop = process::StopSignals::received();
      log(std::string(signal_name(stop)) +
          ": stopping; the running runs checkpoint and stop (rerun the same command to resume)");
      pool.signal_all(stop);
      for (int r = 1; r <= others; ++r) comm_.send(r, kSignal, std::to_string(stop));
    }
    while (pool.size() < static_cast<std::size_t>(o_.workers)) {
      auto job = next_job();
      if (!job) break;
      started(*job, 0);
      try {
        pool.start(*job, 0);
      } catch (const RunError& e) {
        log(std::string("warning: ") + e.what());
        finished({job->index, 127, 0.0, 0, host_name()});
      }
    }
    for (const Result& r : pool.reap(0)) finished(r);
    int src = 0, tag = 0;
    while (others && comm_.probe(-1, -1, src, tag)) {
      const std::string msg = comm_.recv(src, tag);
      if (tag == kRequest) {
        auto job = next_job();
        if (job) started(*job, src);
        comm_.send(src, kAssign, job ? pack(*job) : std::string());
      } else if (tag == kResult) {
        finished(unpack_result(msg));
      } else if (tag == kBye) {
        ++byes;
      }
    }
    if ((stop || queue_.empty()) && pool.empty() && byes == others) break;
    sleep_for(o_.poll_seconds);
  }
  write_index();

  SweepResult res;
  res.dir = paths_.dir.string();
  std::map<RunStatus, std::size_t> n;
  for (const auto& v : views_) {
    ++n[v.status];
    if (v.status == RunStatus::Failed)
      res.failed.push_back(v.combination.id + " (" + paths_.log(v.combination.id).string() + ")");
  }
  std::ostringstream os;
  os << "\"" << grid_.name << "\": " << views_.size() << " runs: " << n[RunStatus::Done]
     << " done, " << n[RunStatus::Failed] << " failed, " << n[RunStatus::Interrupted]
     << " interrupted, " << n[RunStatus::Pending] << " pending";
  if (n[RunStatus::Running]) os << ", " << n[RunStatus::Running] << " running elsewhere";
  os << "; index " << paths_.index_csv().string();
  log(os.str());
  if (stop)
    res.exit_code = 128 + stop;
  else if (!res.failed.empty())
    res.exit_code = 1;
  return res;
}

} // namespace

SweepResult run_sweep(const SweepOptions& o) {
  const bool want_mpi = launched_by_mpi();
#ifndef CHUTE_HAVE_MPI
  if (want_mpi && env_int("OMPI_COMM_WORLD_SIZE", env_int("PMI_SIZE", 1)) > 1) {
    if (env_int("OMPI_COMM_WORLD_RANK", env_int("PMI_RANK", 0)) > 0) {
      SweepResult r;
      r.root = false;
      r.exit_code = 0;
      return r; // rank 0 runs the sweep alone and says why
    }
    std::cerr << "chute sweep: warning: started by an MPI launcher, but this chute was built "
                 "without MPI; rank 0 runs the whole sweep locally\n";
  }
#endif
  Comm comm(want_mpi);
  process::StopSignals signals;
  if (comm.rank() != 0) {
    const int go = comm.bcast(0);
    SweepResult r;
    r.root = false;
    if (go != 0) {
      comm.finalize();
      r.exit_code = go < 0 ? 0 : go;
      return r;
    }
    r.exit_code = worker_loop(comm, o);
    comm.finalize();
    return r;
  }
  Scheduler s(o, comm);
  bool go = false;
  try {
    go = s.prepare();
  } catch (const InputError&) {
    comm.bcast(2);
    comm.finalize();
    throw;
  } catch (...) {
    comm.bcast(1);
    comm.finalize();
    throw;
  }
  if (!go) {
    comm.bcast(-1);
    comm.finalize();
    return {};
  }
  comm.bcast(0);
  try {
    SweepResult r = s.run();
    comm.finalize();
    return r;
  } catch (...) {
    comm.abort(1); // the other ranks wait on rank 0: do not leave them hanging
    throw;
  }
}

} // namespace chute::sweep
