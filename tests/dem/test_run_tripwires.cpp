// Every tripwire trips: a tripped run writes a checkpoint listing the offending grains, marks
// the file "tripped" and fails (RunError in process, exit 1 from the binary).
#include <catch2/catch.hpp>
#include <cmath>

#include "chute/common/error.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/dem/run_session.hpp"
#include "chute/runfile/summary.hpp"
#include "test_run_support.hpp"

using namespace chute;
namespace fs = std::filesystem;
using chute::test::operator+;
namespace h5 = chute::dem::h5;

namespace {

struct TripInfo {
  std::string reason, message;
  std::vector<std::int64_t> ids;
  long long checkpoint_step = -1;
};

TripInfo read_trip(const fs::path& file) {
  h5::Quiet q;
  auto f = h5::open_file(file.string(), false);
  auto g = h5::open_group(f.id(), "tripwire");
  TripInfo t;
  h5::read_attr(g.id(), "reason", t.reason);
  h5::read_attr(g.id(), "message", t.message);
  t.ids = h5::read<std::int64_t>(g.id(), "id");
  auto c = h5::open_group(f.id(), "checkpoint");
  h5::read_attr(c.id(), "step", t.checkpoint_step);
  return t;
}

// Runs in process with a hook that damages grain 7 at step 64 (a tripwire check step).
TripInfo trip_with(const fs::path& out, std::function<void(dem::Particles&)> damage,
                   std::int64_t* id) {
  dem::RunOptions o;
  o.output = out.string();
  o.overrides = test::tiny_channel(1);
  o.quiet = true;
  dem::RunControl c;
  c.after_step = [&](dem::Simulation& sim, std::uint64_t step) {
    if (step == 64) {
      damage(sim.particles_mut());
      *id = sim.particles().id[7];
    }
  };
  REQUIRE_THROWS_AS(dem::run_scene(o, c), RunError);
  CHECK(runfile::read_run_summary(out.string()).state == "tripped");
  return read_trip(out);
}

} // namespace

TEST_CASE("tripwire: a NaN velocity", "[dem][run][tripwire]") {
  const fs::path dir = test::scratch("trip_nan");
  std::int64_t id = -1;
  const auto t = trip_with(
      dir / "nan.h5", [](dem::Particles& p) { p.v[7].x = std::nan(""); }, &id);
  CHECK(t.reason == "nan");
  CHECK(t.checkpoint_step == 64);
  REQUIRE(t.ids.size() == 1);
  CHECK(t.ids[0] == id);
}

TEST_CASE("tripwire: a grain behind a side wall and behind the base", "[dem][run][tripwire]") {
  const fs::path dir = test::scratch("trip_wall");
  std::int64_t id = -1;
  auto t = trip_with(
      dir / "wall.h5", [](dem::Particles& p) { p.x[7].y = -0.3; }, &id);
  CHECK(t.reason == "behind_wall");
  REQUIRE(t.ids.size() == 1);
  CHECK(t.ids[0] == id);
  t = trip_with(
      dir / "wall_high.h5", [](dem::Particles& p) { p.x[7].y = 6.2; }, &id);
  CHECK(t.reason == "behind_wall");
  t = trip_with(
      dir / "base.h5", [](dem::Particles& p) { p.x[7].z = -0.1; }, &id);
  CHECK(t.reason == "behind_wall");
  CHECK(t.message.find("behind the base") != std::string::npos);
}

TEST_CASE("tripwire: overlap and speed limits stop the binary with exit 1 and a checkpoint",
          "[dem][run][tripwire]") {
  const fs::path dir = test::scratch("trip_cli");
  {
    // Impacts at ~0.5 sqrt(gD) overlap by ~1e-3 D (v / omega_0): far above 1e-4.
    std::string log;
    const fs::path out = dir / "overlap.h5";
    const int rc =
        test::run_cli(test::with_sets({"dem", "run", "-o", out.string(), "--quiet"},
                                      test::tiny_channel(2) +
                                          std::vector<std::string>{"limits.max_overlap=1e-4"}),
                      dir, &log);
    INFO(log);
    CHECK(rc == 1);
    CHECK(log.find("tripwire (overlap)") != std::string::npos);
    CHECK(runfile::read_run_summary(out.string()).state == "tripped");
    const auto t = read_trip(out);
    CHECK(t.reason == "overlap");
    CHECK_FALSE(t.ids.empty());
    CHECK(t.checkpoint_step > 0);
  }
  {
    // Grains accelerate down a 60 degree slope; 1.5 sqrt(gD) is passed within ~2 time units.
    std::string log;
    const fs::path out = dir / "speed.h5";
    const int rc = test::run_cli(
        test::with_sets({"dem", "run", "-o", out.string(), "--quiet"},
                        test::tiny_channel(5) + std::vector<std::string>{"geometry.angle_deg=60",
                                                                         "initial.speed=0.1",
                                                                         "limits.max_speed=1.5"}),
        dir, &log);
    INFO(log);
    CHECK(rc == 1);
    CHECK(log.find("tripwire (speed)") != std::string::npos);
    const auto t = read_trip(out);
    CHECK(t.reason == "speed");
    CHECK(t.checkpoint_step > 0);
    // The tripped file is not resumable: the user must fix the scene.
    CHECK(test::run_cli({"dem", "run", "--resume", out.string(), "--quiet"}, dir) == 2);
  }
}
