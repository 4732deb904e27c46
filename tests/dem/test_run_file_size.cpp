// The run file grows with what the user asked for, not with the run: the fixed part (scene,
// checkpoint, accumulators, fields) has the same shape after a short and a longer run, only the
// series grow, by the rows the schedule names; completed blocks are stored as float32 and a
// resume from them, or from an older binary's float64 blocks, goes on as documented.
#include <catch2/catch.hpp>
#include <hdf5.h>

#include <cmath>
#include <map>

#include "chute/dem/io/h5.hpp"
#include "chute/dem/run_session.hpp"
#include "chute/runfile/summary.hpp"
#include "test_run_support.hpp"

using namespace chute;
namespace fs = std::filesystem;
namespace h5 = chute::dem::h5;

namespace {

struct Shape {
  hsize_t elements = 0;
  std::size_t type_size = 0;
};

herr_t collect(hid_t obj, const char* name, const H5O_info_t* info, void* out) {
  if (info->type != H5O_TYPE_DATASET) return 0;
  hid_t d = H5Dopen2(obj, name, H5P_DEFAULT);
  // Virtual datasets (/xdmf) are views of /particles: they hold no data of their own.
  hid_t plist = H5Dget_create_plist(d);
  const bool virt = H5Pget_layout(plist) == H5D_VIRTUAL;
  H5Pclose(plist);
  if (!virt) {
    hid_t s = H5Dget_space(d), t = H5Dget_type(d);
    (*static_cast<std::map<std::string, Shape>*>(out))[name] = {
        static_cast<hsize_t>(H5Sget_simple_extent_npoints(s)), H5Tget_size(t)};
    H5Sclose(s);
    H5Tclose(t);
  }
  H5Dclose(d);
  return 0;
}

/// Every dataset of a run file: its element count and element size.
std::map<std::string, Shape> shapes(const fs::path& file) {
  std::map<std::string, Shape> out;
  h5::Quiet q;
  auto f = h5::open_file(file.string(), false);
  H5Ovisit(f.id(), H5_INDEX_NAME, H5_ITER_INC, collect, &out);
  return out;
}

bool starts_with(const std::string& s, const char* p) {
  return s.rfind(p, 0) == 0;
}

double parameter_dt(const fs::path& file) {
  h5::Quiet q;
  auto f = h5::open_file(file.string(), false);
  auto g = h5::open_group(f.id(), "parameters");
  double dt = 0;
  REQUIRE(h5::read_attr(g.id(), "dt", dt));
  return dt;
}

/// The scene of the fixture made by the older binary, for runs of this one.
fs::path fixture_dir() {
  return fs::path(CHUTE_SOURCE_DIR) / "tests/dem/data/runfile_26de8f9";
}

std::vector<std::string> sized_scene(double duration) {
  auto s = test::tiny_channel(duration);
  for (const char* k : {"geometry.holdup=2", "output.series_interval=0.1",
                        "output.sample_interval=0.02", "run.average_window=0.42",
                        "output.field_dz=0.25", "output.field_zmax=4"})
    s.push_back(k);
  return s;
}

bool same(double a, double b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}

} // namespace

TEST_CASE("run file: the fixed part does not depend on the duration, the series grow",
          "[dem][run][filesize]") {
  const fs::path dir = test::scratch("filesize");
  const fs::path a = dir / "short.h5", b = dir / "long.h5";
  REQUIRE(dem::run_scene(test::run_options(a, sized_scene(1.0)), test::quiet_control()).state ==
          "finished");
  REQUIRE(dem::run_scene(test::run_options(b, sized_scene(3.0)), test::quiet_control()).state ==
          "finished");
  const auto sa = shapes(a), sb = shapes(b);
  REQUIRE(sa.size() == sb.size());
  // Series rows: one every round(0.1 / dt) steps up to round(duration / dt).
  const double dt = parameter_dt(a);
  auto rows = [dt](double duration) {
    return static_cast<hsize_t>(std::llround(duration / dt) / std::llround(0.1 / dt));
  };
  const hsize_t ra = rows(1.0), rb = rows(3.0);
  REQUIRE(rb > ra);
  std::size_t grown = 0, fixed = 0;
  for (const auto& [name, x] : sa) {
    INFO(name);
    REQUIRE(sb.count(name) == 1);
    const Shape& y = sb.at(name);
    CHECK(x.type_size == y.type_size);
    if (starts_with(name, "observables/")) {
      // step and time one value a row, value one (scalars) or three (wall forces).
      const hsize_t per_row = x.elements / ra;
      CHECK(x.elements == per_row * ra);
      CHECK(y.elements == per_row * rb);
      CHECK((per_row == 1 || per_row == 3));
      ++grown;
    } else if (starts_with(name, "checkpoint/list/") || starts_with(name, "checkpoint/wall_list_")) {
      // The contact lists hold the pairs touching at the end: the state's, not the duration's.
    } else {
      CHECK(x.elements == y.elements);
      ++fixed;
    }
  }
  CHECK(grown >= 3 * 12); // step, time, value of 12 series at least
  CHECK(fixed > 100);
  // 21 samples: 16 blocks of 1, merged into 8 of 2 at the 17th, then 2 more of 2 and one
  // holding the 21st. The completed ten are float32, the open one float64.
  for (const auto* s : {&sa, &sb}) {
    for (int k = 0; k < 10; ++k) {
      INFO("block " << k);
      const std::string name = "checkpoint/diagnostics/block_" + std::to_string(k) + "/vol";
      REQUIRE(s->count(name) == 1);
      CHECK(s->at(name).type_size == 4);
    }
    REQUIRE(s->count("checkpoint/diagnostics/block_10/vol") == 1);
    CHECK(s->at("checkpoint/diagnostics/block_10/vol").type_size == 8);
    CHECK(s->count("checkpoint/diagnostics/block_11/vol") == 0);
    CHECK(s->at("checkpoint/diagnostics/total/vol").type_size == 8);
    CHECK(s->at("fields/phi").type_size == 8);
  }
}

TEST_CASE("run file: a resume from float32 blocks equals the uninterrupted run, error bars too",
          "[dem][run][filesize][resume]") {
  const fs::path dir = test::scratch("filesize_resume");
  const fs::path a = dir / "a.h5", b = dir / "b.h5";
  const fs::path scene = fixture_dir() / "scene.toml";
  REQUIRE(fs::exists(scene));
  dem::RunOptions oa = test::run_options(a, {});
  oa.scene_path = scene.string();
  REQUIRE(dem::run_scene(oa, test::quiet_control()).state == "finished");
  dem::RunOptions ob = test::run_options(b, {});
  ob.scene_path = scene.string();
  dem::RunControl stop = test::quiet_control();
  stop.stop_after_time = 0.8; // 15 samples into the window: 15 completed blocks of 1
  REQUIRE(dem::run_scene(ob, stop).state == "running");
  const auto stopped = shapes(b);
  REQUIRE(stopped.count("checkpoint/diagnostics/block_14/vol") == 1);
  CHECK(stopped.at("checkpoint/diagnostics/block_14/vol").type_size == 4);
  dem::RunOptions res;
  res.resume = b.string();
  res.quiet = true;
  REQUIRE(dem::run_scene(res, test::quiet_control()).state == "finished");

  const auto sa = runfile::read_run_summary(a.string()), sb = runfile::read_run_summary(b.string());
  REQUIRE(sa.scalars.count("max_packing") == 1);
  REQUIRE(std::isfinite(sa.stderr_of("max_packing")));
  for (const auto& [k, v] : sa.scalars) {
    INFO(k);
    REQUIRE(sb.scalars.count(k) == 1);
    CHECK(same(v.value, sb.scalars.at(k).value));
    CHECK(same(v.stderr_, sb.scalars.at(k).stderr_));
  }
  const auto shape = shapes(a);
  for (const auto& [name, s] : shape) {
    if (!starts_with(name, "fields/") && !starts_with(name, "checkpoint/diagnostics/")) continue;
    INFO(name);
    CHECK(test::bitwise_equal(test::dataset<double>(a, name), test::dataset<double>(b, name)));
  }
}

TEST_CASE("run file: a checkpoint of the binary before float32 blocks reads and resumes",
          "[dem][run][filesize][resume]") {
  // stopped.h5: main at 26de8f9 (make.sh), interrupted at t = 0.8 with 15 float64 blocks.
  const fs::path fixture = fixture_dir() / "stopped.h5";
  REQUIRE(fs::exists(fixture));
  const fs::path dir = test::scratch("filesize_old");
  const fs::path old = dir / "stopped.h5", a = dir / "a.h5";
  fs::copy_file(fixture, old);
  fs::permissions(old, fs::perms::owner_write, fs::perm_options::add);
  const auto before = runfile::read_run_summary(old.string());
  CHECK(before.state == "running");
  CHECK(shapes(old).at("checkpoint/diagnostics/block_0/vol").type_size == 8);
  std::string out;
  CHECK(test::run_cli({"dem", "info", old.string()}, dir, &out) == 0);
  CHECK(out.find("running") != std::string::npos);

  dem::RunOptions oa = test::run_options(a, {});
  oa.scene_path = (fixture_dir() / "scene.toml").string();
  REQUIRE(dem::run_scene(oa, test::quiet_control()).state == "finished");
  dem::RunOptions res;
  res.resume = old.string();
  res.quiet = true;
  REQUIRE(dem::run_scene(res, test::quiet_control()).state == "finished");

  // The engine and the window totals are the same code: the same bits.
  for (const char* name : {"checkpoint/x", "checkpoint/v", "checkpoint/w", "observables/V_L/value",
                           "fields/phi", "fields/vx", "fields/T", "fields/stress_xz",
                           "checkpoint/diagnostics/total/mass"}) {
    INFO(name);
    CHECK(test::bitwise_equal(test::dataset<double>(a, name), test::dataset<double>(old, name)));
  }
  // The blocks the older binary completed stay float64 until they merge; the jackknife error
  // bars differ from the all-float32 run by the rounding of those blocks only.
  const auto sa = runfile::read_run_summary(a.string()), so = runfile::read_run_summary(old.string());
  for (const auto& [k, v] : sa.scalars) {
    INFO(k);
    REQUIRE(so.scalars.count(k) == 1);
    CHECK(same(v.value, so.scalars.at(k).value));
    const double e = so.scalars.at(k).stderr_;
    CHECK((same(v.stderr_, e) || std::abs(v.stderr_ - e) <= 1e-4 * std::abs(v.stderr_)));
  }
  CHECK(test::run_cli({"dem", "info", old.string()}, dir, &out) == 0);
}
