// Run records, run-file probes and the restart decision of a sweep (chute/sweep/state.hpp).
#include "chute/sweep/state.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>

#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_cast<void>(0) // see dem/src/scene.cpp
#endif
#include <toml++/toml.h>

#include "chute/common/error.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/runfile/summary.hpp"
#include "sweep_internal.hpp"

namespace chute::sweep {
namespace fs = std::filesystem;

fs::path default_sweep_dir(const std::string& grid_path) {
  const fs::path p(grid_path);
  return p.parent_path() / (p.stem().string() + ".sweep");
}

const char* status_name(RunStatus s) noexcept {
  switch (s) {
  case RunStatus::Pending:
    return "pending";
  case RunStatus::Running:
    return "running";
  case RunStatus::Done:
    return "done";
  case RunStatus::Failed:
    return "failed";
  case RunStatus::Interrupted:
    return "interrupted";
  }
  return "pending";
}

int SweepPaths::segments(const std::string& id) const {
  int k = 0;
  std::error_code ec;
  while (fs::exists(segment(id, k + 1), ec)) ++k;
  return k;
}

double next_stiffness(const std::vector<double>& ladder, double k) noexcept {
  for (double v : ladder)
    if (v > k) return v;
  return std::nan("");
}

void detail::fill_trip_facts(const fs::path& path, const runfile::RunSummary& s, RunFileState& f) {
  f.stiffness = s.stiffness;
  if (s.state != "tripped") return;
  try {
    dem::h5::Quiet q;
    dem::h5::Handle h = dem::h5::open_file(path.string(), false);
    if (!dem::h5::exists(h.id(), "tripwire")) return;
    dem::h5::Handle g = dem::h5::open_group(h.id(), "tripwire");
    dem::h5::read_attr(g.id(), "reason", f.trip_reason);
  } catch (const std::exception&) {
    f.trip_reason.clear();
  }
}

const char* action_name(Action a) noexcept {
  switch (a) {
  case Action::Skip:
    return "skip";
  case Action::Fresh:
    return "start";
  case Action::Resume:
    return "resume";
  case Action::Overwrite:
    return "restart";
  case Action::Stiffen:
    return "stiffen";
  }
  return "start";
}

namespace {
std::string detail_number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::optional<RunStatus> status_from(const std::string& s) {
  for (RunStatus r : {RunStatus::Pending, RunStatus::Running, RunStatus::Done, RunStatus::Failed,
                      RunStatus::Interrupted})
    if (s == status_name(r)) return r;
  return std::nullopt;
}
} // namespace

std::optional<RunRecord> read_record(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream os;
  os << in.rdbuf();
  toml::table t;
  try {
    t = toml::parse(os.str(), path.string());
  } catch (const toml::parse_error&) {
    return std::nullopt;
  }
  RunRecord r;
  const auto st = status_from(t["status"].value_or<std::string>(""));
  if (!st) return std::nullopt;
  r.status = *st;
  r.rank = static_cast<int>(t["rank"].value_or<std::int64_t>(-1));
  r.host = t["host"].value_or<std::string>("");
  r.started = t["started"].value_or<std::string>("");
  r.ended = t["ended"].value_or<std::string>("");
  r.wall_seconds = t["wall_seconds"].value_or<double>(std::nan(""));
  r.exit_code = static_cast<int>(t["exit_code"].value_or<std::int64_t>(-1));
  r.attempts = static_cast<int>(t["attempts"].value_or<std::int64_t>(0));
  r.message = t["message"].value_or<std::string>("");
  return r;
}

void write_record(const fs::path& path, const RunRecord& r) {
  toml::table t;
  t.insert("status", status_name(r.status));
  t.insert("rank", r.rank);
  t.insert("host", r.host);
  t.insert("started", r.started);
  t.insert("ended", r.ended);
  if (std::isfinite(r.wall_seconds)) t.insert("wall_seconds", r.wall_seconds);
  t.insert("exit_code", r.exit_code);
  t.insert("attempts", r.attempts);
  t.insert("message", r.message);
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw RunError("cannot write '" + tmp.string() + "'");
    out << "# chute sweep: the scheduler's record of this run\n" << t << "\n";
    if (!out) throw RunError("cannot write '" + tmp.string() + "'");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw RunError("cannot rename '" + tmp.string() + "': " + ec.message());
}

RunFileState probe_run_file(const fs::path& path) {
  RunFileState f;
  std::error_code ec;
  f.exists = fs::exists(path, ec);
  if (!f.exists) return f;
  try {
    const runfile::RunSummary s = runfile::read_run_summary(path.string());
    f.readable = true;
    f.state = s.state;
    detail::fill_trip_facts(path, s, f);
  } catch (const std::exception& e) {
    f.error = e.what();
  }
  return f;
}

RunStatus current_status(const RunFileState& file, const std::optional<RunRecord>& record,
                         bool running_now) {
  if (running_now) return RunStatus::Running;
  const bool failed_record = record && record->status == RunStatus::Failed;
  if (!file.exists) return failed_record ? RunStatus::Failed : RunStatus::Pending;
  if (!file.readable) return RunStatus::Failed;
  if (file.state == "finished" || file.state == "steady") return RunStatus::Done;
  if (file.state == "running") return failed_record ? RunStatus::Failed : RunStatus::Interrupted;
  return RunStatus::Failed; // tripped, or a state this version does not know
}

Decision decide(const RunFileState& file, const std::optional<RunRecord>& record, bool retry_failed,
                bool scene_changed, const std::vector<double>& ladder,
                const RunFileState& last_segment) {
  const RunStatus now = current_status(file, record, false);
  if (scene_changed)
    return {file.exists ? Action::Overwrite : Action::Fresh, now,
            "its scene changed (--force): started again from scratch"};
  // The overlap guard tripped: go on from the tripped state at the next k_n of the ladder.
  const bool segment_only = !file.exists && last_segment.exists;
  const RunFileState& tripped = segment_only ? last_segment : file;
  if (tripped.readable && tripped.state == "tripped" && tripped.trip_reason == "overlap") {
    const double k = next_stiffness(ladder, tripped.stiffness);
    if (std::isfinite(k)) {
      Decision d{Action::Stiffen, RunStatus::Interrupted,
                 "tripped the overlap guard at k_n = " + detail_number(tripped.stiffness) +
                     ": goes on from the tripped state at k_n = " + detail_number(k)};
      d.stiffness = k;
      d.from_segment = segment_only;
      return d;
    }
  }
  switch (now) {
  case RunStatus::Done:
    return {Action::Skip, now, "finished"};
  case RunStatus::Pending:
    return {Action::Fresh, now, record ? "killed before its first write" : "not started"};
  case RunStatus::Interrupted:
    return {Action::Resume, now, "resumed from its checkpoint"};
  case RunStatus::Failed:
  case RunStatus::Running:
    break;
  }
  if (!retry_failed) return {Action::Skip, now, "failed (rerun with --retry-failed)"};
  if (!file.exists) return {Action::Fresh, now, "failed before writing; retried"};
  // A checkpointed run that was killed (OOM, a node lost) resumes; one that tripped, or whose
  // child refused its input, starts again.
  if (file.readable && file.state == "running" && record && record->exit_code > 128)
    return {Action::Resume, now, "failed (killed); retried from its checkpoint"};
  return {Action::Overwrite, now, "failed; retried from scratch"};
}

RunStatus outcome_status(int exit_code, const RunFileState& after) {
  if (after.readable && (after.state == "finished" || after.state == "steady"))
    return RunStatus::Done;
  const bool stopped = exit_code == 128 + SIGINT || exit_code == 128 + SIGTERM;
  if (stopped) return RunStatus::Interrupted;
  if (exit_code == 0 && after.readable && after.state == "running")
    return RunStatus::Interrupted; // --stop-after
  return RunStatus::Failed;
}

bool lock_held(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd); // releases the shared lock, if taken
  return held;
}

} // namespace chute::sweep
