// Checkpoint/restart: a run stopped and resumed equals one that never stopped, bit for bit
// (serial), and the run modes schedule their averaging windows as documented.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "chute/common/error.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/dem/run_session.hpp"
#include "chute/runfile/summary.hpp"
#include "test_run_support.hpp"

using namespace chute;
namespace fs = std::filesystem;
namespace h5 = chute::dem::h5;

namespace {

std::vector<std::string> resume_scene() {
  // A denser channel (H = 2, 138 grains) so contacts, history and list rebuilds all matter.
  auto s = test::tiny_channel(1.5);
  s.push_back("geometry.holdup=2");
  s.push_back("run.checkpoint_interval=0.3");
  s.push_back("output.snapshot_interval=0.25");
  s.push_back("output.series_interval=0.1");
  s.push_back("run.average_window=0.5");
  return s;
}

} // namespace

TEST_CASE("resumed run equals the uninterrupted run bit for bit (serial)", "[dem][run][resume]") {
  const fs::path dir = test::scratch("resume");
  const fs::path a = dir / "a.h5", b = dir / "b.h5";
  const auto ra = dem::run_scene(test::run_options(a, resume_scene()), test::quiet_control());
  REQUIRE(ra.state == "finished");
  REQUIRE(ra.interrupted_by == 0);

  dem::RunControl stop = test::quiet_control();
  stop.stop_after_time = 0.7; // mid-run, between checkpoints, inside no output step in particular
  const auto rb = dem::run_scene(test::run_options(b, resume_scene()), stop);
  REQUIRE(rb.interrupted_by == -1);
  REQUIRE(rb.state == "running");
  CHECK(rb.time < ra.time);
  CHECK(runfile::read_run_summary(b.string()).state == "running");

  dem::RunOptions res;
  res.resume = b.string();
  res.quiet = true;
  const auto rc = dem::run_scene(res, test::quiet_control());
  REQUIRE(rc.state == "finished");
  CHECK(rc.step == ra.step);

  for (const char* name :
       {"checkpoint/x", "checkpoint/v", "checkpoint/w", "checkpoint/f", "checkpoint/t",
        "checkpoint/list/history", "checkpoint/wall_list_0/spring", "checkpoint/wall_list_1/spring",
        "particles/all/position/value", "particles/all/velocity/value", "particles/all/omega/value",
        "particles/all/position/time", "observables/V_L/value", "observables/kinetic_energy/value",
        "observables/force_base/value", "observables/force_wall_low/value",
        "checkpoint/driver/vl_samples"}) {
    INFO(name);
    CHECK(test::bitwise_equal(test::dataset<double>(a, name), test::dataset<double>(b, name)));
  }
  CHECK(test::dataset<std::int32_t>(a, "checkpoint/img_x") ==
        test::dataset<std::int32_t>(b, "checkpoint/img_x"));
  CHECK(test::dataset<std::uint32_t>(a, "checkpoint/list/j") ==
        test::dataset<std::uint32_t>(b, "checkpoint/list/j"));
  const auto sa = runfile::read_run_summary(a.string()), sb = runfile::read_run_summary(b.string());
  CHECK(sa.value("V_L") == sb.value("V_L"));
  CHECK(sa.stderr_of("V_L") == sb.stderr_of("V_L"));
  CHECK(sa.duration == sb.duration);
  // The snapshots: every 0.25 plus the final one, each exactly once.
  CHECK(test::dataset<double>(a, "particles/all/position/time").size() == 7);
}

TEST_CASE("resume refuses a finished run, a scene override and a foreign file",
          "[dem][run][resume]") {
  const fs::path dir = test::scratch("resume_refuse");
  const fs::path a = dir / "a.h5";
  dem::run_scene(test::run_options(a, test::tiny_channel(0.2)), test::quiet_control());
  dem::RunOptions res;
  res.resume = a.string();
  res.quiet = true;
  CHECK_THROWS_AS(dem::run_scene(res, test::quiet_control()), InputError); // finished
  res.overrides = {"run.duration=5"};
  CHECK_THROWS_AS(dem::run_scene(res, test::quiet_control()), InputError);
  res.overrides.clear();
  { std::ofstream(dir / "junk.h5") << "not hdf5"; }
  res.resume = (dir / "junk.h5").string();
  CHECK_THROWS_AS(dem::run_scene(res, test::quiet_control()), InputError);
  // An existing output is not overwritten without --overwrite.
  CHECK_THROWS_AS(
      dem::run_scene(test::run_options(a, test::tiny_channel(0.2)), test::quiet_control()),
      InputError);
  dem::RunControl ow = test::quiet_control();
  ow.overwrite = true;
  CHECK(dem::run_scene(test::run_options(a, test::tiny_channel(0.2)), ow).state == "finished");
}

TEST_CASE("until_steady: a settling pile is steady, then averaged over run.average_window",
          "[dem][run][steady]") {
  const fs::path dir = test::scratch("until_steady");
  const auto sets = test::settling_pile();
  const auto r = dem::run_scene(test::run_options(dir / "s.h5", sets), test::quiet_control());
  REQUIRE(r.state == "steady");
  CHECK(r.steady);
  CHECK(r.steady_since >= 1.0);
  CHECK(r.steady_since < 29.5);
  CHECK_THAT(r.time, Catch::Matchers::WithinAbs(r.steady_since + 0.5, 1e-3));
  const auto s = runfile::read_run_summary((dir / "s.h5").string());
  CHECK(s.steady);
  CHECK(s.state == "steady");
  CHECK(s.steady_since == r.steady_since);
  CHECK(std::abs(s.value("V_L")) < 0.01); // a pile at rest
}

TEST_CASE("until_steady: not steady by the cap is averaged anyway and marked not steady",
          "[dem][run][steady]") {
  const fs::path dir = test::scratch("not_steady");
  auto sets = test::tiny_channel(1);
  for (const char* s : {"run.mode=\"until_steady\"", "run.steady_window=100",
                        "run.average_window=0.4", "run.max_duration=1.0"})
    sets.push_back(s);
  const auto r = dem::run_scene(test::run_options(dir / "n.h5", sets), test::quiet_control());
  CHECK(r.state == "finished");
  CHECK_FALSE(r.steady);
  const auto s = runfile::read_run_summary((dir / "n.h5").string());
  CHECK_FALSE(s.steady);
  CHECK(s.regime == "not steady");
  CHECK(std::isnan(s.steady_since));
  CHECK_THAT(s.duration, Catch::Matchers::WithinAbs(1.0, 1e-3));
  h5::Quiet q;
  auto f = h5::open_file((dir / "n.h5").string(), false);
  auto g = h5::open_group(f.id(), "run");
  double a0 = 0;
  long long fb = 0, samples = 0;
  h5::read_attr(g.id(), "average_start", a0);
  h5::read_attr(g.id(), "fallback_average", fb);
  h5::read_attr(g.id(), "average_samples", samples);
  CHECK_THAT(a0, Catch::Matchers::WithinAbs(0.6, 1e-3));
  CHECK(fb == 1);
  CHECK(samples == 8); // every output.sample_interval = 0.05 over 0.4
}

TEST_CASE("until_steady: a run not steady by the cap records its final acceleration",
          "[dem][run][steady]") {
  // Frictionless grains, base and walls: no force has an x component but gravity's, so V_L
  // grows at exactly g sin(theta) whatever the grains do (contacts only exchange momentum).
  const fs::path dir = test::scratch("final_acceleration");
  auto sets = test::tiny_channel(1);
  for (const char* s : {"run.mode=\"until_steady\"", "run.steady_window=100",
                        "run.average_window=0.4", "run.max_duration=1.0", "grain.friction=0",
                        "wall.friction=0", "geometry.angle_deg=27", "output.series_interval=0.05"})
    sets.push_back(s);
  dem::run_scene(test::run_options(dir / "a.h5", sets), test::quiet_control());
  const auto s = runfile::read_run_summary((dir / "a.h5").string());
  CHECK(s.regime == "not steady");
  REQUIRE(s.has("final_acceleration"));
  CHECK_THAT(s.value("final_acceleration"),
             Catch::Matchers::WithinRel(std::sin(27.0 * M_PI / 180.0), 1e-9));
  CHECK(s.stderr_of("final_acceleration") < 1e-9);
}

TEST_CASE("until_steady: a steady state whose average drifts is refused, and the run goes on",
          "[dem][run][steady]") {
  const fs::path dir = test::scratch("refused_steady");
  auto sets = test::settling_pile();
  sets.push_back("run.average_window=1.0"); // 20 series samples: the check needs 16
  const auto first = dem::run_scene(test::run_options(dir / "a.h5", sets), test::quiet_control());
  REQUIRE(first.state == "steady");
  // The same run, pushed down the base from just after the latch on: V_L ramps through the
  // averaging window, so its average is no steady one.
  const double from = first.steady_since + 0.01;
  dem::RunControl push = test::quiet_control();
  push.after_step = [from](dem::Simulation& sim, std::uint64_t) {
    if (sim.time() < from) return;
    for (auto& v : sim.particles_mut().v) v.x += 2.0 * sim.dt();
  };
  const auto r = dem::run_scene(test::run_options(dir / "b.h5", sets), push);
  CHECK(r.state == "finished");
  CHECK_FALSE(r.steady);
  const auto s = runfile::read_run_summary((dir / "b.h5").string());
  CHECK(s.regime == "not steady");
  const auto refused = test::dataset<double>(dir / "b.h5", "checkpoint/driver/rejected_steady");
  REQUIRE_FALSE(refused.empty());
  CHECK(refused.front() == first.steady_since);
}
