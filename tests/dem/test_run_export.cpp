// `chute dem export` (the committed form of a run) and the run limits a resume may change.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "chute/common/error.hpp"
#include "chute/dem/io/export.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/dem/run_session.hpp"
#include "chute/runfile/summary.hpp"
#include "test_run_support.hpp"

using namespace chute;
namespace fs = std::filesystem;
namespace h5 = chute::dem::h5;

namespace {

std::vector<std::string> export_scene() {
  auto s = test::tiny_channel(0.6);
  s.push_back("geometry.holdup=2");
  s.push_back("run.average_window=0.3");
  s.push_back("output.snapshot_interval=0.2");
  return s;
}

} // namespace

TEST_CASE("an export keeps every measurement bit for bit and drops the checkpoint",
          "[dem][run][export]") {
  const fs::path dir = test::scratch("export");
  const fs::path run = dir / "run.h5", out = dir / "summary.h5";
  REQUIRE(dem::run_scene(test::run_options(run, export_scene()), test::quiet_control()).state ==
          "finished");
  dem::io::export_run(run.string(), out.string(), {});

  const auto a = runfile::read_run_summary(run.string());
  const auto b = runfile::read_run_summary(out.string());
  CHECK(b.state == a.state);
  CHECK(b.duration == a.duration);
  REQUIRE(b.scalars.size() == a.scalars.size());
  for (const auto& [k, v] : a.scalars) {
    INFO(k);
    CHECK(std::memcmp(&b.scalars.at(k).value, &v.value, sizeof(double)) == 0);
  }
  for (const auto& [k, v] : a.profiles) CHECK(test::bitwise_equal(b.profiles.at(k), v));
  for (const char* name :
       {"fields/phi", "fields/vx", "fields/T", "fields/vorticity", "observables/V_L/value"})
    CHECK(test::bitwise_equal(test::dataset<double>(out, name), test::dataset<double>(run, name)));
  {
    h5::Quiet q;
    auto f = h5::open_file(out.string(), false);
    CHECK_FALSE(h5::exists(f.id(), "checkpoint"));
    CHECK_FALSE(h5::exists(f.id(), "particles"));
    CHECK(h5::exists(f.id(), "scene/toml"));
    std::string from;
    auto pv = h5::open_group(f.id(), "provenance");
    REQUIRE(h5::read_attr(pv.id(), "exported_from", from));
    CHECK(fs::path(from).filename() == "run.h5");
  }
  CHECK(fs::file_size(out) < fs::file_size(run) / 2);

  // An existing output is kept unless asked; a copy onto itself is refused.
  CHECK_THROWS_AS(dem::io::export_run(run.string(), out.string(), {}), InputError);
  dem::io::ExportOptions over;
  over.overwrite = true;
  CHECK_THROWS_AS(dem::io::export_run(run.string(), run.string(), over), InputError);
  over.deflate_level = 12;
  CHECK_THROWS_WITH(dem::io::export_run(run.string(), out.string(), over),
                    Catch::Contains("[0, 9]"));
}

TEST_CASE("an interrupted run cannot be exported (its checkpoint is what a resume needs)",
          "[dem][run][export]") {
  const fs::path dir = test::scratch("export_running");
  const fs::path run = dir / "run.h5";
  dem::RunControl stop = test::quiet_control();
  stop.stop_after_time = 0.2;
  REQUIRE(dem::run_scene(test::run_options(run, export_scene()), stop).state == "running");
  CHECK_THROWS_WITH(dem::io::export_run(run.string(), (dir / "x.h5").string(), {}),
                    Catch::Contains("still running"));
  CHECK_FALSE(fs::exists(dir / "x.h5"));
}

TEST_CASE("a resume may move the cap of an until_steady run, and nothing else",
          "[dem][run][resume]") {
  const fs::path dir = test::scratch("resume_cap");
  const fs::path run = dir / "run.h5";
  auto sets = test::tiny_channel(1.0);
  sets.push_back("run.mode=\"until_steady\"");
  sets.push_back("run.max_duration=5");
  sets.push_back("run.steady_window=100"); // never steady within the test
  sets.push_back("run.average_window=0.3");
  dem::RunControl stop = test::quiet_control();
  stop.stop_after_time = 0.5;
  REQUIRE(dem::run_scene(test::run_options(run, sets), stop).state == "running");

  dem::RunOptions res;
  res.resume = run.string();
  res.quiet = true;
  res.overrides = {"grain.friction=0.1"};
  CHECK_THROWS_WITH(dem::run_scene(res, test::quiet_control()),
                    Catch::Contains("cannot change on a resume") &&
                        Catch::Contains("run.max_duration"));
  res.overrides = {"run.max_duration=abc"};
  CHECK_THROWS_AS(dem::run_scene(res, test::quiet_control()), InputError);

  // The new cap (0.6) lies inside the last averaging window: the fallback average still gets
  // a full window, from the resume point. Also for a cap already passed (0.3, on a copy).
  const fs::path passed = dir / "passed.h5";
  fs::copy_file(run, passed);
  {
    dem::RunOptions now = res;
    now.resume = passed.string();
    now.overrides = {"run.max_duration=0.3"};
    const auto r = dem::run_scene(now, test::quiet_control());
    CHECK(r.state == "finished");
    CHECK(r.time == Approx(0.5 + 0.3).margin(2e-3));
    CHECK(std::isfinite(runfile::read_run_summary(passed.string()).value("V_L")));
  }
  res.overrides = {"run.max_duration=0.6"};
  const auto r = dem::run_scene(res, test::quiet_control());
  CHECK(r.state == "finished");
  CHECK(r.time == Approx(0.5 + 0.3).margin(2e-3));
  const auto s = runfile::read_run_summary(run.string());
  CHECK_FALSE(s.steady);
  CHECK(s.regime == "not steady");
  {
    h5::Quiet q;
    auto f = h5::open_file(run.string(), false);
    auto g = h5::open_group(f.id(), "scene");
    CHECK_THAT(h5::read_text(g.id(), "toml"), Catch::Contains("max_duration = 0.59999"));
  }
}
