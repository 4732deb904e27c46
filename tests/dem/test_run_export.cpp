// `chute dem export` (the committed form of a run) and the run limits a resume may change.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <set>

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

/// One finished run (with fields, stresses, snapshots) for the export tests of this process.
fs::path finished_run() {
  static const fs::path run = [] {
    const fs::path dir = test::scratch("export_source");
    const fs::path r = dir / "run.h5";
    REQUIRE(dem::run_scene(test::run_options(r, export_scene()), test::quiet_control()).state ==
            "finished");
    return r;
  }();
  return run;
}

/// Names of the links of a group.
std::set<std::string> names(const fs::path& file, const std::string& group) {
  h5::Quiet q;
  auto f = h5::open_file(file.string(), false);
  auto g = h5::open_group(f.id(), group);
  std::set<std::string> out;
  H5G_info_t info;
  H5Gget_info(g.id(), &info);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char buf[256];
    H5Lget_name_by_idx(g.id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, buf, sizeof buf, H5P_DEFAULT);
    out.insert(buf);
  }
  return out;
}

template <class T>
T attribute(const fs::path& file, const std::string& object, const char* name) {
  h5::Quiet q;
  auto f = h5::open_file(file.string(), false);
  auto g = h5::open_group(f.id(), object);
  T v{};
  REQUIRE(h5::read_attr(g.id(), name, v));
  return v;
}

std::vector<hsize_t> shape(const fs::path& file, const std::string& name) {
  h5::Quiet q;
  auto f = h5::open_file(file.string(), false);
  std::vector<hsize_t> dims;
  h5::read<double>(f.id(), name, &dims);
  return dims;
}

std::vector<double> first(const std::vector<double>& v, std::size_t n) {
  return {v.begin(), v.begin() + static_cast<std::ptrdiff_t>(std::min(n, v.size()))};
}

/// `chute dem info FILE --json` without the "path" entry, and its scalar block alone (from the
/// first summary scalar to "scene_origin").
std::pair<std::string, std::string> info_json(const fs::path& file, const fs::path& dir) {
  std::string out;
  REQUIRE(test::run_cli({"dem", "info", file.string(), "--json"}, dir, &out) == 0);
  const auto a = out.find(", \"format\""), b = out.find(", \"tripwire\""),
             e = out.find(", \"scene_origin\"");
  REQUIRE(a != std::string::npos);
  REQUIRE(b != std::string::npos);
  REQUIRE(e != std::string::npos);
  const auto s = out.find(", ", b + 2); // after the tripwire entry: the summary scalars
  return {out.substr(a), out.substr(s, e - s)};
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
  // The export adds z_cm when the series gives it (a test below), nothing else.
  REQUIRE(b.scalars.size() == a.scalars.size() + b.scalars.count("z_cm") - a.scalars.count("z_cm"));
  for (const auto& [k, v] : a.scalars) {
    INFO(k);
    CHECK(std::memcmp(&b.scalars.at(k).value, &v.value, sizeof(double)) == 0);
  }
  for (const auto& [k, v] : a.profiles) CHECK(test::bitwise_equal(b.profiles.at(k), v));
  CHECK(test::bitwise_equal(test::dataset<double>(out, "observables/V_L/value"),
                            test::dataset<double>(run, "observables/V_L/value")));
  // The fields keep their first rows (the grid is cropped above the flow) bit for bit.
  for (const char* name : {"fields/phi", "fields/vx", "fields/T", "fields/vorticity"}) {
    INFO(name);
    const auto kept = test::dataset<double>(out, name);
    CHECK_FALSE(kept.empty());
    CHECK(test::bitwise_equal(kept, first(test::dataset<double>(run, name), kept.size())));
  }
  {
    h5::Quiet q;
    auto f = h5::open_file(out.string(), false);
    CHECK_FALSE(h5::exists(f.id(), "checkpoint"));
    CHECK_FALSE(h5::exists(f.id(), "particles"));
    CHECK_FALSE(h5::exists(f.id(), "xdmf")); // views of /particles, for RUN.xmf only
    CHECK(h5::exists(f.id(), "scene/toml"));
    std::string from;
    auto pv = h5::open_group(f.id(), "provenance");
    REQUIRE(h5::read_attr(pv.id(), "exported_from", from));
    CHECK(fs::path(from).filename() == "run.h5");
  }
  CHECK(fs::file_size(out) < fs::file_size(run) / 2);
  CHECK_FALSE(fs::exists(out.string() + ".tmp"));

  // An existing output is kept unless asked; a copy onto itself is refused.
  CHECK_THROWS_AS(dem::io::export_run(run.string(), out.string(), {}), InputError);
  dem::io::ExportOptions over;
  over.overwrite = true;
  CHECK_THROWS_AS(dem::io::export_run(run.string(), run.string(), over), InputError);
  over.deflate_level = 12;
  CHECK_THROWS_WITH(dem::io::export_run(run.string(), out.string(), over),
                    Catch::Contains("[0, 9]"));
}

TEST_CASE("an export adds z_cm, the mean height over the averaging window",
          "[dem][run][export]") {
  const fs::path dir = test::scratch("export_zcm");
  const fs::path run = dir / "run.h5", out = dir / "summary.h5";
  auto scene = export_scene();
  scene.push_back("output.series_interval=0.01"); // 30 samples in the window
  REQUIRE(dem::run_scene(test::run_options(run, scene), test::quiet_control()).state ==
          "finished");
  dem::io::export_run(run.string(), out.string(), {});
  const auto t = test::dataset<double>(run, "observables/mean_height/time");
  const auto v = test::dataset<double>(run, "observables/mean_height/value");
  double t0 = 0, t1 = 0;
  {
    h5::Quiet q;
    auto f = h5::open_file(run.string(), false);
    auto g = h5::open_group(f.id(), "run");
    REQUIRE(h5::read_attr(g.id(), "average_start", t0));
    REQUIRE(h5::read_attr(g.id(), "average_end", t1));
  }
  double sum = 0, z_min = 1e300, z_max = -1e300;
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] <= t1) sum += v[i], ++n, z_min = std::min(z_min, v[i]), z_max = std::max(z_max, v[i]);
  REQUIRE(n >= 20);
  const auto b = runfile::read_run_summary(out.string());
  REQUIRE(b.has("z_cm"));
  CHECK_THAT(b.value("z_cm"), Catch::Matchers::WithinRel(sum / n, 1e-12));
  CHECK(b.value("z_cm") > 0.5); // grains of diameter 1 on the base: above their radius
  CHECK(b.stderr_of("z_cm") > 0.0);
  CHECK(b.stderr_of("z_cm") <= z_max - z_min);
  CHECK_FALSE(runfile::read_run_summary(run.string()).has("z_cm")); // the run file: unchanged
}

TEST_CASE("an export keeps the fields the project reads and drops the stresses",
          "[dem][run][export][fields]") {
  const fs::path run = finished_run();
  const fs::path dir = test::scratch("export_fields");
  const std::set<std::string> all = names(run, "fields");
  // The run has what a default export drops: the test means something.
  for (const char* n : {"rho", "Txx", "Tyz", "stress_xx", "stress_contact_zz", "phi", "vx", "T",
                        "vorticity", "streamfunction", "phi_smoothed", "vy", "vz", "y", "z"})
    REQUIRE(all.count(n));

  const fs::path def = dir / "default.h5";
  const auto report = dem::io::export_run(run.string(), def.string(), {});
  std::set<std::string> expected = {"y", "z"};
  for (const auto& n : dem::io::default_export_fields()) expected.insert(n);
  CHECK(names(def, "fields") == expected);
  CHECK(std::set<std::string>(report.kept_fields.begin(), report.kept_fields.end()) ==
        std::set<std::string>(dem::io::default_export_fields().begin(),
                              dem::io::default_export_fields().end()));
  std::vector<std::string> dropped;
  for (const auto& n : all)
    if (!expected.count(n)) dropped.push_back(n);
  CHECK(report.dropped_fields == dropped);
  std::string recorded;
  for (const auto& n : dropped) recorded += (recorded.empty() ? "" : ",") + n;
  CHECK(attribute<std::string>(def, "fields", "dropped_fields") == recorded);
  CHECK_THAT(recorded, Catch::Contains("stress_xx") && Catch::Contains("stress_contact_yz") &&
                           Catch::Contains("Txx") && Catch::Contains("rho"));
  // Profiles, scalars, series, scene and provenance are all there.
  CHECK(names(def, "summary/profiles") == names(run, "summary/profiles"));
  CHECK(names(def, "diagnostics/series") == names(run, "diagnostics/series"));
  CHECK(names(def, "observables") == names(run, "observables"));
  for (const char* k : {"command_line", "start_time", "end_time", "code_version", "host"})
    CHECK(attribute<std::string>(def, "provenance", k) ==
          attribute<std::string>(run, "provenance", k));

  // --fields: exactly those (and the grid), through the CLI.
  const fs::path some = dir / "some.h5";
  std::string log;
  REQUIRE(test::run_cli(
              {"dem", "export", run.string(), "-o", some.string(), "--fields", "vx,stress_xy"}, dir,
              &log) == 0);
  CHECK(names(some, "fields") == std::set<std::string>{"stress_xy", "vx", "y", "z"});
  CHECK_THAT(log, Catch::Contains("fields kept    stress_xy, vx"));
  CHECK_THAT(attribute<std::string>(some, "fields", "dropped_fields"), Catch::Contains("phi,"));

  // --all-fields: everything.
  const fs::path every = dir / "all.h5";
  REQUIRE(test::run_cli({"dem", "export", run.string(), "-o", every.string(), "--all-fields"},
                        dir) == 0);
  CHECK(names(every, "fields") == all);
  CHECK(attribute<std::string>(every, "fields", "dropped_fields").empty());
  CHECK(fs::file_size(def) < fs::file_size(every));

  // A bad name: exit 2, the name and the allowed ones in the message, no file left behind.
  const fs::path bad = dir / "bad.h5";
  const int rc = test::run_cli(
      {"dem", "export", run.string(), "-o", bad.string(), "--fields", "phi,vorticty"}, dir, &log);
  INFO(log);
  CHECK(rc == 2);
  CHECK_THAT(log, Catch::Contains("'vorticty'") && Catch::Contains("vorticity") &&
                      Catch::Contains("stress_zz") && Catch::Contains("phi_smoothed"));
  CHECK_FALSE(fs::exists(bad));
  CHECK_FALSE(fs::exists(bad.string() + ".tmp"));
  dem::io::ExportOptions o;
  o.fields = {"phi", "nope"};
  CHECK_THROWS_AS(dem::io::export_run(run.string(), bad.string(), o), InputError);
  CHECK_THROWS_WITH(dem::io::export_run(run.string(), bad.string(), o), Catch::Contains("'nope'"));
  o.all_fields = true;
  CHECK_THROWS_WITH(dem::io::export_run(run.string(), bad.string(), o),
                    Catch::Contains("exclude each other"));
  CHECK(test::run_cli(
            {"dem", "export", run.string(), "-o", bad.string(), "--fields", "phi", "--all-fields"},
            dir) == 2);
  CHECK_FALSE(fs::exists(bad));
}

TEST_CASE("an export crops the grid above the flow, keeps every grain row and says so",
          "[dem][run][export][crop]") {
  const fs::path run = finished_run();
  const fs::path dir = test::scratch("export_crop");
  const fs::path out = dir / "cropped.h5";
  const auto report = dem::io::export_run(run.string(), out.string(), {});

  const auto phi_shape = shape(run, "fields/phi");
  REQUIRE(phi_shape.size() == 2);
  const std::size_t nz = phi_shape[0], ny = phi_shape[1];
  const auto z_run = test::dataset<double>(run, "fields/z");
  REQUIRE(z_run.size() == nz);
  const double dz = attribute<double>(run, "fields", "dz");
  const auto phi = test::dataset<double>(run, "fields/phi");
  std::size_t last = 0; // the last row with a grain in it
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j)
      if (phi[k * ny + j] != 0) last = k;
  REQUIRE(last > 0);

  const auto z = test::dataset<double>(out, "fields/z");
  const std::size_t kept = z.size();
  const auto margin = static_cast<std::size_t>(std::lround(1.0 / dz)); // 1 D by default
  CHECK(kept < nz);                 // the tiny run's flow is far below the grid's top (40 D)
  CHECK(kept > last);               // every row with grains is kept ...
  CHECK(kept == last + 1 + margin); // ... plus the margin, and not more
  CHECK(report.n_z == kept);
  CHECK(report.n_z_original == nz);

  // Every kept field (and the z axis) is the first rows of the run's, bit for bit.
  CHECK(test::bitwise_equal(z, first(z_run, kept)));
  CHECK(test::bitwise_equal(test::dataset<double>(out, "fields/y"),
                            test::dataset<double>(run, "fields/y")));
  for (const auto& n : names(out, "fields")) {
    if (n == "y" || n == "z") continue;
    INFO(n);
    CHECK(shape(out, "fields/" + n) == std::vector<hsize_t>{kept, ny});
    CHECK(test::bitwise_equal(test::dataset<double>(out, "fields/" + n),
                              first(test::dataset<double>(run, "fields/" + n), kept * ny)));
  }
  // The z axis metadata: this grid and the run's.
  CHECK(attribute<long long>(out, "fields", "n_z") == static_cast<long long>(kept));
  CHECK(attribute<long long>(out, "fields", "n_y") == static_cast<long long>(ny));
  CHECK(attribute<long long>(out, "fields", "n_z_original") == static_cast<long long>(nz));
  CHECK(attribute<double>(out, "fields", "dz") == dz);
  CHECK(attribute<double>(out, "fields", "z_min") == Approx(0.0).margin(1e-12));
  CHECK(attribute<double>(out, "fields", "z_max") == Approx(z[kept - 1] + 0.5 * dz));
  CHECK(attribute<double>(out, "fields", "z_max") == Approx(kept * dz));
  CHECK(attribute<double>(out, "fields", "z_max_original") == Approx(nz * dz));
  CHECK(attribute<double>(out, "fields", "z_max_original") == Approx(40.0)); // output.field_zmax
  CHECK_THAT(attribute<std::string>(out, "fields", "crop"), Catch::Contains("dropped"));
  // Nothing is lost: above the flow every map repeats its top kept row (0, NaN, or the stream
  // function's column total), and the file says so.
  for (const auto& n : names(out, "fields")) {
    if (n == "y" || n == "z") continue;
    INFO(n);
    const auto all = test::dataset<double>(run, "fields/" + n);
    for (std::size_t k = kept; k < nz; ++k)
      REQUIRE(std::memcmp(&all[k * ny], &all[(kept - 1) * ny], ny * sizeof(double)) == 0);
  }
  CHECK(report.crop_lossless);
  CHECK(attribute<long long>(out, "fields", "crop_lossless") == 1);
  // The profiles are 1-D and small: whole, on their own z.
  CHECK(test::bitwise_equal(test::dataset<double>(out, "summary/profiles/z"),
                            test::dataset<double>(run, "summary/profiles/z")));
  CHECK(test::bitwise_equal(test::dataset<double>(out, "summary/profiles/phi_z"),
                            test::dataset<double>(run, "summary/profiles/phi_z")));

  // A larger margin keeps more rows; --no-crop keeps the whole grid.
  dem::io::ExportOptions o;
  o.overwrite = true;
  o.crop_margin = 2.5;
  dem::io::export_run(run.string(), out.string(), o);
  CHECK(test::dataset<double>(out, "fields/z").size() == last + 1 + 25);
  o.crop_margin = -1;
  CHECK_THROWS_WITH(dem::io::export_run(run.string(), out.string(), o),
                    Catch::Contains("--crop-margin"));
  const fs::path whole = dir / "whole.h5";
  REQUIRE(test::run_cli({"dem", "export", run.string(), "-o", whole.string(), "--no-crop"}, dir) ==
          0);
  CHECK(test::bitwise_equal(test::dataset<double>(whole, "fields/phi"), phi));
  CHECK(test::bitwise_equal(test::dataset<double>(whole, "fields/z"), z_run));
  CHECK(attribute<long long>(whole, "fields", "n_z") == static_cast<long long>(nz));
  CHECK_THAT(attribute<std::string>(whole, "fields", "crop"), Catch::Contains("--no-crop"));
}

TEST_CASE("a summary exports again and reads the same through chute dem info",
          "[dem][run][export][info]") {
  const fs::path run = finished_run();
  const fs::path dir = test::scratch("export_again");
  const fs::path a = dir / "a.h5", b = dir / "b.h5";
  REQUIRE(test::run_cli({"dem", "export", run.string(), "-o", a.string()}, dir) == 0);
  std::string log;
  REQUIRE(test::run_cli({"dem", "export", a.string(), "-o", b.string(), "--all-fields"}, dir,
                        &log) == 0);
  INFO(log);

  // The same fields and grid (what the first export dropped cannot come back), bit for bit.
  CHECK(names(b, "fields") == names(a, "fields"));
  for (const auto& n : names(a, "fields")) {
    INFO(n);
    CHECK(test::bitwise_equal(test::dataset<double>(b, "fields/" + n),
                              test::dataset<double>(a, "fields/" + n)));
  }
  for (const char* k : {"dropped_fields", "crop"})
    CHECK(attribute<std::string>(b, "fields", k).size() > 0);
  CHECK_THAT(attribute<std::string>(b, "fields", "crop"), Catch::Contains("earlier export"));
  CHECK(attribute<long long>(b, "fields", "crop_lossless") == 1);
  CHECK(attribute<std::string>(b, "fields", "dropped_fields") ==
        attribute<std::string>(a, "fields", "dropped_fields"));
  CHECK(attribute<long long>(b, "fields", "n_z") == attribute<long long>(a, "fields", "n_z"));
  CHECK(attribute<long long>(b, "fields", "n_z_original") ==
        static_cast<long long>(test::dataset<double>(run, "fields/z").size()));
  CHECK(attribute<double>(b, "fields", "z_max_original") ==
        attribute<double>(a, "fields", "z_max_original"));
  // Provenance: the run's own, and both exports.
  CHECK(fs::path(attribute<std::string>(b, "provenance", "exported_from")).filename() == "a.h5");
  CHECK(fs::path(attribute<std::string>(b, "provenance", "original_exported_from")).filename() ==
        "run.h5");
  CHECK(attribute<long long>(a, "provenance", "exports") == 1);
  CHECK(attribute<long long>(b, "provenance", "exports") == 2);
  CHECK(attribute<std::string>(b, "provenance", "start_time") ==
        attribute<std::string>(run, "provenance", "start_time"));
  CHECK(attribute<double>(b, "provenance", "wall_seconds") ==
        attribute<double>(run, "provenance", "wall_seconds"));

  // A re-export that cannot reproduce the label (from float32 fields) keeps the name of what
  // classified it, not "run, kept by export".
  const fs::path f32 = dir / "f32.h5", again = dir / "again.h5";
  REQUIRE(test::run_cli({"dem", "export", run.string(), "-o", f32.string(), "--float32-fields"},
                        dir) == 0);
  REQUIRE(test::run_cli({"dem", "export", f32.string(), "-o", again.string()}, dir) == 0);
  CHECK(attribute<std::string>(again, "summary", "regime_classified_by") ==
        attribute<std::string>(f32, "summary", "regime_classified_by"));

  // A field the first export dropped: the message says so.
  dem::io::ExportOptions o;
  o.fields = {"stress_xx"};
  CHECK_THROWS_WITH(dem::io::export_run(a.string(), (dir / "c.h5").string(), o),
                    Catch::Contains("'stress_xx'") && Catch::Contains("earlier export"));

  // chute dem info --json: the run's scalars, identical in every copy.
  const auto [run_all, run_scalars] = info_json(run, dir);
  const auto [a_all, a_scalars] = info_json(a, dir);
  const auto [b_all, b_scalars] = info_json(b, dir);
  CHECK_THAT(run_scalars, Catch::Contains("\"V_L\": ") && Catch::Contains("\"max_packing\": "));
  CHECK(a_scalars == run_scalars);
  CHECK(b_scalars == run_scalars);
  CHECK(b_all == a_all); // all but the path: state, geometry, provenance, scene
  CHECK(runfile::read_run_summary(b.string()).state ==
        runfile::read_run_summary(run.string()).state);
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

namespace {
void set_summary_attr(const fs::path& file, const char* name, const std::string* s, double v) {
  h5::Quiet q;
  auto f = h5::open_file(file.string(), true);
  auto g = h5::open_group(f.id(), "summary");
  H5Adelete(g.id(), name);
  if (s)
    h5::attr(g.id(), name, *s);
  else
    h5::attr(g.id(), name, v);
}
} // namespace

TEST_CASE("an export classifies a steady run again and replaces only a label it can reproduce",
          "[dem][run][export][regime]") {
  const fs::path dir = test::scratch("export_regime");
  const auto sets = test::settling_pile();
  const fs::path pile = dir / "pile.h5";
  REQUIRE(dem::run_scene(test::run_options(pile, sets), test::quiet_control()).state == "steady");
  // The pile is at rest: arrested, by V_L alone, and so again on export.
  REQUIRE(attribute<std::string>(pile, "summary", "regime") == "arrested");
  const auto rp = dem::io::export_run(pile.string(), (dir / "pile_export.h5").string(), {});
  CHECK(rp.regime.reproduced);
  CHECK(rp.regime.after == "arrested");
  // Given a flowing V_L, the same file is classified from its fields and order parameters.
  const fs::path run = dir / "run.h5";
  fs::copy_file(pile, run);
  set_summary_attr(run, "V_L", nullptr, 1.0);
  const auto probe = dem::io::export_run(run.string(), (dir / "probe.h5").string(), {});
  REQUIRE(probe.regime.reproduced);
  const std::string label = probe.regime.after;
  set_summary_attr(run, "regime", &label, 0);
  REQUIRE(label != "not steady");
  REQUIRE(label != "unclassified");
  REQUIRE(label != "arrested");

  // Classified again from the stored fields and scalars: the run's own label, reproduced.
  const fs::path a = dir / "a.h5";
  const auto ra = dem::io::export_run(run.string(), a.string(), {});
  CHECK(ra.regime.reproduced);
  CHECK(ra.regime.before == label);
  CHECK(ra.regime.after == label);
  CHECK(attribute<std::string>(a, "summary", "regime") == label);
  CHECK_THAT(attribute<std::string>(a, "summary", "regime_classified_by"),
             Catch::StartsWith("export, chute"));

  // A stale label (as a run made before a classifier fix carries): replaced, the old one kept.
  const fs::path stale = dir / "stale.h5", b = dir / "b.h5";
  fs::copy_file(run, stale);
  const std::string sr = label == "SR" ? "C" : "SR";
  set_summary_attr(stale, "regime", &sr, 0);
  const auto rb = dem::io::export_run(stale.string(), b.string(), {});
  CHECK(rb.regime.before == sr);
  CHECK(rb.regime.after == label);
  CHECK(attribute<std::string>(b, "summary", "regime") == label);
  CHECK(attribute<std::string>(b, "summary", "regime_at_run") == sr);
  // Exported again: still the run's label first seen.
  const fs::path b2 = dir / "b2.h5";
  dem::io::export_run(b.string(), b2.string(), {});
  CHECK(attribute<std::string>(b2, "summary", "regime_at_run") == sr);

  // Inputs that do not reproduce (here the core height): the label is left as it is.
  const fs::path odd = dir / "odd.h5", c = dir / "c.h5";
  fs::copy_file(stale, odd);
  set_summary_attr(odd, "core_z", nullptr, attribute<double>(run, "summary", "core_z") + 0.5);
  const auto rc = dem::io::export_run(odd.string(), c.string(), {});
  CHECK_FALSE(rc.regime.reproduced);
  CHECK(rc.regime.after == sr);
  CHECK(attribute<std::string>(c, "summary", "regime") == sr);
  CHECK_THAT(rc.regime.note, Catch::Contains("differ"));
  CHECK_THAT(attribute<std::string>(c, "summary", "regime_classified_by"),
             Catch::StartsWith("run, kept by export"));
}

TEST_CASE("an export may store the fields as 32-bit floats, and says so",
          "[dem][run][export][fields]") {
  const fs::path run = finished_run();
  const fs::path dir = test::scratch("export_float32");
  dem::io::ExportOptions o;
  o.float32_fields = true;
  const fs::path a = dir / "a.h5", b = dir / "b.h5";
  dem::io::export_run(run.string(), a.string(), o);
  dem::io::export_run(a.string(), b.string(), {}); // a re-export keeps the record
  h5::Quiet q;
  auto fr = h5::open_file(run.string(), false), fa = h5::open_file(a.string(), false);
  for (const auto& n : dem::io::default_export_fields()) {
    INFO(n);
    h5::Handle d(H5Dopen2(fa.id(), ("fields/" + n).c_str(), H5P_DEFAULT), H5Dclose);
    h5::Handle t(H5Dget_type(d.id()), H5Tclose);
    CHECK(H5Tget_class(t.id()) == H5T_FLOAT);
    CHECK(H5Tget_size(t.id()) == 4);
    // Each value is the original rounded to float (the grid is cropped: a prefix of rows).
    const auto orig = h5::read<double>(fr.id(), "fields/" + n);
    const auto got = h5::read<double>(fa.id(), "fields/" + n);
    REQUIRE(got.size() <= orig.size());
    std::size_t off = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
      const double want = static_cast<double>(static_cast<float>(orig[i]));
      off += !(got[i] == want || (std::isnan(got[i]) && std::isnan(want))); // empty cells: NaN
    }
    CHECK(off == 0);
  }
  // Everything else is kept bit for bit.
  CHECK(test::bitwise_equal(test::dataset<double>(run, "observables/V_L/value"),
                            test::dataset<double>(a, "observables/V_L/value")));
  CHECK(attribute<std::string>(a, "fields", "precision") == "float32");
  CHECK(attribute<std::string>(b, "fields", "precision") == "float32");
}

TEST_CASE("the XDMF views are the snapshot rows; RUN.xmf names them", "[dem][run][xdmf]") {
  // The views read through HDF5's virtual-dataset mapping; the rows are read straight from the
  // H5MD datasets, so a view on the wrong row or field differs.
  const fs::path run = finished_run();
  const auto pos = shape(run, "particles/all/position/value");
  REQUIRE(pos.size() == 3);
  const std::size_t S = pos[0], N = pos[1];
  REQUIRE(S >= 3); // 0.2, 0.4, 0.6
  for (const char* name : {"position", "velocity", "omega"}) {
    const auto all = test::dataset<double>(run, std::string("particles/all/") + name + "/value");
    for (std::size_t k = 0; k < S; ++k) {
      INFO(name << " snapshot " << k);
      const auto view =
          test::dataset<double>(run, "xdmf/snapshot_" + std::to_string(k) + "/" + name);
      CHECK(shape(run, "xdmf/snapshot_" + std::to_string(k) + "/" + name) ==
            std::vector<hsize_t>{N, 3});
      CHECK(test::bitwise_equal(
          view, std::vector<double>(all.begin() + static_cast<std::ptrdiff_t>(3 * N * k),
                                    all.begin() + static_cast<std::ptrdiff_t>(3 * N * (k + 1)))));
    }
  }
  const auto ids = test::dataset<std::int64_t>(run, "particles/all/id/value");
  const auto last =
      test::dataset<std::int64_t>(run, "xdmf/snapshot_" + std::to_string(S - 1) + "/id");
  CHECK(last == std::vector<std::int64_t>(ids.end() - static_cast<std::ptrdiff_t>(N), ids.end()));
  const auto nodes = test::dataset<std::int64_t>(run, "xdmf/connectivity");
  REQUIRE(nodes.size() == N);
  for (std::size_t i = 0; i < N; ++i) CHECK(nodes[i] == static_cast<std::int64_t>(i));
  const std::string xmf = test::slurp(run.parent_path() / "run.xmf");
  CHECK(xmf.find("HyperSlab") == std::string::npos);
  for (std::size_t k = 0; k < S; ++k)
    CHECK(xmf.find("run.h5:/xdmf/snapshot_" + std::to_string(k) + "/velocity") !=
          std::string::npos);
  CHECK(xmf.find("/xdmf/snapshot_" + std::to_string(S) + "/") == std::string::npos);
}
