// The real binary killed at random moments: SIGKILL leaves a readable run file that resumes;
// SIGTERM writes a checkpoint and exits 143.
#include <catch2/catch.hpp>

#include <random>

#include "chute/runfile/summary.hpp"
#include "test_run_support.hpp"

using namespace chute;
namespace fs = std::filesystem;
using chute::test::operator+;

namespace {
std::vector<std::string> long_run(const fs::path& out) {
  // ~10 time units of a 69-grain channel (a few seconds), a checkpoint every 0.25.
  return test::with_sets(
      {"dem", "run", "-o", out.string(), "--progress-interval", "0.2"},
      test::tiny_channel(10) +
          std::vector<std::string>{"run.checkpoint_interval=0.25", "output.snapshot_interval=0.5"});
}
} // namespace

TEST_CASE("SIGKILL at any moment leaves a readable, resumable run file", "[dem][run][signals]") {
  const fs::path dir = test::scratch("sigkill");
  const fs::path out = dir / "k.h5";
  std::mt19937 rng(42);
  long long last = -1;
  for (int round = 0; round < 3; ++round) {
    std::vector<std::string> args =
        round == 0 ? long_run(out)
                   : std::vector<std::string>{
                         "dem", "run", "--resume", out.string(), "--progress-interval", "0.2"};
    const pid_t pid = test::spawn(args, dir / ("run" + std::to_string(round) + ".log"));
    const long long seen = test::wait_for_checkpoint(out, last);
    REQUIRE(seen > last); // it has checkpointed (again) at least once
    // Kill at a random moment within a checkpoint period, so some kills land mid-write.
    std::this_thread::sleep_for(
        std::chrono::microseconds(std::uniform_int_distribution<int>(0, 60000)(rng)));
    ::kill(pid, SIGKILL);
    CHECK(test::wait_code(pid) == 128 + SIGKILL);
    std::string info;
    const int rc = test::run_cli({"dem", "info", out.string(), "--json"}, dir, &info);
    INFO(info);
    REQUIRE(rc == 0);
    CHECK(info.find("\"state\": \"running\"") != std::string::npos);
    const auto s = runfile::read_run_summary(out.string());
    CHECK(s.state == "running");
    last = test::checkpoint_step(out);
    CHECK(last >= seen);
  }
  std::string log;
  const int rc = test::run_cli({"dem", "run", "--resume", out.string(), "--quiet"}, dir, &log);
  INFO(log);
  REQUIRE(rc == 0);
  const auto s = runfile::read_run_summary(out.string());
  CHECK(s.state == "finished");
  CHECK_THAT(s.duration, Catch::Matchers::WithinAbs(10.0, 1e-3));
  CHECK_FALSE(fs::exists(dir / "k.h5.tmp"));
  CHECK(fs::exists(dir / "k.xmf"));
}

TEST_CASE("SIGTERM checkpoints and exits 143; the run then resumes to the end",
          "[dem][run][signals]") {
  const fs::path dir = test::scratch("sigterm");
  const fs::path out = dir / "t.h5";
  const pid_t pid = test::spawn(long_run(out), dir / "run.log");
  const long long seen = test::wait_for_checkpoint(out, 0);
  REQUIRE(seen > 0);
  ::kill(pid, SIGTERM);
  CHECK(test::wait_code(pid) == 143);
  const std::string log = test::slurp(dir / "run.log");
  INFO(log);
  CHECK(log.find("interrupted by SIGTERM") != std::string::npos);
  std::string info;
  REQUIRE(test::run_cli({"dem", "info", out.string(), "--json"}, dir, &info) == 0);
  CHECK(info.find("\"interrupted_by\": \"SIGTERM\"") != std::string::npos);
  CHECK(test::checkpoint_step(out) >= seen);
  REQUIRE(test::run_cli({"dem", "run", "--resume", out.string(), "--quiet"}, dir) == 0);
  CHECK(runfile::read_run_summary(out.string()).state == "finished");
}
