// Inputs: CSV tables refused with the named problem, run files (steady only), the TOML file.
#include <catch2/catch.hpp>

#include <fstream>
#include <toml++/toml.h>

#include "chute/calibration/data.hpp"
#include "chute/calibration/fits.hpp"
#include "chute/calibration/output.hpp"
#include "chute/common/error.hpp"
#include "synthetic.hpp"

using namespace chute::calibration;
using namespace chute::calibration::testing;
using Catch::Matchers::Contains;

namespace {
std::vector<FrictionPoint> friction_csv(const std::string& text) {
  return friction_points_from_table(parse_csv(text, "t.csv"));
}
void write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}
} // namespace

TEST_CASE("friction CSV: a good table with and without the boundary column",
          "[calibration][input][sanitize]") {
  auto pts = friction_csv("# comment\nFr,mu,sigma\n0.5,0.25,0.01\n\n2.0, 0.3 ,0.01\n");
  REQUIRE(pts.size() == 2);
  CHECK(pts[1].mu == 0.3);
  CHECK(pts[0].boundary == Boundary::unspecified);
  CHECK(pts[1].source == "t.csv:5");
  pts = friction_csv("boundary,Fr,mu,sigma\nbasal,1,0.3,0.01\nWall,2,0.35,0.02\n");
  CHECK(pts[0].boundary == Boundary::basal);
  CHECK(pts[1].boundary == Boundary::wall);
}

TEST_CASE("friction CSV: each bad input is refused naming the problem", "[calibration][input][sanitize]") {
  using chute::InputError;
  CHECK_THROWS_WITH(friction_csv("Fr,mu\n1,0.3\n"), Contains("missing column 'sigma'"));
  CHECK_THROWS_WITH(friction_csv("Fr,sigma\n1,0.3\n"), Contains("missing column 'mu'"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n1,nan,0.01\n"), Contains("'mu' is NaN"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n1,NaN,0.01\n"), Contains("NaN"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n1,inf,0.01\n"), Contains("not finite"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n0,0.3,0.01\n"),
                    Contains("Fr = 0 is out of range; allowed: > 0"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n-2,0.3,0.01\n"), Contains("Fr = -2"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n1,0.3,0\n"), Contains("sigma = 0"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n1,abc,0.01\n"), Contains("'abc' is not a number"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n1,,0.01\n"), Contains("'mu' is empty"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n1,0.3\n"), Contains("2 fields, the header has 3"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n"), Contains("no data rows"));
  CHECK_THROWS_WITH(friction_csv(""), Contains("no header"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,mu\n1,2,3\n"), Contains("appears twice"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma,boundary\n1,0.3,0.01,roof\n"),
                    Contains("boundary = 'roof'"));
  CHECK_THROWS_WITH(friction_csv("Fr,mu,sigma\n1,0.3,0.01\n2,x,0.01\n"), Contains("t.csv:3"));
  // fewer points than parameters: bad input (exit 2), not a failed fit
  const auto two = friction_csv("Fr,mu,sigma\n1,0.3,0.01\n2,0.35,0.01\n");
  FrictionOptions o;
  o.mu_sat = 0.593;
  CHECK_THROWS_WITH(fit_friction(two, o), Contains("more points than parameters"));
}

TEST_CASE("scaling and runs tables; unknown headers", "[calibration][input][sanitize]") {
  auto s = scaling_points_from_table(parse_csv("H,theta_deg,V_L,sigma\n6,30,20,0.5\n", "s.csv"));
  REQUIRE(s.size() == 1);
  CHECK(std::abs(s[0].theta - 30 * 3.14159265358979 / 180) < 1e-12);
  CHECK_THROWS_WITH(scaling_points_from_table(parse_csv("H,theta_deg,V_L\n6,30,20\n", "s.csv")),
                    Contains("missing column 'sigma'"));
  CHECK_THROWS_WITH(
      scaling_points_from_table(parse_csv("H,theta_deg,V_L,sigma\n6,95,20,1\n", "s.csv")),
      Contains("theta_deg = 95"));
  CHECK_THROWS_WITH(
      scaling_points_from_table(parse_csv("H,theta_deg,V_L,sigma\n0,30,20,1\n", "s.csv")),
      Contains("H = 0"));
  CHECK_THROWS_WITH(table_kind(parse_csv("x,y\n1,2\n", "u.csv")), Contains("unknown table"));
  const auto runs = runs_from_table(
      parse_csv("holdup,angle_deg,width,steady,V_L,V_L_stderr,mu_b,mu_b_stderr,mu_w,mu_w_stderr\n"
                "6,30,20,1,20,0.5,0.4,0.01,,\n8,35,20,0,25,0.5,0.45,0.01,0.4,0.01\n",
                "r.csv"));
  REQUIRE(runs.size() == 2);
  CHECK(runs[0].steady);
  CHECK_FALSE(runs[1].steady);
  CHECK_FALSE(runs[0].has("mu_w")); // empty cell = missing
  CHECK(runs[0].stderr_of("V_L") == 0.5);
}

TEST_CASE("run files: only steady runs are used, others listed with the reason",
          "[calibration][input][sanitize]") {
  const auto dir = temp_dir("inputs");
  auto runs = synthetic_runs(Truth{}, 3, {6, 8}, {25, 35});
  runs[1].steady = false;
  runs[1].state = "tripped";
  auto paths = write_runs(runs, dir);
  write(dir / "f.csv", "Fr,mu,sigma\n1,0.3,0.01\n");
  paths.push_back((dir / "f.csv").string());
  const InputSet in = read_inputs(paths);
  CHECK(in.runs.size() == 3);
  REQUIRE(in.skipped.size() == 1);
  CHECK(in.skipped[0].source == paths[1]);
  CHECK_THAT(in.skipped[0].reason, Contains("not steady") && Contains("tripped"));
  CHECK(in.friction_points.size() == 1);
  CHECK(in.unsteady_included.empty());
  {
    // --include-unsteady takes a finished, not-steady run (and says so), never a tripped one.
    auto more = synthetic_runs(Truth{}, 2, {6}, {25, 35});
    more[0].steady = false;
    more[0].state = "finished";
    more[1].steady = false;
    more[1].state = "tripped";
    std::filesystem::create_directories(dir / "more");
    const auto more_paths = write_runs(more, dir / "more");
    const InputSet strict = read_inputs(more_paths);
    CHECK(strict.runs.empty());
    CHECK(strict.skipped.size() == 2);
    const InputSet loose = read_inputs(more_paths, true);
    REQUIRE(loose.runs.size() == 1);
    REQUIRE(loose.unsteady_included.size() == 1);
    CHECK(loose.unsteady_included[0] == more_paths[0]);
    REQUIRE(loose.skipped.size() == 1);
    CHECK_THAT(loose.skipped[0].reason, Contains("tripped"));
  }
  std::vector<SkippedInput> sk;
  CHECK(friction_points_from_runs(in.runs, sk).size() == 6); // basal + wall per run
  CHECK(common_wall_friction(in.runs) == 0.593);
  auto other = in.runs;
  other[0].wall_friction = 0.4;
  CHECK_THROWS_WITH(common_wall_friction(other), Contains("different wall_friction"));
  CHECK_THROWS_AS(read_inputs({(dir / "missing.h5").string()}), chute::InputError);
  CHECK_THROWS_AS(read_inputs({(dir / "missing.csv").string()}), chute::InputError);
  write(dir / "garbage.h5", "not hdf5");
  CHECK_THROWS_AS(read_inputs({(dir / "garbage.h5").string()}), chute::InputError);
  CHECK_THROWS_AS(read_inputs({}), chute::InputError);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the same input file given twice is refused, however it is spelt",
          "[calibration][input][sanitize]") {
  const auto dir = temp_dir("inputs_twice");
  const auto paths = write_runs(synthetic_runs(Truth{}, 2, {6}, {25, 35}), dir);
  REQUIRE(paths.size() == 2);
  CHECK(read_inputs(paths).runs.size() == 2); // the control: two files, two runs
  // Given twice, a run counted twice in every fit and shrank the errors by sqrt(2).
  CHECK_THROWS_WITH(read_inputs({paths[0], paths[1], paths[0]}),
                    Contains("input '" + paths[0] + "' is the same file as input '" + paths[0]) &&
                        Contains("each input file may be given once"));
  const std::string dotted = (dir / "." / std::filesystem::path(paths[1]).filename()).string();
  CHECK_THROWS_WITH(read_inputs({paths[1], dotted}),
                    Contains("'" + dotted + "' is the same file as input '" + paths[1]));
  const auto link = dir / "link.h5";
  std::filesystem::create_symlink(paths[0], link);
  CHECK_THROWS_WITH(read_inputs({paths[0], link.string()}), Contains("the same file"));
  write(dir / "f.csv", "Fr,mu,sigma\n1,0.3,0.01\n");
  CHECK_THROWS_WITH(read_inputs({(dir / "f.csv").string(), (dir / "f.csv").string()}),
                    Contains("the same file"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("calibration TOML: the BRIEF's format, parsed back with toml++", "[calibration][toml][sanitize]") {
  InputSet in;
  in.runs = synthetic_runs(Truth{}, 21);
  ClosureOptions o;
  o.friction.mu_sat = 0.593;
  const Closures c = fit_closures(in, o);
  Provenance prov{"0.1.0 (test)",
                  "2026-01-01T00:00:00Z",
                  "chute calibrate closures \"q\"",
                  {"a.h5", "b\\c.h5"}};
  const std::string text = calibration_toml(c, prov);
  toml::table t;
  REQUIRE_NOTHROW(t = toml::parse(text));
  CHECK(t["format"].value<std::string>() == "chute-calibration");
  CHECK(t["format_version"].value<int64_t>() == 1);
  CHECK(t["command"].value<std::string>() == "chute calibrate closures \"q\"");
  CHECK(t["runs"][1].value<std::string>() == "b\\c.h5");
  for (const char* k :
       {"mu_min", "mu_min_stderr", "fr0", "fr0_stderr", "mu_sat", "mu_sat_stderr", "chi2_dof"})
    CHECK(t["friction"][k].value<double>().has_value());
  CHECK(t["friction"]["mu_sat_fixed"].value<bool>() == true);
  CHECK(t["friction"]["n_points"].value<int64_t>() == int64_t(c.friction->n_points));
  CHECK(t["friction"]["mu_min"].value<double>() == c.friction->value("mu_min")); // %.17g round trip
  CHECK(t["friction"]["covariance"][1][1].value<double>() == c.friction->cov("fr0", "fr0"));
  CHECK(t["friction_basal"].is_table());
  CHECK(t["friction_wall"].is_table());
  for (const char* k : {"alpha", "a", "b", "a_stderr"})
    CHECK(t["scaling"][k].value<double>().has_value());
  for (const char* k :
       {"alpha", "basal_slope", "basal_intercept", "wall_slope", "wall_intercept_stderr"})
    CHECK(t["boundary_velocity"][k].value<double>().has_value());
  CHECK(t["slip"]["slope"].value<double>().has_value());
  CHECK(t["wall_load"]["form"].value<std::string>() == "hydrostatic_power");
  for (const char* k : {"phi", "c0", "c1", "p", "c1_stderr"})
    CHECK(t["wall_load"][k].value<double>().has_value());
  const auto dir = temp_dir("toml");
  write_calibration_file((dir / "c.toml").string(), c, prov);
  CHECK_NOTHROW(toml::parse_file((dir / "c.toml").string()));
  CHECK_THROWS_AS(write_calibration_file((dir / "no/such/dir/c.toml").string(), c, prov),
                  chute::InputError);
  std::filesystem::remove_all(dir);
}
