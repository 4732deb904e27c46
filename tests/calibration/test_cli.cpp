// `chute calibrate ...` run as a child process (CHUTE_BINARY) on synthetic run files: exit codes
// 0 / 1 / 2, JSON keys, the calibration file; plus the hidden generator of the notebook's inputs.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <toml++/toml.h>

#include "synthetic.hpp"

using namespace chute::calibration;
using namespace chute::calibration::testing;
using Catch::Matchers::Contains;

namespace {

struct Run {
  int rc = -1;
  std::string out, err;
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

Run chute_cmd(const std::string& args, const std::filesystem::path& dir) {
  const auto err = dir / "stderr.txt";
  const std::string cmd =
      std::string("'") + CHUTE_BINARY + "' " + args + " 2>'" + err.string() + "'";
  Run r;
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.err = slurp(err);
  return r;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += "'" + x + "' ";
  return s;
}

// Value of a top-level numeric JSON key (the writer emits "key":number without spaces).
double json_number(const std::string& json, const std::string& key) {
  const auto pos = json.find("\"" + key + "\":");
  if (pos == std::string::npos) return NAN;
  return std::strtod(json.c_str() + pos + key.size() + 3, nullptr);
}

} // namespace

TEST_CASE("CLI: calibrate friction / scaling / closures on synthetic runs", "[calibration][cli]") {
  const auto dir = temp_dir("cli");
  Truth truth;
  auto runs = synthetic_runs(truth, 101);
  runs[3].steady = false;
  runs[3].state = "running";
  const auto files = write_runs(runs, dir);
  const std::string inputs = join(files);

  SECTION("friction --json: exit 0, the documented keys, values near the truth") {
    const Run r = chute_cmd("calibrate friction " + inputs + " --json", dir);
    INFO(r.err);
    REQUIRE(r.rc == 0);
    for (const char* k : {"mu_min", "mu_min_stderr", "fr0", "fr0_stderr", "mu_sat", "mu_sat_stderr",
                          "chi2_dof", "n_points", "status", "warnings", "covariance", "residuals",
                          "basal", "wall", "collapse", "skipped", "paper"})
      CHECK_THAT(r.out, Contains(std::string("\"") + k + "\":"));
    CHECK_THAT(r.out, Contains("\"status\":\"ok\""));
    CHECK_THAT(r.out, Contains("not steady (state = running)"));
    const double fr0 = json_number(r.out, "fr0"), e = json_number(r.out, "fr0_stderr");
    CHECK(std::abs(fr0 - truth.friction.fr0) < 2.5 * e);
    CHECK(json_number(r.out, "mu_sat") == 0.593); // default: the runs' wall_friction
    CHECK(json_number(r.out, "n_points") == 2 * (runs.size() - 1));
  }
  SECTION("friction text report prints the paper's values; -o writes TOML") {
    const auto out = dir / "friction.toml";
    const Run r = chute_cmd("calibrate friction " + inputs +
                                " --mu-sat free --boundary basal -o '" + out.string() + "'",
                            dir);
    INFO(r.err);
    REQUIRE(r.rc == 0);
    CHECK_THAT(r.out, Contains("paper"));
    CHECK_THAT(r.out, Contains("5.46"));
    const auto t = toml::parse_file(out.string());
    CHECK(t["format"].value<std::string>() == "chute-calibration");
    CHECK(t["friction"]["mu_sat_fixed"].value<bool>() == false);
    CHECK(t["runs"].as_array()->size() == files.size());
  }
  SECTION("friction on degenerate runs (one H, one angle: a single Fr) exits 1 after the report") {
    const auto one = synthetic_runs(truth, 5, {6}, {30});
    std::vector<chute::runfile::RunSummary> copies;
    for (int k = 0; k < 6; ++k) {
      auto s = one[0];
      s.path = "same_" + std::to_string(k);
      s.scalars["mu_b"].value += 0.001 * k;
      copies.push_back(s);
    }
    const Run r =
        chute_cmd("calibrate friction " + join(write_runs(copies, dir)) + " --boundary basal", dir);
    CHECK(r.rc == 1);
    CHECK_THAT(r.out, Contains("not identifiable"));
    CHECK_THAT(r.err, Contains("not identifiable"));
  }
  SECTION("bad input exits 2 with a clear message") {
    std::ofstream(dir / "bad.csv") << "Fr,mu\n1,0.3\n";
    Run r = chute_cmd("calibrate friction '" + (dir / "bad.csv").string() + "'", dir);
    CHECK(r.rc == 2);
    CHECK_THAT(r.err, Contains("missing column 'sigma'"));
    std::ofstream(dir / "neg.csv")
        << "Fr,mu,sigma\n-1,0.3,0.01\n2,0.3,0.01\n3,0.3,0.01\n4,0.3,0.01\n";
    r = chute_cmd("calibrate friction '" + (dir / "neg.csv").string() + "'", dir);
    CHECK(r.rc == 2);
    CHECK_THAT(r.err, Contains("Fr = -1"));
    r = chute_cmd("calibrate friction " + inputs + " --mu-sat lots", dir);
    CHECK(r.rc == 2);
    CHECK_THAT(r.err, Contains("--mu-sat"));
    r = chute_cmd("calibrate friction " + inputs + " --boundary roof", dir);
    CHECK(r.rc == 2);
    r = chute_cmd("calibrate friction '" + (dir / "none.h5").string() + "'", dir);
    CHECK(r.rc == 2);
    r = chute_cmd("calibrate closures " + inputs, dir); // -o is required
    CHECK(r.rc == 2);
    std::ofstream(dir / "few.csv") << "Fr,mu,sigma\n1,0.3,0.01\n2,0.35,0.01\n";
    r = chute_cmd("calibrate friction '" + (dir / "few.csv").string() + "'", dir);
    CHECK(r.rc == 2);
    CHECK_THAT(r.err, Contains("more points than parameters"));
  }
  SECTION("friction from a CSV table") {
    std::ofstream f(dir / "pts.csv");
    f << "Fr,mu,sigma,boundary\n";
    auto rng = make_rng(3);
    for (const auto& p : friction_points(truth.friction, 30, 0.3, 100, 0.01, rng.get()))
      f << p.fr << "," << p.mu << "," << p.sigma << "," << (p.fr < 5 ? "basal" : "wall") << "\n";
    f.close();
    const Run r = chute_cmd("calibrate friction '" + (dir / "pts.csv").string() + "' --json", dir);
    INFO(r.err);
    CHECK(r.rc == 0);
    CHECK_THAT(r.out, Contains("\"mu_sat_source\":\"fixed at the paper"));
  }
  SECTION("scaling: exit 0 with alpha, a, b; one angle exits 1") {
    Run r = chute_cmd("calibrate scaling " + inputs + " --json", dir);
    INFO(r.err);
    REQUIRE(r.rc == 0);
    for (const char* k : {"alpha", "alpha_stderr", "a", "a_stderr", "b", "b_stderr", "chi2_dof",
                          "n_points", "status"})
      CHECK_THAT(r.out, Contains(std::string("\"") + k + "\":"));
    CHECK(std::abs(json_number(r.out, "b") - 147) < 3 * json_number(r.out, "b_stderr"));
    const auto flat = synthetic_runs(truth, 8, {4, 6, 8, 10, 12}, {30});
    r = chute_cmd("calibrate scaling " + join(write_runs(flat, dir)), dir);
    CHECK(r.rc == 1);
    CHECK_THAT(r.out, Contains("not identifiable"));
  }
  SECTION("closures -o writes the calibration file with every table") {
    const auto out = dir / "calibration.toml";
    const Run r = chute_cmd(
        "calibrate closures " + inputs + " --slip-min-fr 0 -o '" + out.string() + "'", dir);
    INFO(r.out << r.err);
    REQUIRE(r.rc == 0);
    const auto t = toml::parse_file(out.string());
    for (const char* tab : {"friction", "friction_basal", "friction_wall", "scaling",
                            "boundary_velocity", "slip", "wall_load"})
      CHECK(t[tab].is_table());
    CHECK(t["code_version"].value<std::string>().has_value());
    CHECK(t["created"].value<std::string>().has_value());
    CHECK_THAT(*t["command"].value<std::string>(), Contains("calibrate closures"));
    CHECK(std::abs(*t["slip"]["slope"].value<double>() - 9.95) <
          3 * *t["slip"]["slope_stderr"].value<double>());
  }
  SECTION("--help on every level") {
    for (const char* h : {"calibrate --help", "calibrate friction --help",
                          "calibrate scaling --help", "calibrate closures --help"})
      CHECK(chute_cmd(h, dir).rc == 0);
  }
  std::filesystem::remove_all(dir);
}

// Hidden: writes the notebook's synthetic inputs (run files, calibration.toml, friction.json,
// scaling.json) into $CHUTE_CALIB_SYNTH_DIR. Used by tests/notebooks_calibration.cmake.
TEST_CASE("make synthetic inputs for notebooks/friction_law.ipynb", "[.make_synthetic]") {
  const char* env = std::getenv("CHUTE_CALIB_SYNTH_DIR");
  REQUIRE(env != nullptr);
  const std::filesystem::path dir(env);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "runs");
  const auto files = write_runs(synthetic_runs(Truth{}, 2025), dir / "runs");
  const std::string inputs = join(files);
  Run r = chute_cmd(
      "calibrate closures " + inputs + " -o '" + (dir / "calibration.toml").string() + "'", dir);
  INFO(r.out << r.err);
  REQUIRE(r.rc == 0);
  r = chute_cmd("calibrate friction " + inputs + " --json -o '" + (dir / "friction.json").string() +
                    "'",
                dir);
  REQUIRE(r.rc == 0);
  r = chute_cmd(
      "calibrate scaling " + inputs + " --json -o '" + (dir / "scaling.json").string() + "'", dir);
  REQUIRE(r.rc == 0);
}
