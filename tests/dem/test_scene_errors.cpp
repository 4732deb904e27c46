// Bad scenes are refused before anything runs, with the key, the value and the allowed range.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "chute/common/error.hpp"
#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/scene.hpp"

using namespace chute;
using Catch::Matchers::Contains;

namespace {
std::string error_of(const std::vector<std::string>& sets) {
  try {
    auto s = dem::default_scene(sets);
    dem::derive_contacts(s);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
} // namespace

TEST_CASE("the default scene is the paper's and records every key", "[dem][scene][sanitize]") {
  const auto s = dem::default_scene();
  CHECK(s.length == 20);
  CHECK(s.width == 68);
  CHECK(s.holdup == 6);
  CHECK(s.angle_deg() == Approx(27));
  CHECK(s.grain.restitution == 0.972);
  CHECK(s.wall.friction == 0.593);
  CHECK(s.grain_count() == 15584); // 6 H L W / pi
  CHECK_THAT(s.toml_text, Contains("steps_per_collision") && Contains("max_overlap"));
  // The recorded text is itself a valid scene that reproduces the same scene.
  const auto again = dem::parse_scene(s.toml_text, "recorded");
  CHECK(again.toml_text == s.toml_text);
}

TEST_CASE("unknown keys are refused, naming the key and the known ones", "[dem][scene][sanitize]") {
  CHECK_THAT(error_of({"grain.restitutoin=0.9"}), Contains("grain.restitutoin") && Contains("grain.restitution"));
}

TEST_CASE("unknown keys in a file are refused", "[dem][scene][sanitize]") {
  CHECK_THROWS_WITH(dem::parse_scene("[geometry]\nlenght = 3\n", "f.toml"),
                    Contains("unknown key 'geometry.lenght'"));
  CHECK_THROWS_WITH(dem::parse_scene("[lid]\nheight = 3\n", "f.toml"), Contains("unknown section [lid]"));
}

TEST_CASE("wrong types are refused", "[dem][scene][sanitize]") {
  CHECK_THAT(error_of({"geometry.length=\"long\""}), Contains("geometry.length") && Contains("wrong type"));
  CHECK_THAT(error_of({"run.seed=1.5"}), Contains("run.seed") && Contains("integer"));
  CHECK_THAT(error_of({"contact.calibrate_discrete=3"}), Contains("true or false"));
}

TEST_CASE("values out of range are refused with the allowed range", "[dem][scene][sanitize]") {
  CHECK_THAT(error_of({"grain.restitution=0"}), Contains("grain.restitution = 0") && Contains("(0, 1]"));
  CHECK_THAT(error_of({"wall.restitution=1.5"}), Contains("wall.restitution = 1.5") && Contains("(0, 1]"));
  CHECK_THAT(error_of({"grain.friction=-0.1"}), Contains("grain.friction = -0.1") && Contains("[0, 100]"));
  CHECK_THAT(error_of({"geometry.angle_deg=90"}), Contains("geometry.angle_deg = 90") && Contains("(-90, 90)"));
  CHECK_THAT(error_of({"geometry.angle_deg=-95"}), Contains("(-90, 90)"));
  CHECK_THAT(error_of({"geometry.holdup=nan"}), Contains("geometry.holdup = nan"));
  CHECK_THAT(error_of({"geometry.width=\"closed\""}), Contains("\"periodic\""));
  CHECK_THAT(error_of({"output.diagnostics=[\"fields\", \"magic\"]"}), Contains("\"magic\""));
  CHECK_THAT(error_of({"contact.near_skin=0.3"}),
             Contains("contact.near_skin = 0.3") && Contains("contact.skin = 0.2"));
  CHECK_THAT(error_of({"contact.near_skin=-0.01"}), Contains("contact.near_skin = -0.01"));
  CHECK(error_of({"contact.near_skin=0.2"}).empty());
}

TEST_CASE("a time step above the stability limit is refused", "[dem][scene][sanitize]") {
  CHECK_THAT(error_of({"contact.dt=0.01"}), Contains("contact.dt = 0.01") && Contains("t_c,min/5"));
  CHECK_THAT(error_of({"contact.steps_per_collision=2"}), Contains("contact.steps_per_collision = 2"));
  CHECK(error_of({"contact.dt=1e-4"}).empty());
}

TEST_CASE("over-damped expert constants are refused", "[dem][scene][sanitize]") {
  CHECK_THAT(error_of({"grain.gamma_n=1e6"}), Contains("grain.gamma_n") && Contains("underdamped"));
}

TEST_CASE("syntax errors name the file, line and column", "[dem][scene][sanitize]") {
  CHECK_THROWS_WITH(dem::parse_scene("[geometry]\nlength = = 3\n", "bad.toml"),
                    Contains("bad.toml:2"));
}

TEST_CASE("expert keys set the LAMMPS-convention constants directly", "[dem][scene][sanitize]") {
  const auto d = dem::derive_contacts(dem::default_scene(
      {"grain.kt_over_kn=0.2857142857", "grain.gamma_n=50", "grain.gamma_t=0", "wall.gamma_n=40"}));
  CHECK(d.grain.kt == Approx(2e5 * 0.2857142857));
  CHECK(d.grain.gamma_n == 50);
  CHECK(d.grain.normal_source == "expert gamma_n");
  CHECK(d.grain.tangential_source == "expert kt_over_kn");
  CHECK(d.wall.gamma_n == 40);
  CHECK(d.wall.tangential_source == "beta_0+discrete");
}

TEST_CASE("a seeded mutation fuzzer over scene files finds no crash or unhandled exception",
          "[dem][scene][fuzz][sanitize]") {
  const std::string base = dem::default_scene_text();
  std::mt19937_64 rng(2026);
  auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  const std::vector<std::string> junk = {
      "nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "-1", "0", "\"text\"", "[1, 2]",
      "{a = 1}", "true", "9223372036854775807", "-9223372036854775808", "1979-05-27",
      "[geometry]", "\"periodic\"", "= =", "\x01\xff\xfe", "'''", "[[x]]", "\\u0000"};
  const std::vector<std::string> keys = {"geometry.length", "geometry.width", "geometry.holdup",
      "geometry.angle_deg", "grain.restitution", "grain.friction", "wall.restitution",
      "contact.stiffness", "contact.steps_per_collision", "contact.dt", "run.seed",
      "run.duration", "output.diagnostics", "bogus.key", "grain.bogus", "contact.skin",
      "contact.near_skin"};
  int accepted = 0, refused = 0;
  for (int k = 0; k < 10000; ++k) {
    std::string text = base;
    std::vector<std::string> sets;
    const int kind = static_cast<int>(pick(6));
    if (kind == 0) text = text.substr(0, pick(text.size() + 1)); // truncation
    if (kind == 1) // binary junk spliced in
      for (int b = 0; b < 1 + static_cast<int>(pick(8)); ++b)
        text.insert(pick(text.size() + 1), 1, static_cast<char>(pick(256)));
    if (kind == 2) { // a value replaced by junk in place
      const auto eq = text.find('=', pick(text.size()));
      if (eq != std::string::npos) {
        const auto end = text.find('\n', eq);
        text.replace(eq + 1, end == std::string::npos ? std::string::npos : end - eq - 1,
                     " " + junk[pick(junk.size())]);
      }
    }
    if (kind == 3) sets.push_back(keys[pick(keys.size())] + "=" + junk[pick(junk.size())]);
    if (kind == 4) text.erase(pick(text.size()), pick(40)); // a deletion
    if (kind == 5) text += "\n" + junk[pick(junk.size())] + " = " + junk[pick(junk.size())] + "\n";
    if (std::getenv("CHUTE_FUZZ_DUMP")) { // reproduce a finding: the mutant that crashed
      std::FILE* f = std::fopen(std::getenv("CHUTE_FUZZ_DUMP"), "wb");
      std::fwrite(text.data(), 1, text.size(), f);
      for (auto& x : sets) std::fprintf(f, "\n#SET %s", x.c_str());
      std::fclose(f);
    }
    try {
      auto s = dem::parse_scene(text, "mutant", sets);
      if (k % 50 == 0) dem::derive_contacts(s); // the derived constants survive too
      ++accepted;
    } catch (const InputError&) {
      ++refused;
    }
    // Anything else (std::exception or a crash) fails the test by escaping.
  }
  INFO("accepted " << accepted << ", refused " << refused);
  CHECK(accepted + refused == 10000);
  CHECK(refused > 1000);
  CHECK(accepted > 100);
}

TEST_CASE("a cross-section grid of too many cells is refused at parsing, naming the key",
          "[dem][scene][sanitize]") {
  // width 68 / 1e-300 cells across: once accepted, then "cannot create std::vector larger than
  // max_size()" in the run (the count overflowed size_t).
  const std::string dy = error_of({"output.field_dy=1e-300"});
  CHECK_THAT(dy, Contains("output.field_dy = 1e-300") && Contains("at most 5e+07 cells") &&
                     Contains("gives 2.72e+304"));
  // 68 / 0.5 = 136 across, 40 / 1e-5 = 4e6 up: 5.44e8 cells, the z spacing named.
  const std::string dz = error_of({"output.field_dz=1e-5"});
  CHECK_THAT(dz, Contains("output.field_dz = 1e-05") && Contains("gives 5.44e+08"));
  // Both fine alone, too many together: 68 / 0.01 x 40 / 0.001 = 2.72e8.
  CHECK_THAT(error_of({"output.field_dy=0.01", "output.field_dz=0.001"}),
             Contains("output.field_dz = 0.001 (output.field_dy = 0.01)"));
  // At the cap and just under: accepted (68 / 0.068 = 1000 across, 40 / 0.0008 = 5e4 up).
  CHECK(error_of({"output.field_dy=0.068", "output.field_dz=0.0008"}).empty());
  CHECK_THAT(error_of({"output.field_dy=0.068", "output.field_dz=0.00079"}),
             Contains("output.field_dz"));
}

TEST_CASE("a discrete calibration that misses its target by more than 1e-6 is refused",
          "[dem][scene][contacts][sanitize]") {
  // The control: the paper's targets are met to 1e-6 by the tuned contacts.
  const auto d = dem::derive_contacts(dem::default_scene());
  CHECK(std::fabs(d.grain.e_measured - 0.972) <= dem::kCalibrationTolerance);
  CHECK(std::fabs(d.grain.beta_measured - d.grain.beta_target) <= dem::kCalibrationTolerance);
  CHECK(std::fabs(d.wall.e_measured - d.wall.e_target) <= dem::kCalibrationTolerance);
  CHECK(std::fabs(d.wall.beta_measured - d.wall.beta_target) <= dem::kCalibrationTolerance);
  // A tangential dashpot this strong cannot give beta_0 = 0.9 at any k_t (the secant ended at
  // k_t = 0, beta = -0.028): it passed silently before.
  CHECK_THAT(error_of({"grain.gamma_t=200", "grain.tangential_restitution=0.9"}),
             Contains("grain.tangential_restitution = 0.9 is out of range") &&
                 Contains("reaches within 1e-06") && Contains("ended at -0.0277") &&
                 Contains("contact.calibrate_discrete = false"));
  // e_n = 0.001 at 5 steps per collision: the secant ended at gamma_n = 0, e_n = 0.99999.
  CHECK_THAT(error_of({"contact.steps_per_collision=5", "wall.restitution=0.001"}),
             Contains("wall.restitution = 0.001 is out of range") && Contains("gamma_n = 0"));
  // Untuned, the same scenes are taken as they are (closed forms, O(dt/t_c) off the targets).
  CHECK(error_of({"grain.gamma_t=200", "grain.tangential_restitution=0.9",
                  "contact.calibrate_discrete=false"})
            .empty());
}
