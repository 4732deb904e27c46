// `chute calibrate rheology` as a child process (CHUTE_BINARY): exit codes 0 / 1 / 2, the
// report, and the calibration file, read back by the transverse model (`chute predict`).
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <toml++/toml.h>

#include "rheology_synthetic.hpp"
#include "synthetic.hpp"

using namespace chute::calibration;
using namespace chute::calibration::testing;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

struct Run {
  int rc = -1;
  std::string out, err;
};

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
  std::ifstream in(err);
  std::ostringstream os;
  os << in.rdbuf();
  r.err = os.str();
  return r;
}

std::string q(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

/// One inertial number everywhere (vx linear in z, uniform pressure): I0 cannot be seen.
FieldsFile uniform_shear() {
  FieldsFile f;
  for (const char* n : {"phi", "vx", "vy", "vz", "stress_xx", "stress_yy", "stress_zz", "stress_xy",
                        "stress_xz", "stress_yz"})
    f.maps[n].assign(f.n_y * f.n_z, 0.0);
  for (std::size_t k = 0; k < f.n_z; ++k)
    for (std::size_t j = 0; j < f.n_y; ++j) {
      const std::size_t c = k * f.n_y + j;
      f.maps["phi"][c] = 0.6;
      f.maps["vx"][c] = 0.1 * f.z(k);
      for (const char* n : {"stress_xx", "stress_yy", "stress_zz"}) f.maps[n][c] = 1.0;
      f.maps["stress_xz"][c] = -0.4;
    }
  return f;
}

} // namespace

TEST_CASE("CLI: calibrate rheology on fields of known truth", "[calibration][rheology][cli]") {
  const auto dir = temp_dir("rheology_cli");
  const RheologyTruth truth;
  const auto good = dir / "truth.h5", bare = dir / "bare.h5", out = dir / "rheology.toml";
  write_fields_file(good.string(), sheared_layer(truth));
  FieldsFile b = sheared_layer(truth);
  for (const char* n : {"stress_xx", "stress_yy", "stress_zz", "stress_xy", "stress_xz",
                        "stress_yz", "stress_yx", "stress_zx", "stress_zy"})
    b.maps.erase(n);
  write_fields_file(bare.string(), b);

  SECTION("text report, the file, and the transverse model reads it") {
    const Run r = chute_cmd("calibrate rheology " + q(good) + " " + q(bare) + " -o " + q(out), dir);
    INFO(r.out << r.err);
    REQUIRE(r.rc == 0);
    for (const char* s :
         {"mu(I) = mu_s + (mu_2 - mu_s) / (1 + I0/I)", "transverse model default (Jop et al. 2006)",
          "0.279", "phi_max", "core", "walls (y < 3 or y > W - 3)", "dilute (phi < 0.3)",
          "skipped (1)", "no stress_xx", "wrote"})
      CHECK_THAT(r.out, Contains(s));
    const auto t = toml::parse_file(out.string());
    CHECK(t["format"].value<std::string>() == "chute-calibration");
    const auto* rh = t["rheology"].as_table();
    REQUIRE(rh != nullptr);
    CHECK(rh->size() == 3); // only the keys the reader accepts
    CHECK_THAT(*(*rh)["mu_s"].value<double>(), WithinAbs(truth.mu_s, 2e-4));
    CHECK_THAT(*(*rh)["mu_2"].value<double>(), WithinAbs(truth.mu_2, 2e-4));
    CHECK_THAT(*(*rh)["i0"].value<double>(), WithinRel(truth.i0, 2e-3));

    const Run p = chute_cmd("predict --calib " + q(out) +
                                " --model transverse --holdup 6 --angle-deg 25 --width 20",
                            dir);
    INFO(p.out << p.err);
    CHECK(p.rc == 0);
    CHECK_THAT(p.out, !Contains("rheology: default"));
    const Run d = chute_cmd("predict --calib paper --model transverse --holdup 6 --angle-deg 25 "
                            "--width 20",
                            dir);
    CHECK_THAT(d.out, Contains("rheology: default")); // the check above can fail
  }
  SECTION("--json: the documented keys") {
    const Run r = chute_cmd("calibrate rheology " + q(good) + " -o " + q(out) + " --json", dir);
    INFO(r.err);
    REQUIRE(r.rc == 0);
    for (const char* k : {"mu_fit", "phi_fit", "mu_s", "mu_2", "i0", "i0_stderr", "phi_max",
                          "defaults", "selection", "regions", "rms_relative",
                          "median_misalignment_deg", "skipped", "writable", "written"})
      CHECK_THAT(r.out, Contains(std::string("\"") + k + "\":"));
    CHECK_THAT(r.out, Contains("\"writable\":true"));
    CHECK_THAT(r.out, !Contains("\"residuals\":[0")); // per-cell residuals are left out
  }
  SECTION("no usable run: exit 2, naming the reason") {
    const Run r = chute_cmd("calibrate rheology " + q(bare) + " -o " + q(out), dir);
    CHECK(r.rc == 2);
    CHECK_THAT(r.err, Contains("no usable run"));
    CHECK_THAT(r.err, Contains("stress_xx"));
    CHECK_FALSE(std::filesystem::exists(out));
  }
  SECTION("a misshapen map: exit 2, naming it") {
    FieldsFile f = sheared_layer(truth);
    f.maps["vz"].resize(f.n_y * (f.n_z - 2));
    write_fields_file((dir / "mis.h5").string(), f);
    const Run r = chute_cmd("calibrate rheology " + q(dir / "mis.h5") + " -o " + q(out), dir);
    CHECK(r.rc == 2);
    CHECK_THAT(r.err, Contains("/fields/vz"));
  }
  SECTION("bad options: exit 2") {
    CHECK(chute_cmd("calibrate rheology " + q(good) + " -o " + q(out) + " --phi-min 1.5", dir).rc ==
          2);
    CHECK(
        chute_cmd("calibrate rheology " + q(good) + " -o " + q(out) + " --i-range 1,0.1", dir).rc ==
        2);
    CHECK(chute_cmd("calibrate rheology " + q(good), dir).rc == 2); // -o is required
    CHECK(chute_cmd("calibrate rheology --help", dir).rc == 0);
  }
  SECTION("one inertial number everywhere: not identifiable, exit 1, nothing written") {
    write_fields_file((dir / "flat.h5").string(), uniform_shear());
    const Run r = chute_cmd("calibrate rheology " + q(dir / "flat.h5") + " -o " + q(out), dir);
    CHECK(r.rc == 1);
    CHECK_THAT(r.out, Contains("not identifiable"));
    CHECK_THAT(r.err, Contains("not written"));
    CHECK_FALSE(std::filesystem::exists(out));
  }
  std::filesystem::remove_all(dir);
}
