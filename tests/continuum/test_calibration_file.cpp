// Calibration file reader: values, defaults with notes, errors naming the key.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "chute/common/error.hpp"
#include "chute/continuum/calibration.hpp"

using namespace chute::continuum;

namespace {
std::string write_tmp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "chute_continuum_tests";
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}
bool has_note(const Calibration& c, const std::string& prefix) {
  for (const auto& n : c.notes)
    if (n.rfind(prefix, 0) == 0) return true;
  return false;
}
const char* kFull = R"(format = "chute-calibration"
format_version = 1
code_version = "test"
created = "2026-01-01T00:00:00Z"
command = "chute calibrate closures"
runs = ["a.h5"]
[friction]
mu_min = 0.2
mu_min_stderr = 0.01
fr0 = 4.0
fr0_stderr = 0.1
mu_sat = 0.6
mu_sat_stderr = 0.02
mu_sat_fixed = false
chi2_dof = 1.1
n_points = 20
covariance = [[1e-4, 0, 0], [0, 1e-2, 0], [0, 0, 4e-4]]
[friction_wall]
mu_min = 0.25
fr0 = 6
mu_sat = 0.55
[scaling]
alpha = 0.25
a = -40
b = 140
[boundary_velocity]
alpha = 0.2
basal_slope = 0.9
basal_intercept = 0.5
wall_slope = 1.1
wall_intercept = -0.2
[slip]
slope = 9.0
intercept = -17.0
[wall_load]
form = "hydrostatic_power"
phi = 0.55
c0 = 1.2
c1 = 0.05
p = 1.0
)";
} // namespace

TEST_CASE("calibration file: every table read", "[continuum][calibration][sanitize]") {
  const Calibration c = read_calibration(write_tmp("full.toml", kFull));
  CHECK(c.friction_basal.mu_min == 0.2);
  CHECK(c.friction_basal.fr0 == 4.0);
  CHECK(c.friction_basal.mu_sat == 0.6);
  CHECK(c.friction_wall.mu_min == 0.25); // [friction_wall] overrides [friction]
  CHECK(c.friction_wall.fr0 == 6.0);     // integers accepted
  CHECK(c.scaling.alpha == 0.25);
  CHECK(c.basal_velocity.slope == 0.9);
  CHECK(c.basal_velocity.intercept == 0.5);
  CHECK(c.wall_velocity.linear.slope == 1.1);
  CHECK(c.wall_velocity.form == chute::laws::WallVelocity::Form::linear);
  CHECK(c.wall_velocity.linear.intercept == -0.2);
  CHECK(c.wall_load.phi == 0.55);
  CHECK(c.wall_load.c0 == 1.2);
  CHECK(c.wall_load.c1 == 0.05);
  CHECK(c.slip.slope == 9.0);
  CHECK_FALSE(has_note(c, "wall_load"));
  CHECK(has_note(c, "rheology")); // the one table this file lacks
}

TEST_CASE("calibration file: absent tables take the documented default and say so",
          "[continuum][calibration][sanitize]") {
  const Calibration c = read_calibration(write_tmp("min.toml", "format = \"chute-calibration\"\n"
                                                               "format_version = 1\n"
                                                               "[friction]\nmu_min = 0.3\n"
                                                               "fr0 = 5\nmu_sat = 0.7\n"));
  CHECK(c.friction_basal.mu_min == 0.3);
  CHECK(c.friction_wall.mu_sat == 0.7);
  CHECK(c.wall_load.c0 == 1.0);
  CHECK(c.wall_load.c1 == 0.0);
  CHECK(c.wall_load.phi == 0.6);
  CHECK(has_note(c, "wall_load: hydrostatic default"));
  CHECK(has_note(c, "boundary_velocity: absent"));
  CHECK(has_note(c, "scaling: absent"));
  CHECK_FALSE(has_note(c, "friction:"));
}

TEST_CASE("calibration file: the moment_expansion wall load against its closed form",
          "[continuum][calibration][sanitize]") {
  const Calibration c = read_calibration(
      write_tmp("expansion.toml", "format = \"chute-calibration\"\nformat_version = 1\n"
                                  "[friction]\nmu_min = 0.3\nfr0 = 5\nmu_sat = 0.7\n"
                                  "[wall_load]\nform = \"moment_expansion\"\nphi = 0.6\n"
                                  "K = 0.8\nK_stderr = 0.01\na = 0.003\na_stderr = 1e-4\n"));
  // H = 6, W = 68, V_L = 40, theta = 30 deg: z_cm = 6/1.2 + 0.003 * 1600 / cos(30 deg)
  // = 10.542562584220406, lambda = 2 * 0.8 * z_cm / 68 (docs/calibration.md, (W1)-(W2)).
  const double theta = 30.0 * 3.14159265358979323846 / 180.0;
  const double fr = 40.0 / std::sqrt(6.0 * std::cos(theta));
  CHECK(c.wall_load(6.0, 68.0, fr) == Approx(0.24806029609930366).epsilon(1e-13));
  CHECK(c.wall_load.p == 2.0);
  CHECK_THROWS_WITH(
      read_calibration(write_tmp("expansion_bad.toml",
                                 "format = \"chute-calibration\"\nformat_version = 1\n"
                                 "[wall_load]\nform = \"moment_expansion\"\nphi = 0.6\n"
                                 "K = 0.8\na = -1\n")),
      Catch::Contains("[wall_load] a") && Catch::Contains("-1"));
}

TEST_CASE("calibration file: bad input names file, key and range", "[continuum][calibration][sanitize]") {
  CHECK_THROWS_WITH(read_calibration("/nonexistent/calib.toml"), Catch::Contains("no such file"));
  CHECK_THROWS_WITH(
      read_calibration(write_tmp("fmt.toml", "format = \"chute-run\"\nformat_version = 1\n")),
      Catch::Contains("chute-calibration"));
  CHECK_THROWS_WITH(read_calibration(write_tmp(
                        "ver.toml", "format = \"chute-calibration\"\nformat_version = 2\n")),
                    Catch::Contains("format_version"));
  CHECK_THROWS_WITH(
      read_calibration(write_tmp("bad.toml", "format = \"chute-calibration\"\n"
                                             "format_version = 1\n[friction]\n"
                                             "mu_min = 0.3\nfr0 = -1\nmu_sat = 0.7\n")),
      Catch::Contains("[friction] fr0") && Catch::Contains("-1"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("miss.toml", "format = \"chute-calibration\"\n"
                                                            "format_version = 1\n[friction]\n"
                                                            "mu_min = 0.3\n")),
                    Catch::Contains("fr0"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("form.toml", "format = \"chute-calibration\"\n"
                                                            "format_version = 1\n[wall_load]\n"
                                                            "form = \"cubic\"\n")),
                    Catch::Contains("hydrostatic_power"));
  CHECK_THROWS_AS(read_calibration(write_tmp("toml.toml", "format = = 3\n")), chute::InputError);
}

TEST_CASE("calibration file: an unknown table or key, or a table of the wrong type, is refused",
          "[continuum][calibration][sanitize]") {
  const std::string head = "format = \"chute-calibration\"\nformat_version = 1\n";
  // [friction_wal] was ignored: the paper's wall friction (mu_min 0.22) was used without a word.
  const std::string misspelt = write_tmp("wal.toml", head + "[friction_wal]\nmu_min = 0.3\n"
                                                            "fr0 = 5\nmu_sat = 0.7\n");
  CHECK_THROWS_WITH(read_calibration(misspelt),
                    Catch::Contains(misspelt + ": unknown table [friction_wal]") &&
                        Catch::Contains("allowed tables: [friction], [friction_basal], "
                                        "[friction_wall], [scaling]") &&
                        Catch::Contains("[rheology]"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("top.toml", head + "comment = \"x\"\n")),
                    Catch::Contains("unknown key 'comment'") &&
                        Catch::Contains("allowed keys: format, format_version"));
  // A known table given as a value.
  CHECK_THROWS_WITH(read_calibration(write_tmp("type.toml", head + "friction = 0.5\n")),
                    Catch::Contains("friction is a number; expected a table [friction]"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("arr.toml", head + "[[scaling]]\nalpha = 1\n")),
                    Catch::Contains("scaling is an array; expected a table [scaling]"));
  // A misspelt key inside a known table.
  CHECK_THROWS_WITH(
      read_calibration(write_tmp("key.toml", head + "[friction]\nmu_min = 0.3\nfr0 = 5\n"
                                                    "mu_sat = 0.7\nmu_satt = 0.8\n")),
      Catch::Contains("[friction] has an unknown key 'mu_satt'") &&
          Catch::Contains("allowed: mu_min, mu_min_stderr, fr0"));
  // The control: every key calibration_toml writes is accepted (kFull holds them).
  CHECK_NOTHROW(read_calibration(write_tmp("full2.toml", kFull)));
}

TEST_CASE("paper calibration carries the paper's constants and its notes",
          "[continuum][calibration][sanitize]") {
  const Calibration c = load_calibration("paper");
  CHECK(c.friction_basal.mu_min == 0.22);
  CHECK(c.friction_basal.fr0 == 5.46);
  CHECK(c.friction_wall.mu_sat == 0.593);
  CHECK(c.scaling.a == -48.0);
  CHECK(c.scaling.b == 147.0);
  CHECK(c.basal_velocity.alpha == 0.2);
  CHECK(has_note(c, "wall_load: hydrostatic default"));
}

TEST_CASE("calibration file: [transverse_stress] picks the viscous closure; old files keep mu(I)",
          "[continuum][calibration][sanitize]") {
  // A file without the table (every file before it) keeps the mu(I) stress.
  const Calibration old = read_calibration(write_tmp("old.toml", kFull));
  CHECK(old.transverse_stress.form == TransverseStress::Form::mu_i);
  const std::string head = "format = \"chute-calibration\"\nformat_version = 1\n";
  const Calibration c = read_calibration(
      write_tmp("visc.toml", head + "[transverse_stress]\nform = \"viscous\"\na = 0.5\n"
                                    "a_stderr = 0.01\nb = 0.03\nb_stderr = 0.002\n"
                                    "covariance = [[1e-4, 0.0], [0.0, 4e-6]]\nchi2_dof = 2.0\n"
                                    "n_points = 100\n"));
  CHECK(c.transverse_stress.form == TransverseStress::Form::viscous);
  CHECK(c.transverse_stress.a == 0.5);
  CHECK(c.transverse_stress.b == 0.03);
  CHECK_FALSE(has_note(c, "rheology")); // mu(I) is not used, so its default is not noted
  const Calibration m = read_calibration(
      write_tmp("mui.toml", head + "[transverse_stress]\nform = \"mu_i\"\n"));
  CHECK(m.transverse_stress.form == TransverseStress::Form::mu_i);

  CHECK_THROWS_WITH(
      read_calibration(write_tmp("vf.toml", head + "[transverse_stress]\nform = \"bingham\"\n")),
      Catch::Contains("vf.toml") && Catch::Contains("[transverse_stress] form") &&
          Catch::Contains("bingham") && Catch::Contains("viscous"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("va.toml", head + "[transverse_stress]\n"
                                                                 "form = \"viscous\"\na = -0.1\n"
                                                                 "b = 0.03\n")),
                    Catch::Contains("va.toml") && Catch::Contains("[transverse_stress] a") &&
                        Catch::Contains("-0.1") && Catch::Contains("[0, 1e6]"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("vb.toml", head + "[transverse_stress]\n"
                                                                 "form = \"viscous\"\na = 0.5\n")),
                    Catch::Contains("[transverse_stress] has no 'b'"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("v0.toml", head + "[transverse_stress]\n"
                                                                 "form = \"viscous\"\na = 0\n"
                                                                 "b = 0\n")),
                    Catch::Contains("a > 0 or b > 0"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("vk.toml", head + "[transverse_stress]\n"
                                                                 "form = \"viscous\"\na = 0.5\n"
                                                                 "b = 0.1\nc = 2\n")),
                    Catch::Contains("unknown key 'c'"));
}

TEST_CASE("calibration file: [wall_velocity] picks the saturating V_w, bad values are named",
          "[continuum][calibration][wall_velocity][sanitize]") {
  const std::string head = std::string(kFull) + "[wall_velocity]\nform = \"froude_saturating\"\n";
  const Calibration c =
      read_calibration(write_tmp("wv.toml", head + "r0 = 0.35\nf1 = 27.5\nr0_stderr = 0.01\n"));
  CHECK(c.wall_velocity.form == chute::laws::WallVelocity::Form::froude_saturating);
  CHECK(c.wall_velocity.saturating.r0 == 0.35);
  CHECK(c.wall_velocity.saturating.f1 == 27.5);
  CHECK(c.wall_velocity.linear.slope == 1.1); // the line is still read (and not used for V_w)
  CHECK(read_calibration(write_tmp("nowv.toml", kFull)).wall_velocity.form ==
        chute::laws::WallVelocity::Form::linear);
  CHECK_THROWS_WITH(read_calibration(write_tmp("wv_r0.toml", head + "r0 = 1.5\nf1 = 20\n")),
                    Catch::Contains("wv_r0.toml") && Catch::Contains("[wall_velocity] r0") &&
                        Catch::Contains("1.5") && Catch::Contains("[0, 1]"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("wv_f1.toml", head + "r0 = 0.3\nf1 = -2\n")),
                    Catch::Contains("[wall_velocity] f1") && Catch::Contains("-2"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("wv_miss.toml", head + "r0 = 0.3\n")),
                    Catch::Contains("[wall_velocity] has no 'f1'"));
  CHECK_THROWS_WITH(
      read_calibration(write_tmp("wv_form.toml", std::string(kFull) +
                                                     "[wall_velocity]\nform = \"cubic\"\n")),
      Catch::Contains("cubic") && Catch::Contains("froude_saturating"));
  CHECK_THROWS_WITH(read_calibration(write_tmp("wv_key.toml", head + "r0 = 0.3\nf1 = 2\nF1 = 2\n")),
                    Catch::Contains("unknown key 'F1'"));
}
