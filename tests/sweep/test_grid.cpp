// Grid parsing, expansion order, run ids and validation messages (chute/sweep/grid.hpp).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "chute/common/error.hpp"
#include "chute/dem/units.hpp"
#include "chute/sweep/grid.hpp"
#include "sweep_test_support.hpp"

using namespace chute;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinRel;

namespace {
const std::string kBase = R"(
[base.geometry]
length = 6.0
width = 6.0
holdup = 2.0
[base.run]
duration = 0.2
threads = 1
)";

std::string message_of(const std::string& grid) {
  try {
    sweep::expand(sweep::parse_grid(grid, "g.toml"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}
} // namespace

TEST_CASE("grid: every combination, keys in file order, last key fastest", "[sweep][grid]") {
  // holdup is written before angle_deg although it sorts after it: file order wins.
  const std::string text = kBase + R"(
[vary]
"geometry.holdup" = [4, 6, 8]
"geometry.angle_deg" = [20, 25.5, 30]
)";
  const sweep::Grid g = sweep::parse_grid(text, "/tmp/h_theta.toml");
  REQUIRE(g.name == "h_theta");
  REQUIRE(g.axes.size() == 2);
  CHECK(g.axes[0].key == "geometry.holdup");
  CHECK(g.axes[1].key == "geometry.angle_deg");
  REQUIRE(g.size() == 9);
  const auto combos = sweep::combinations(g);
  REQUIRE(combos.size() == 9);
  CHECK(combos[0].id == "r0000_holdup-4_angle_deg-20");
  CHECK(combos[1].id == "r0001_holdup-4_angle_deg-25.5");
  CHECK(combos[3].id == "r0003_holdup-6_angle_deg-20");
  CHECK(combos[8].id == "r0008_holdup-8_angle_deg-30");
  const auto runs = sweep::expand(g);
  REQUIRE(runs.size() == 9);
  for (std::size_t i = 0; i < 9; ++i) {
    const double h[] = {4, 6, 8};
    const double a[] = {20, 25.5, 30};
    CHECK(runs[i].scene.holdup == h[i / 3]);
    CHECK_THAT(runs[i].scene.angle_deg(), WithinRel(a[i % 3], 1e-12));
    CHECK(runs[i].scene.length == 6.0); // from the base
  }
  // The run's scene file names the grid and the combination, then holds the full scene.
  CHECK_THAT(runs[5].scene_file_text, Contains("run r0005_holdup-6_angle_deg-30 (6 of 9)"));
  CHECK_THAT(runs[5].scene_file_text, Contains("#   geometry.holdup = 6"));
  const dem::Scene back = dem::parse_scene(runs[5].scene_file_text, "back");
  CHECK(back.holdup == 6.0);
  CHECK_THAT(back.angle_deg(), WithinRel(30.0, 1e-12));
}

TEST_CASE("grid: nested [vary.section] tables and shared leaf names", "[sweep][grid]") {
  const std::string text = kBase + R"(
[vary.grain]
friction = [0.1, 0.33]
[vary.wall]
friction = [0.5]
)";
  const sweep::Grid g = sweep::parse_grid(text, "g.toml");
  REQUIRE(g.axes.size() == 2);
  CHECK(g.axes[0].key == "grain.friction");
  const auto combos = sweep::combinations(g);
  CHECK(combos[1].id == "r0001_grain_friction-0.33_wall_friction-0.5");
  const auto runs = sweep::expand(g);
  CHECK(runs[1].scene.grain.friction == 0.33);
  CHECK(runs[1].scene.wall.friction == 0.5);
}

TEST_CASE("grid: text values and booleans", "[sweep][grid]") {
  const std::string text = kBase + R"(
[vary]
"geometry.width" = [6, "periodic"]
"contact.limit_damping" = [true, false]
)";
  const sweep::Grid g = sweep::parse_grid(text, "g.toml");
  CHECK(g.axes[0].values[1].text == "periodic");
  CHECK_FALSE(g.axes[0].values[1].numeric);
  CHECK(g.axes[1].values[0].numeric);
  CHECK(g.axes[1].values[1].number == 0.0);
  const auto runs = sweep::expand(g);
  REQUIRE(runs.size() == 4);
  CHECK(runs[2].combination.id == "r0002_width-periodic_limit_damping-true");
  CHECK(runs[2].scene.periodic_y);
  CHECK_FALSE(runs[1].scene.limit_damping);
}

TEST_CASE("grid: a bad value names the key, the value, the range and the run",
          "[sweep][grid][errors]") {
  const std::string m = message_of(kBase + R"(
[vary]
"geometry.holdup" = [4, -1]
"geometry.angle_deg" = [20, 30]
)");
  CHECK_THAT(m, Contains("geometry.holdup = -1"));
  CHECK_THAT(m, Contains("(0, 10000]"));
  CHECK_THAT(m, Contains("r0002_holdup--1_angle_deg-20"));
  CHECK_THAT(m, Contains("geometry.angle_deg = 20"));
  CHECK_THAT(m, Contains("2 of 4 combinations are invalid"));

  const std::string a = message_of(kBase + "[vary]\n\"geometry.angle_deg\" = [20, 95]\n");
  CHECK_THAT(a, Contains("geometry.angle_deg = 95"));
  CHECK_THAT(a, Contains("(-90, 90)"));
  CHECK_THAT(a, Contains("r0001"));

  const std::string t = message_of(kBase + "[vary]\n\"run.mode\" = [\"duration\", \"forever\"]\n");
  CHECK_THAT(t, Contains("run.mode"));
  CHECK_THAT(t, Contains("forever"));
  CHECK_THAT(t, Contains("\"until_steady\""));
}

TEST_CASE("grid: structural errors are refused", "[sweep][grid][errors]") {
  CHECK_THAT(message_of(kBase + "[vary]\n\"geometry.colour\" = [1, 2]\n"),
             Contains("'geometry.colour' is not a scene key"));
  CHECK_THAT(message_of(kBase + "[vary]\n\"geometry.colour\" = [1, 2]\n"),
             Contains("geometry.holdup"));
  CHECK_THAT(message_of(kBase + "[vary]\n\"geometry.holdup\" = []\n"), Contains("empty list"));
  CHECK_THAT(message_of(kBase + "[vary]\n\"geometry.holdup\" = [4, 6, 4.0]\n"), Contains("twice"));
  CHECK_THAT(message_of(kBase + "[vary]\n\"geometry.holdup\" = 4\n"), Contains("list of values"));
  CHECK_THAT(message_of(kBase), Contains("no [vary] table"));
  CHECK_THAT(message_of(kBase + "[vary]\n"), Contains("[vary] is empty"));
  CHECK_THAT(message_of("runs = 3\n" + kBase + "[vary]\n\"geometry.holdup\" = [4]\n"),
             Contains("unknown grid key 'runs'"));
  CHECK_THAT(message_of("base = 3\n[vary]\n\"geometry.holdup\" = [4]\n"),
             Contains("must be a scene file name"));
  CHECK_THAT(message_of("base = \"/nonexistent/scene.toml\"\n[vary]\n\"geometry.holdup\" = [4]\n"),
             Contains("cannot open base scene file"));
  CHECK_THAT(message_of("[vary\n"), Contains("TOML syntax error"));
  // The base itself is checked as part of every combination.
  CHECK_THAT(message_of("[base.geometry]\nlength = -3\n[vary]\n\"geometry.holdup\" = [4]\n"),
             Contains("geometry.length = -3"));
}

TEST_CASE("grid: the vary values override the base's", "[sweep][grid]") {
  const std::string text = kBase + "[vary]\n\"geometry.holdup\" = [3]\n";
  const sweep::Grid g = sweep::parse_grid(text, "g.toml");
  REQUIRE(g.overridden.size() == 1);
  CHECK(g.overridden[0] == "geometry.holdup");
  CHECK(sweep::expand(g)[0].scene.holdup == 3.0);
}

TEST_CASE("grid: a base file is relative to the grid file; the default is the embedded scene",
          "[sweep][grid]") {
  const auto dir = test::sweep_scratch("grid_base");
  {
    std::ofstream(dir / "scene.toml") << "[geometry]\nlength = 6.0\nwidth = 7.0\nholdup = 1.5\n";
    std::ofstream(dir / "g.toml") << "base = \"scene.toml\"\nname = \"mine\"\n[vary]\n"
                                  << "\"geometry.angle_deg\" = [22]\n";
  }
  const sweep::Grid g = sweep::load_grid_file((dir / "g.toml").string());
  CHECK(g.name == "mine");
  const auto runs = sweep::expand(g);
  CHECK(runs[0].scene.width == 7.0);
  CHECK(runs[0].scene.holdup == 1.5);

  const sweep::Grid d = sweep::parse_grid("[vary]\n\"geometry.angle_deg\" = [22]\n", "d.toml");
  CHECK(d.base_origin == "<embedded default>");
  CHECK(sweep::expand(d)[0].scene.width == 68.0);
}

TEST_CASE("grid: the example grid in scenes/sweeps is valid", "[sweep][grid]") {
  const sweep::Grid g =
      sweep::load_grid_file(std::string(CHUTE_SOURCE_DIR) + "/scenes/sweeps/example_grid.toml");
  CHECK(g.name == "h_theta");
  const auto runs = sweep::expand(g);
  REQUIRE(runs.size() == 40);
  CHECK(runs.front().combination.id == "r0000_holdup-4_angle_deg-15");
  CHECK(runs.back().combination.id == "r0039_holdup-12_angle_deg-50");
  CHECK(runs.back().scene.mode == "until_steady");
  CHECK(runs.back().scene.width == 68.0);
}

TEST_CASE("grid: a [stiffen] ladder is an increasing list of stiffnesses", "[sweep][grid]") {
  const std::string vary = "[vary]\n\"geometry.angle_deg\" = [20]\n";
  const auto g =
      sweep::parse_grid(kBase + "[stiffen]\nladder = [2e4, 5e4, 1e5]\n" + vary, "g.toml");
  CHECK(g.stiffen_ladder == std::vector<double>{2e4, 5e4, 1e5});
  CHECK(sweep::parse_grid(kBase + vary, "g.toml").stiffen_ladder.empty());
  CHECK_THAT(message_of(kBase + "[stiffen]\nladder = [5e4, 2e4]\n" + vary),
             Contains("ladder must increase; value 2 = 20000.0 follows 50000"));
  CHECK_THAT(message_of(kBase + "[stiffen]\nladder = [2e4, \"x\"]\n" + vary),
             Contains("ladder value 2 = 'x' must be a number in (0, 1e10]"));
  CHECK_THAT(message_of(kBase + "[stiffen]\nladder = []\n" + vary), Contains("non-empty list"));
  CHECK_THAT(message_of(kBase + "[stiffen]\nladdr = [2e4]\n" + vary),
             Contains("unknown key 'laddr' in [stiffen]"));
  CHECK_THAT(message_of("stiffen = 3\n" + kBase + vary), Contains("must be a table [stiffen]"));
}

TEST_CASE("grid: the campaign grids in scenes/campaign are valid", "[sweep][grid]") {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(CHUTE_SOURCE_DIR "/scenes/campaign")) {
    if (e.path().extension() != ".toml") continue;
    INFO(e.path());
    const auto g = sweep::load_grid_file(e.path().string());
    CHECK(sweep::expand(g).size() == g.size());
    // The grids from rest climb the ladder; the cost and softening grids measure a setting.
    const std::string stem = e.path().stem().string();
    if (stem.find('_') == std::string::npos || stem.rfind("H6_seeds", 0) == 0 ||
        stem.rfind("H6_cont", 0) == 0)
      CHECK_FALSE(g.stiffen_ladder.empty());
    else
      CHECK(g.stiffen_ladder.empty());
    ++n;
  }
  CHECK(n >= 1);
}

TEST_CASE("grid: engine, [lammps] and an engine axis", "[sweep][grid][lammps]") {
  // The embedded default has contact.limit_damping = true and "fields": the first is a
  // difference LAMMPS cannot express, refused unless accepted by name.
  const std::string vary = "\n[vary]\n\"geometry.holdup\" = [2, 3]\n";
  CHECK_THAT(message_of("engine = \"lammps\"\n" + kBase + vary),
             Contains("contact.limit_damping") && Contains("accept = [\"wall_limit_damping\"]"));
  const std::string damped =
      "engine = \"lammps\"\n" + kBase + "[base.contact]\nlimit_damping = false\n";
  const sweep::Grid g = sweep::parse_grid(damped + "[lammps]\nranks = 4\n" + vary, "g.toml");
  CHECK(g.engine == "lammps");
  CHECK(g.lammps_ranks == 4);
  const auto runs = sweep::expand(g);
  REQUIRE(runs.size() == 2);
  CHECK(sweep::engine_of(g, runs[0].combination) == "lammps");
  CHECK_THAT(runs[0].scene_file_text, Contains("engine = \"lammps\""));
  // Accepted by name, the default's wall damping difference passes.
  CHECK_NOTHROW(sweep::expand(sweep::parse_grid(
      "engine = \"lammps\"\n" + kBase + "[lammps]\naccept = [\"wall_limit_damping\"]\n" + vary,
      "g.toml")));
  // Per point: an "engine" axis, not a scene key, and not passed to the scene.
  const sweep::Grid mixed = sweep::parse_grid(
      kBase + "[base.contact]\nlimit_damping = false\n[vary]\nengine = [\"chute\", \"lammps\"]\n",
      "g.toml");
  const auto combos = sweep::combinations(mixed);
  REQUIRE(combos.size() == 2);
  CHECK(combos[1].id == "r0001_engine-lammps");
  CHECK(sweep::engine_of(mixed, combos[0]) == "chute");
  CHECK(sweep::engine_of(mixed, combos[1]) == "lammps");
  CHECK(sweep::overrides_of(mixed, combos[1]).empty());
  CHECK(sweep::expand(mixed).size() == 2);
  // Bad values name the key and what is allowed.
  CHECK_THAT(message_of("engine = \"gromacs\"\n" + kBase + vary),
             Contains("engine") && Contains("\"chute\", \"lammps\""));
  CHECK_THAT(message_of(damped + "[lammps]\nranks = 0\n" + vary),
             Contains("[lammps] ranks = 0") && Contains("[1, 100000]"));
  CHECK_THAT(message_of(damped + "[lammps]\nnodes = 2\n" + vary),
             Contains("unknown key 'nodes' in [lammps]"));
  CHECK_THAT(message_of(kBase + "[vary]\nengine = [\"chute\", \"fortran\"]\n"),
             Contains("[vary] \"engine\" value 2"));
  CHECK_THAT(message_of(damped + "[stiffen]\nladder = [1e5]\n" + vary),
             Contains("[stiffen]") && Contains("LAMMPS"));
  std::string until = damped;
  until.replace(until.find("threads = 1"), 11, "threads = 1\nmode = \"until_steady\"");
  CHECK_THAT(message_of(until + vary), Contains("run.mode"));
}
