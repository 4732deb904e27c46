// The restart decision, run records, locks and `sweep status` on a synthetic sweep directory.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <fstream>

#include "chute/common/error.hpp"
#include "chute/sweep/state.hpp"
#include "chute/sweep/sweep.hpp"
#include "sweep_test_support.hpp"

using namespace chute;
using Catch::Matchers::Contains;
using sweep::Action;
using sweep::RunStatus;

namespace {
sweep::RunFileState file(const std::string& state) {
  sweep::RunFileState f;
  f.exists = true;
  f.readable = !state.empty();
  f.state = state;
  return f;
}
sweep::RunRecord record(RunStatus s, int exit_code) {
  sweep::RunRecord r;
  r.status = s;
  r.exit_code = exit_code;
  return r;
}
} // namespace

TEST_CASE("state: what a restarted sweep does with each run", "[sweep][state]") {
  const sweep::RunFileState none;
  struct Case {
    sweep::RunFileState f;
    std::optional<sweep::RunRecord> rec;
    bool retry;
    Action action;
    RunStatus status;
  };
  const std::vector<Case> cases = {
      {none, std::nullopt, false, Action::Fresh, RunStatus::Pending},
      {none, record(RunStatus::Running, -1), false, Action::Fresh, RunStatus::Pending},
      {none, record(RunStatus::Failed, 2), false, Action::Skip, RunStatus::Failed},
      {none, record(RunStatus::Failed, 2), true, Action::Fresh, RunStatus::Failed},
      {file("finished"), std::nullopt, false, Action::Skip, RunStatus::Done},
      {file("steady"), record(RunStatus::Done, 0), true, Action::Skip, RunStatus::Done},
      {file("running"), std::nullopt, false, Action::Resume, RunStatus::Interrupted},
      {file("running"), record(RunStatus::Running, -1), false, Action::Resume,
       RunStatus::Interrupted}, // the sweep was killed
      {file("running"), record(RunStatus::Interrupted, 143), false, Action::Resume,
       RunStatus::Interrupted},
      {file("running"), record(RunStatus::Failed, 137), false, Action::Skip, RunStatus::Failed},
      {file("running"), record(RunStatus::Failed, 137), true, Action::Resume, RunStatus::Failed},
      {file("running"), record(RunStatus::Failed, 2), true, Action::Overwrite, RunStatus::Failed},
      {file("tripped"), record(RunStatus::Failed, 1), false, Action::Skip, RunStatus::Failed},
      {file("tripped"), std::nullopt, true, Action::Overwrite, RunStatus::Failed},
      {file(""), std::nullopt, false, Action::Skip, RunStatus::Failed}, // unreadable
      {file(""), std::nullopt, true, Action::Overwrite, RunStatus::Failed},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    INFO("case " << i);
    const auto d = sweep::decide(cases[i].f, cases[i].rec, cases[i].retry);
    CHECK(d.action == cases[i].action);
    CHECK(d.status == cases[i].status);
  }
  // A run whose scene changed (--force) starts from scratch whatever its state.
  CHECK(sweep::decide(file("finished"), std::nullopt, false, true).action == Action::Overwrite);
  CHECK(sweep::decide(none, std::nullopt, false, true).action == Action::Fresh);
}

TEST_CASE("state: a [stiffen] ladder takes on a run that tripped the overlap guard",
          "[sweep][state]") {
  const std::vector<double> ladder = {2e4, 5e4, 1e5};
  auto tripped = [](const std::string& reason, double k) {
    sweep::RunFileState f = file("tripped");
    f.trip_reason = reason;
    f.stiffness = k;
    return f;
  };
  const sweep::RunFileState none;
  const auto failed = record(RunStatus::Failed, 1);
  auto d = sweep::decide(tripped("overlap", 2e4), failed, false, false, ladder);
  CHECK(d.action == Action::Stiffen);
  CHECK(d.stiffness == 5e4);
  CHECK_FALSE(d.from_segment);
  CHECK_THAT(d.reason, Contains("k_n = 50000"));
  // Between two rungs: the next one above.
  CHECK(sweep::decide(tripped("overlap", 6e4), failed, false, false, ladder).stiffness == 1e5);
  // At the top, another tripwire, or no ladder: failed as before.
  CHECK(sweep::decide(tripped("overlap", 1e5), failed, false, false, ladder).action ==
        Action::Skip);
  CHECK(sweep::decide(tripped("speed", 2e4), failed, false, false, ladder).action == Action::Skip);
  CHECK(sweep::decide(tripped("overlap", 2e4), failed, false).action == Action::Skip);
  // No run file, but a tripped last segment: go on from the segment.
  d = sweep::decide(none, failed, false, false, ladder, tripped("overlap", 5e4));
  CHECK(d.action == Action::Stiffen);
  CHECK(d.stiffness == 1e5);
  CHECK(d.from_segment);
  // A continuation that is running resumes; a finished one is done.
  CHECK(sweep::decide(file("running"), std::nullopt, false, false, ladder, tripped("overlap", 2e4))
            .action == Action::Resume);
  CHECK(sweep::decide(file("steady"), std::nullopt, false, false, ladder, tripped("overlap", 2e4))
            .action == Action::Skip);
  CHECK(std::isnan(sweep::next_stiffness(ladder, 1e5)));
}

TEST_CASE("state: the status of a run after its child ended", "[sweep][state]") {
  CHECK(sweep::outcome_status(0, file("finished")) == RunStatus::Done);
  CHECK(sweep::outcome_status(0, file("steady")) == RunStatus::Done);
  CHECK(sweep::outcome_status(143, file("running")) == RunStatus::Interrupted);
  CHECK(sweep::outcome_status(130, file("running")) == RunStatus::Interrupted);
  CHECK(sweep::outcome_status(0, file("running")) == RunStatus::Interrupted); // --stop-after
  CHECK(sweep::outcome_status(1, file("tripped")) == RunStatus::Failed);
  CHECK(sweep::outcome_status(2, sweep::RunFileState{}) == RunStatus::Failed);
  CHECK(sweep::outcome_status(137, file("running")) == RunStatus::Failed);
  CHECK(sweep::outcome_status(139, file("running")) == RunStatus::Failed);
  CHECK(sweep::current_status(file("running"), std::nullopt, true) == RunStatus::Running);
}

TEST_CASE("state: run records round trip, and locks are seen", "[sweep][state]") {
  const auto dir = test::sweep_scratch("state_record");
  sweep::RunRecord r;
  r.status = RunStatus::Failed;
  r.rank = 3;
  r.host = "node7";
  r.started = "2026-01-01T00:00:00Z";
  r.wall_seconds = 12.5;
  r.exit_code = 137;
  r.attempts = 2;
  r.message = "exit 137: \"killed\"\nby OOM";
  sweep::write_record(dir / "a.state", r);
  const auto back = sweep::read_record(dir / "a.state");
  REQUIRE(back);
  CHECK(back->status == RunStatus::Failed);
  CHECK(back->rank == 3);
  CHECK(back->host == "node7");
  CHECK(back->wall_seconds == 12.5);
  CHECK(back->exit_code == 137);
  CHECK(back->attempts == 2);
  CHECK(back->message == r.message);
  CHECK_FALSE(sweep::read_record(dir / "missing.state"));

  CHECK_FALSE(sweep::lock_held(dir / "x.lock")); // absent
  const int fd = ::open((dir / "x.lock").c_str(), O_RDWR | O_CREAT, 0644);
  REQUIRE(fd >= 0);
  CHECK_FALSE(sweep::lock_held(dir / "x.lock"));
  REQUIRE(::flock(fd, LOCK_EX) == 0);
  CHECK(sweep::lock_held(dir / "x.lock"));
  ::close(fd);
  CHECK_FALSE(sweep::lock_held(dir / "x.lock"));
}

TEST_CASE("state: sweep status of a synthetic sweep directory", "[sweep][state][status]") {
  const auto dir = test::sweep_scratch("status") / "g.sweep";
  std::filesystem::create_directories(dir / "runs");
  std::ofstream(dir / "grid.toml") << "base = \"elsewhere.toml\"\n[vary]\n"
                                   << "\"geometry.holdup\" = [4, 6]\n"
                                   << "\"geometry.angle_deg\" = [20, 30]\n";
  const sweep::SweepPaths p{dir};
  // r0000 done, r0001 interrupted, r0002 failed (tripped), r0003 pending.
  runfile::write_run_summary_file(p.run_file("r0000_holdup-4_angle_deg-20").string(),
                                  test::synthetic_summary(4, 20));
  runfile::write_run_summary_file(p.run_file("r0001_holdup-4_angle_deg-30").string(),
                                  test::synthetic_summary(4, 30, "running"));
  runfile::write_run_summary_file(p.run_file("r0002_holdup-6_angle_deg-20").string(),
                                  test::synthetic_summary(6, 20, "tripped"));
  sweep::RunRecord rec;
  rec.status = RunStatus::Failed;
  rec.rank = 1;
  rec.exit_code = 1;
  rec.message = "exit 1: tripwire";
  sweep::write_record(p.record("r0002_holdup-6_angle_deg-20"), rec);

  const sweep::SweepView v = sweep::inspect_sweep(dir);
  REQUIRE(v.runs.size() == 4);
  CHECK(v.runs[0].status == RunStatus::Done);
  CHECK(v.runs[1].status == RunStatus::Interrupted);
  CHECK(v.runs[2].status == RunStatus::Failed);
  CHECK(v.runs[3].status == RunStatus::Pending);
  const std::string text = sweep::status_text(v);
  CHECK_THAT(text, Contains("4 runs: 1 done, 0 running, 1 failed, 1 interrupted, 1 pending"));
  CHECK_THAT(text, Contains("exit 1: tripwire"));
  const std::string json = sweep::status_json(v);
  CHECK_THAT(json, Contains("\"geometry.holdup\": 4"));
  CHECK_THAT(json, Contains("\"V_L\": 60"));
  CHECK_THAT(json, Contains("\"status\": \"pending\""));

  // The index of the sweep: every run, with its varied values.
  CHECK(sweep::write_index_for({dir.string()}, "") == 4);
  std::ifstream in(dir / "index.csv");
  std::string header;
  std::getline(in, header);
  CHECK(header.rfind("run,file,status,geometry.holdup,geometry.angle_deg,state,steady,", 0) == 0);

  CHECK_THROWS_AS(sweep::inspect_sweep(dir / "runs"), InputError);
}
