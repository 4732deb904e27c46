// `chute predict` and `chute compare` as child processes (CHUTE_BINARY): JSON keys, exit codes,
// messages; compare on synthetic run files written with write_run_summary_file.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

#include "chute/continuum/lumped.hpp"
#include "chute/continuum/transverse.hpp"
#include "chute/runfile/summary.hpp"

using namespace chute::continuum;

namespace {
struct Result {
  int rc;
  std::string out, err;
};
std::filesystem::path tmp_dir() {
  const auto d = std::filesystem::temp_directory_path() / "chute_continuum_cli";
  std::filesystem::create_directories(d);
  return d;
}
std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
Result run_chute(const std::string& args) {
  // ctest runs test cases in parallel processes: one pair of capture files per process and call.
  static int calls = 0;
  const auto d = tmp_dir();
  const std::string tag = std::to_string(getpid()) + "_" + std::to_string(++calls);
  const auto out = d / ("out_" + tag), err = d / ("err_" + tag);
  const std::string cmd =
      std::string(CHUTE_BINARY) + " " + args + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  Result r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}
bool has(const std::string& s, const std::string& sub) {
  return s.find(sub) != std::string::npos;
}
} // namespace

TEST_CASE("predict --json: keys and status", "[continuum][cli]") {
  const Result r = run_chute("predict --calib paper --holdup 6 --angle-deg 25 --json");
  REQUIRE(r.rc == 0);
  for (const char* k : {"\"status\": \"steady\"", "\"V_L\":", "\"V_b\":", "\"V_w\":", "\"Fr_b\":",
                        "\"Fr_w\":", "\"mu_b\":", "\"mu_w\":", "\"lambda\":",
                        "\"relaxation_time\":", "\"notes\":", "hydrostatic default"})
    CHECK(has(r.out, k));
  CHECK_FALSE(has(r.out, "limiting_angle_deg"));

  const Result run = run_chute("predict --calib paper --holdup 6 --angle-deg 40 --json");
  REQUIRE(run.rc == 0);
  CHECK(has(run.out, "\"status\": \"runaway\""));
  CHECK(has(run.out, "\"limiting_angle_deg\": 34.2"));
  CHECK(has(run.out, "\"V_L\": null"));

  const Result stop = run_chute("predict --calib paper --holdup 6 --angle-deg 10 --json");
  CHECK(has(stop.out, "\"status\": \"arrested\""));

  const Result per =
      run_chute("predict --calib paper --holdup 6 --angle-deg 25 --width periodic --json");
  REQUIRE(per.rc == 0);
  CHECK(has(per.out, "\"width\": \"periodic\""));
  CHECK(has(per.out, "\"mu_w\": null"));
  CHECK(has(per.out, "\"lambda\": 0,"));

  const Result tr =
      run_chute("predict --calib paper --holdup 6 --angle-deg 25 --model transverse --json");
  REQUIRE(tr.rc == 0);
  CHECK(has(tr.out, "\"model\": \"transverse\""));
  CHECK(has(tr.out, "\"profile\": {\"y\": ["));
}

TEST_CASE("predict with a calibration file: defaults used are stated", "[continuum][cli]") {
  const auto path = tmp_dir() / ("calib_" + std::to_string(getpid()) + ".toml");
  std::ofstream(path) << "format = \"chute-calibration\"\nformat_version = 1\n"
                         "[friction]\nmu_min = 0.22\nfr0 = 5.46\nmu_sat = 0.593\n";
  const Result r =
      run_chute("predict --calib " + path.string() + " --holdup 6 --angle-deg 25 --json");
  REQUIRE(r.rc == 0);
  CHECK(has(r.out, "boundary_velocity: absent"));
  CHECK(has(r.out, "wall_load: hydrostatic default"));
  // Same closures as the paper set: the same V_L.
  const Result p = run_chute("predict --calib paper --holdup 6 --angle-deg 25 --json");
  const auto v = [](const std::string& s) { return s.substr(s.find("\"V_L\""), 30); };
  CHECK(v(r.out) == v(p.out));
  std::filesystem::remove(path);
}

TEST_CASE("predict: bad input exits 2 naming the key and range", "[continuum][cli]") {
  Result r = run_chute("predict --calib paper --holdup -1 --angle-deg 25");
  CHECK(r.rc == 2);
  CHECK(has(r.err, "holdup"));
  CHECK(has(r.err, "(0, 1e6]"));
  r = run_chute("predict --calib paper --holdup 6 --angle-deg 95");
  CHECK(r.rc == 2);
  CHECK(has(r.err, "(-90, 90)"));
  r = run_chute("predict --calib paper --holdup 6 --angle-deg 25 --width wide");
  CHECK(r.rc == 2);
  CHECK(has(r.err, "--width"));
  r = run_chute("predict --calib /nonexistent.toml --holdup 6 --angle-deg 25");
  CHECK(r.rc == 2);
  CHECK(has(r.err, "no such file"));
  r = run_chute("predict --calib paper --holdup 6");
  CHECK(r.rc == 2);
  CHECK(has(r.err, "--angle-deg"));
  r = run_chute("predict --calib paper --holdup-grid 4:12 --angle-grid-deg 20:30:3");
  CHECK(r.rc == 2);
  CHECK(has(r.err, "a:b:n"));
  r = run_chute("predict --calib paper --holdup 6 --angle-deg 25 --model kinetic");
  CHECK(r.rc == 2);
  r = run_chute(
      "predict --calib paper --holdup 6 --angle-deg 25 --width periodic --model transverse");
  CHECK(r.rc == 2);
  CHECK(has(r.err, "side walls"));
  CHECK(run_chute("predict --help").rc == 0);
  CHECK(run_chute("compare --help").rc == 0);
}

TEST_CASE("predict grid: table, phase map and JSON", "[continuum][cli]") {
  const Result r = run_chute("predict --calib paper --holdup-grid 4:12:3 --angle-grid-deg 10:40:7");
  REQUIRE(r.rc == 0);
  CHECK(has(r.out, "phase map"));
  CHECK(has(r.out, "H       4 | ASSSSRR"));
  CHECK(has(r.out, "H      12 | AASSSSR"));
  const Result j =
      run_chute("predict --calib paper --holdup-grid 4:12:3 --angle-grid-deg 10:40:7 --json");
  REQUIRE(j.rc == 0);
  size_t count = 0;
  for (size_t pos = 0; (pos = j.out.find("\"status\":", pos)) != std::string::npos; ++pos) ++count;
  CHECK(count == 21);
  CHECK(has(j.out, "\"limiting_angle_deg\": [33.0"));
}

TEST_CASE("compare on synthetic run files: pass, fail, skip, exit codes", "[continuum][cli]") {
  const Calibration c = paper_calibration();
  const auto d = tmp_dir() / ("runs_" + std::to_string(getpid()));
  std::filesystem::create_directories(d);
  auto make = [&](const std::string& name, double h, double a, double factor, bool steady) {
    const Prediction p = predict_lumped(c, {h, rad(a), 68.0});
    chute::runfile::RunSummary s;
    s.state = steady ? "steady" : "finished";
    s.steady = steady;
    s.regime = steady ? "SR" : "not steady";
    s.holdup = h;
    s.angle_deg = a;
    s.width = 68.0;
    s.scalars["V_L"] = {factor * p.V_L, 0.1};
    s.scalars["V_b"] = {p.V_b, 0.1};
    s.scalars["mu_b"] = {p.mu_b, 0.01};
    const Prediction t = predict_transverse(c, {h, rad(a), 68.0});
    s.profiles["y"] = t.y;
    s.profiles["vx_y"] = t.vx_y;
    const std::string path = (d / name).string();
    chute::runfile::write_run_summary_file(path, s);
    return path;
  };
  const std::string good = make("good.h5", 6.0, 25.0, 1.0, true);
  const std::string good2 = make("good2.h5", 8.0, 23.0, 1.0, true);
  const std::string bad = make("bad.h5", 6.0, 25.0, 1.4, true);
  const std::string unsteady = make("unsteady.h5", 6.0, 25.0, 1.0, false);

  Result r = run_chute("compare --calib paper " + good + " " + good2 + " " + unsteady + " --json");
  CHECK(r.rc == 0);
  CHECK(has(r.out, "\"passed\": 2"));
  CHECK(has(r.out, "\"skipped\": 1"));
  CHECK(has(r.out, "\"profile_vx_y\""));
  r = run_chute("compare --calib paper " + good + " " + bad);
  CHECK(r.rc == 1);
  CHECK(has(r.out, "fail"));
  CHECK(has(r.out, "1 failed"));
  r = run_chute("compare --calib paper " + bad + " --tolerance 0.5");
  CHECK(r.rc == 0);
  r = run_chute("compare --calib paper " + unsteady);
  CHECK(r.rc == 1); // nothing to compare is not a pass
  CHECK(has(r.err, "no steady run"));
  r = run_chute("compare --calib paper " + good + " --tolerance -1");
  CHECK(r.rc == 2);
  CHECK(has(r.err, "--tolerance"));
  r = run_chute("compare --calib paper /nonexistent.h5");
  CHECK(r.rc == 2);
}
