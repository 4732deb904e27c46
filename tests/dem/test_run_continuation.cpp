// Continuations (initial.run_file): a run started from another run's checkpoint under the same
// scene takes the very steps the source would have taken next, bit for bit; one at a stiffer
// k_n goes on from a tripped state past the overlaps it inherits; the channel and the grains
// must be the source's; /initial chains the time since rest.
#include <catch2/catch.hpp>
#include <cmath>

#include "chute/common/error.hpp"
#include "chute/dem/io/checkpoint.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/dem/run_continuation.hpp"
#include "chute/dem/run_session.hpp"
#include "chute/runfile/summary.hpp"
#include "test_run_support.hpp"

using namespace chute;
namespace fs = std::filesystem;
namespace h5 = chute::dem::h5;

namespace {

/// H = 2 in the tiny channel (138 grains) on a slope, at an explicit dt so durations are
/// whole numbers of steps: 0.5 + 0.25 = 0.75 exactly (1000 + 500 = 1500 steps).
std::vector<std::string> sloped(double duration) {
  auto s = test::tiny_channel(duration);
  for (const char* k : {"geometry.holdup=2", "geometry.angle_deg=25", "contact.dt=5e-4",
                        "output.diagnostics=[]", "output.series_interval=0.05"})
    s.push_back(k);
  return s;
}

dem::ContinuationSource initial_of(const fs::path& file) {
  h5::Quiet q;
  auto f = h5::open_file(file.string(), false);
  auto c = dem::read_continuation(f.id());
  REQUIRE(c);
  return *c;
}

std::string sessions_of(const fs::path& file) {
  h5::Quiet q;
  auto f = h5::open_file(file.string(), false);
  auto g = h5::open_group(f.id(), "provenance");
  std::string s;
  h5::read_attr(g.id(), "sessions", s);
  return s;
}

} // namespace

TEST_CASE("a continuation under the same scene takes the source's next steps bit for bit",
          "[dem][run][continuation]") {
  const fs::path dir = test::scratch("continuation_same");
  const fs::path whole = dir / "whole.h5", first = dir / "first.h5", second = dir / "second.h5";
  REQUIRE(dem::run_scene(test::run_options(whole, sloped(0.75)), test::quiet_control()).step ==
          1500);
  REQUIRE(dem::run_scene(test::run_options(first, sloped(0.5)), test::quiet_control()).step ==
          1000);
  auto sets = sloped(0.25);
  sets.push_back("initial.run_file=\"" + first.string() + "\"");
  const auto r = dem::run_scene(test::run_options(second, sets), test::quiet_control());
  REQUIRE(r.step == 500);
  for (const char* name : {"checkpoint/x", "checkpoint/v", "checkpoint/w", "checkpoint/f",
                           "checkpoint/t", "checkpoint/list/history",
                           "checkpoint/wall_list_0/spring", "checkpoint/wall_list_2/spring"}) {
    INFO(name);
    CHECK(test::bitwise_equal(test::dataset<double>(whole, name),
                              test::dataset<double>(second, name)));
  }
  // The series go on at the source's next sample: V_L at 0.05 of the continuation is V_L at
  // 0.55 of the whole run.
  const auto vw = test::dataset<double>(whole, "observables/V_L/value");
  const auto vs = test::dataset<double>(second, "observables/V_L/value");
  REQUIRE(vw.size() == 15);
  REQUIRE(vs.size() == 5);
  for (std::size_t i = 0; i < 5; ++i) CHECK(vs[i] == vw[10 + i]);
  const auto c = initial_of(second);
  CHECK(c.path == fs::absolute(first).lexically_normal().string());
  CHECK(c.state == "finished");
  CHECK(c.step == 1000);
  CHECK(c.time == Approx(0.5).epsilon(1e-12));
  CHECK(c.time_offset == Approx(0.5).epsilon(1e-12));
  CHECK(c.trip_reason.empty());
}

TEST_CASE("a tripped run goes on at a stiffer k_n past the overlaps it inherits",
          "[dem][run][continuation]") {
  const fs::path dir = test::scratch("continuation_stiffen");
  const fs::path soft = dir / "soft.h5", stiff = dir / "stiff.h5", third = dir / "third.h5";
  // Impacts at ~0.5 sqrt(gD) overlap by ~1e-3 D at k_n = 2e5: far above a guard of 6e-4 D.
  auto sets = test::tiny_channel(2);
  sets.push_back("limits.max_overlap=6e-4");
  CHECK_THROWS_AS(dem::run_scene(test::run_options(soft, sets), test::quiet_control()), RunError);
  REQUIRE(runfile::read_run_summary(soft.string()).state == "tripped");
  // At 16x the stiffness the overlaps are a quarter (delta ~ v sqrt(m/k_n)): the guard holds, but
  // the tripped state's own overlap is still there at the first steps.
  auto on = test::tiny_channel(0.3);
  on.push_back("limits.max_overlap=6e-4");
  on.push_back("output.series_interval=0.05");
  on.push_back("contact.stiffness=3.2e6");
  on.push_back("initial.run_file=\"" + soft.string() + "\"");
  const auto r = dem::run_scene(test::run_options(stiff, on), test::quiet_control());
  CHECK(r.state == "finished");
  const auto c = initial_of(stiff);
  CHECK(c.state == "tripped");
  CHECK(c.trip_reason == "overlap");
  CHECK(c.stiffness == 2e5);
  CHECK(c.overlap_grace_steps == 100); // two collision times at 50 steps per collision
  CHECK(runfile::read_run_summary(stiff.string()).stiffness == 3.2e6);
  // After the grace every measured overlap is within the guard.
  const auto max_ov = test::dataset<double>(stiff, "observables/max_overlap/value");
  REQUIRE_FALSE(max_ov.empty());
  for (double o : max_ov) CHECK(o <= 6e-4);
  // A chain: the third file's t = 0 is the soft run's trip time plus the second's duration.
  auto more = on;
  more.back() = "initial.run_file=\"" + stiff.string() + "\"";
  dem::run_scene(test::run_options(third, more), test::quiet_control());
  const auto c3 = initial_of(third);
  CHECK(c3.time_offset == Approx(c.time_offset + r.time).epsilon(1e-12));
}

TEST_CASE("a continuation keeps the channel and the grains, and needs a checkpoint",
          "[dem][run][continuation]") {
  const fs::path dir = test::scratch("continuation_refuse");
  const fs::path src = dir / "src.h5";
  dem::run_scene(test::run_options(src, sloped(0.05)), test::quiet_control());
  auto try_with = [&](std::vector<std::string> extra, const std::string& expect) {
    auto sets = sloped(0.05);
    for (auto& e : extra) sets.push_back(e);
    sets.push_back("initial.run_file=\"" + src.string() + "\"");
    static int n = 0;
    const fs::path out = dir / ("out" + std::to_string(n++) + ".h5");
    try {
      dem::run_scene(test::run_options(out, sets), test::quiet_control());
      FAIL("accepted: " << expect);
    } catch (const InputError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(expect) != std::string::npos);
    }
  };
  try_with({"geometry.width=7"}, "a continuation keeps the channel");
  try_with({"geometry.holdup=1"}, "a continuation keeps the grains");
  try_with({"initial.lammps_data=\"x.data\""}, "both name an initial state");
  {
    auto sets = sloped(0.05);
    sets.push_back("initial.run_file=\"" + (dir / "none.h5").string() + "\"");
    CHECK_THROWS_AS(dem::run_scene(test::run_options(dir / "n.h5", sets), test::quiet_control()),
                    InputError);
  }
}

TEST_CASE("a resumed run lists every session's code version", "[dem][run][continuation]") {
  const fs::path dir = test::scratch("sessions");
  const fs::path a = dir / "a.h5";
  dem::RunControl stop = test::quiet_control();
  stop.stop_after_time = 0.2;
  dem::run_scene(test::run_options(a, sloped(0.5)), stop);
  const std::string one = sessions_of(a);
  CHECK(std::count(one.begin(), one.end(), '\n') == 1);
  dem::RunOptions res;
  res.resume = a.string();
  res.quiet = true;
  REQUIRE(dem::run_scene(res, test::quiet_control()).state == "finished");
  const std::string s = sessions_of(a);
  CHECK(std::count(s.begin(), s.end(), '\n') == 2);
}

TEST_CASE("a continuation at another skin rebuilds the list and keeps the springs",
          "[dem][run][continuation]") {
  const fs::path dir = test::scratch("continuation_skin");
  const fs::path first = dir / "first.h5", same = dir / "same.h5", wide = dir / "wide.h5";
  dem::run_scene(test::run_options(first, sloped(0.5)), test::quiet_control());
  auto sets = sloped(0.05);
  sets.push_back("initial.run_file=\"" + first.string() + "\"");
  dem::run_scene(test::run_options(same, sets), test::quiet_control());
  sets.push_back("contact.skin=0.35");
  dem::run_scene(test::run_options(wide, sets), test::quiet_control());
  // The same contacts with the same springs: the trajectories differ only by the order of
  // summation (another list), far below the physics, over 100 steps.
  const auto xs = test::dataset<double>(same, "checkpoint/x");
  const auto xw = test::dataset<double>(wide, "checkpoint/x");
  REQUIRE(xs.size() == xw.size());
  double worst = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) worst = std::max(worst, std::abs(xs[i] - xw[i]));
  CHECK(worst < 1e-9);
  // Lost springs would show: a sticking contact restarting from zero moves its grains by far
  // more than 1e-9 D in 100 steps. The list was rebuilt for the new skin.
  h5::Quiet q;
  auto f = h5::open_file(wide.string(), false);
  auto lg = h5::open_group(f.id(), "checkpoint/list");
  double skin = 0;
  h5::read_attr(lg.id(), "skin", skin);
  CHECK(skin == 0.35);
  // Before its first step such a state has no build positions; a checkpoint of it reads back
  // so (a run killed right after its first write resumes and rebuilds).
  dem::Scene sc = dem::parse_scene(dem::default_scene_text(), "<test>", sets);
  dem::ContinuationSource src;
  const dem::EngineState st = dem::load_continuation(sc, 1e-3, src);
  CHECK(st.list.x_at_rebuild.empty());
  {
    auto out = h5::create_file((dir / "stale.h5").string());
    auto g = h5::create_group(out.id(), "checkpoint");
    dem::io::save_engine_state(g.id(), st);
  }
  auto in = h5::open_file((dir / "stale.h5").string(), false);
  auto g = h5::open_group(in.id(), "checkpoint");
  const dem::EngineState back = dem::io::load_engine_state(g.id());
  CHECK(back.list.x_at_rebuild.empty());
  CHECK(back.list.entries.size() == st.list.entries.size());
}
