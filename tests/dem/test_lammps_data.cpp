// LAMMPS data files (atom_style sphere): exact round trip, and malformed files refused with the
// line number and the problem.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "chute/common/error.hpp"
#include "chute/dem/lammps_data.hpp"
#include "chute/dem/units.hpp"

using namespace chute::dem;
using Catch::Matchers::Contains;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / name).string();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

const char* kGood = R"(title line
3 atoms
1 atom types
0 20 xlo xhi
0 68 ylo yhi
0 10 zlo zhi

Atoms # sphere

2 1 1.0 1.9098593171027440 1.5 2.5 0.5
1 1 2.0 1.0 3.0 4.0 1.0
3 1 1.0 1.9098593171027440 5 6 0.75 1 -2 0

Velocities

1 0.1 0.2 0.3
3 1 2 3 4 5 6
2 0 0 0
)";

} // namespace

TEST_CASE("lammps data: a hand-written sphere file is read as documented", "[lammps_data][sanitize]") {
  const std::string path = temp_path("chute_test_lammps_good.data");
  write_text(path, kGood);
  LammpsBox box;
  const Particles p = read_lammps_data(path, &box);
  REQUIRE(p.size() == 3);
  CHECK(box.xhi == 20.0);
  CHECK(box.yhi == 68.0);
  CHECK(box.zhi == 10.0);
  // Sorted by id; mass = density pi/6 d^3.
  CHECK(p.id[0] == 1);
  CHECK(p.id[1] == 2);
  CHECK(p.r[0] == 1.0);
  CHECK_THAT(p.m[0], Catch::Matchers::WithinRel(kPi / 6.0 * 8.0, 1e-14));
  CHECK_THAT(p.m[1], Catch::Matchers::WithinRel(1.0, 1e-14));
  CHECK_THAT(p.inv_i[1], Catch::Matchers::WithinRel(1.0 / (0.4 * 1.0 * 0.25), 1e-14));
  CHECK(p.x[1].x == 1.5);
  CHECK(p.v[0].z == 0.3);
  CHECK(p.w[0].x == 0.0);
  CHECK(p.v[1].x == 0.0); // a 4-column row: no spin
  CHECK(p.w[2].z == 6.0);
  CHECK(p.img_x[2] == 1);
  CHECK(p.img_y[2] == -2);
  std::remove(path.c_str());
}

TEST_CASE("lammps data: write then read gives back every number exactly", "[lammps_data][sanitize]") {
  Particles p;
  for (int i = 0; i < 50; ++i) {
    const double r = 0.5 + 0.01 * i;
    p.add(100 - i, Vec3{0.1 * i + 1.0 / 3.0, std::sqrt(2.0) * i, 0.5 + std::exp(-i)}, r,
          0.7 + i / 7.0, Vec3{std::sin(i), -1e-17 * i, 3.0 / (i + 1)});
    p.w.back() = Vec3{1.0 / (i + 3), 0.0, -std::cos(i)};
    p.img_x.back() = i % 3 - 1;
  }
  const LammpsBox box{0, 20, 0, 68, -1, 40};
  const std::string path = temp_path("chute_test_lammps_roundtrip.data");
  write_lammps_data(path, p, box);
  LammpsBox back_box;
  const Particles q = read_lammps_data(path, &back_box);
  REQUIRE(q.size() == p.size());
  CHECK(back_box.zlo == -1.0);
  CHECK(back_box.zhi == 40.0);
  for (std::size_t k = 0; k < q.size(); ++k) {
    const std::size_t i = p.size() - 1 - k; // ids were written descending, read back sorted
    CHECK(q.id[k] == p.id[i]);
    CHECK(q.x[k].x == p.x[i].x);
    CHECK(q.x[k].y == p.x[i].y);
    CHECK(q.x[k].z == p.x[i].z);
    CHECK(q.v[k].x == p.v[i].x);
    CHECK(q.v[k].y == p.v[i].y);
    CHECK(q.v[k].z == p.v[i].z);
    CHECK(q.w[k].x == p.w[i].x);
    CHECK(q.w[k].z == p.w[i].z);
    CHECK(q.r[k] == p.r[i]);
    CHECK_THAT(q.m[k], Catch::Matchers::WithinRel(p.m[i], 1e-14)); // via density: one rounding
    CHECK(q.img_x[k] == p.img_x[i]);
  }
  std::remove(path.c_str());
}

TEST_CASE("lammps data: malformed files are refused with line and problem", "[lammps_data][sanitize]") {
  const std::string path = temp_path("chute_test_lammps_bad.data");
  struct Case {
    std::string from, to, expect;
  };
  // Each case edits one line of the good file (line numbers are 1-based).
  const Case cases[] = {
      {"2 1 1.0 1.9098593171027440 1.5 2.5 0.5", "2 1 1.0 1.9098593171027440 1.5 2.5",
       "line 10: Atoms row needs 7 columns"},
      {"2 1 1.0 1.9098593171027440 1.5 2.5 0.5", "2 1 -1.0 1.9098593171027440 1.5 2.5 0.5",
       "line 10: diameter = -1.0 is out of range"},
      {"1 1 2.0 1.0 3.0 4.0 1.0", "1 1 2.0 0 3.0 4.0 1.0", "line 11: density = 0"},
      {"1 1 2.0 1.0 3.0 4.0 1.0", "1 1 2.0 1.0 3.0 abc 1.0",
       "line 11: y = 'abc' is not a finite number"},
      {"1 1 2.0 1.0 3.0 4.0 1.0", "1 2 2.0 1.0 3.0 4.0 1.0", "line 11: type = 2 is out of range"},
      {"1 1 2.0 1.0 3.0 4.0 1.0", "2 1 2.0 1.0 3.0 4.0 1.0", "line 11: atom id 2 appears twice"},
      {"0 68 ylo yhi", "68 0 ylo yhi", "line 5: ylo yhi: hi must be greater than lo"},
      {"1 atom types", "1 atom kinds", "line 3: unknown or malformed header line"},
      {"Atoms # sphere", "Atoms # atomic", "line 8: Atoms section is of style 'atomic'"},
      {"3 1 2 3 4 5 6", "3 1 2 3 4 5", "line 17: Velocities row needs"},
      {"1 0.1 0.2 0.3", "7 0.1 0.2 0.3", "names atom id 7"},
      {"3 atoms", "4 atoms", "section 'Atoms' has 3 rows; the header promises 4"},
      {"2 0 0 0\n", "\n", "line 18: section 'Velocities' ends after 2 rows"}, // LAMMPS: N rows
  };
  for (const auto& c : cases) {
    std::string text = kGood;
    const auto at = text.find(c.from);
    REQUIRE(at != std::string::npos);
    text.replace(at, c.from.size(), c.to);
    write_text(path, text);
    INFO("edit: '" << c.from << "' -> '" << c.to << "'");
    CHECK_THROWS_WITH(read_lammps_data(path), Contains(c.expect) && Contains(path));
  }
  CHECK_THROWS_AS(read_lammps_data(temp_path("no_such_file.data")), chute::InputError);
  std::remove(path.c_str());
}
