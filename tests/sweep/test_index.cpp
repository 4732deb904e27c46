// The index: column order, CSV (RFC 4180) and HDF5 round trips, and `sweep index` over files.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/sweep/index.hpp"
#include "chute/sweep/sweep.hpp"
#include "sweep_test_support.hpp"

using namespace chute;
using Catch::Matchers::WithinRel;

namespace {

sweep::VaryValue num(double v) {
  sweep::VaryValue x;
  x.numeric = true;
  x.number = v;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  x.text = x.toml = buf;
  return x;
}

std::vector<sweep::IndexEntry> three_entries() {
  std::vector<sweep::IndexEntry> e(3);
  e[0] = {
      "r0000_holdup-4", "runs/r0000_holdup-4.h5", "done", {num(4)}, test::synthetic_summary(4, 20)};
  e[1] = {"r0001_holdup-6", "runs/r0001_holdup-6.h5", "pending", {num(6)}, std::nullopt};
  e[2] = {"odd, \"name\"",
          "runs/odd.h5",
          "failed",
          {num(8)},
          test::synthetic_summary(8, 30, "tripped")};
  e[2].summary->scalars["T_b"] = {2.5, 0.25}; // a key only one run has
  return e;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

} // namespace

TEST_CASE("index: columns in the documented order", "[sweep][index]") {
  const sweep::IndexTable t = sweep::build_index({"geometry.holdup"}, three_entries());
  std::vector<std::string> names;
  for (const auto& c : t.columns) names.push_back(c.name);
  const std::vector<std::string> want = {
      "run",      "file",           "status",        "geometry.holdup",
      "state",    "steady",         "steady_since",  "regime",
      "duration", "holdup",         "angle_deg",     "length",
      "width",    "grain_friction", "wall_friction", "stiffness",
      "T_b",      "T_b_stderr",     "V_L",           "V_L_stderr",
      "mu_b",     "mu_b_stderr"};
  CHECK(names == want);
  CHECK(t.rows == 3);
  CHECK(t.find("geometry.holdup")->numeric);
  CHECK_FALSE(t.find("regime")->numeric);
  CHECK(t.find("steady")->numbers[0] == 1.0);
  CHECK(t.find("steady")->numbers[2] == 0.0);
  CHECK(std::isnan(t.find("steady")->numbers[1])); // no run file yet
  CHECK(std::isnan(t.find("T_b")->numbers[0]));    // absent in that run
}

TEST_CASE("index: CSV round trip (RFC 4180, %.10g, empty = missing)", "[sweep][index][csv]") {
  const sweep::IndexTable t = sweep::build_index({"geometry.holdup"}, three_entries());
  const std::string csv = sweep::to_csv(t);
  CHECK(csv.find("\r\n") != std::string::npos);
  const auto rows = sweep::parse_csv(csv);
  REQUIRE(rows.size() == 4);
  for (const auto& r : rows) REQUIRE(r.size() == t.columns.size());
  for (std::size_t c = 0; c < t.columns.size(); ++c) CHECK(rows[0][c] == t.columns[c].name);
  auto col = [&](const std::string& name) {
    for (std::size_t c = 0; c < rows[0].size(); ++c)
      if (rows[0][c] == name) return c;
    FAIL("no column " << name);
    return std::size_t(0);
  };
  CHECK(rows[3][col("run")] == "odd, \"name\""); // quoted and unquoted back
  CHECK(rows[1][col("run")] == "r0000_holdup-4");
  CHECK(rows[1][col("file")] == "runs/r0000_holdup-4.h5");
  CHECK(rows[2][col("status")] == "pending");
  CHECK(rows[2][col("V_L")].empty());
  CHECK(rows[2][col("steady")].empty());
  CHECK(rows[1][col("steady")] == "1");
  CHECK(rows[1][col("regime")] == "SR");
  CHECK(rows[1][col("stiffness")] == "200000");
  CHECK(rows[1][col("mu_b_stderr")].empty()); // NaN stderr
  CHECK(rows[3][col("state")] == "tripped");
  // Every number reads back to 10 significant digits.
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    if (!t.columns[c].numeric) continue;
    for (std::size_t i = 0; i < t.rows; ++i) {
      const double v = t.columns[c].numbers[i];
      const std::string& cell = rows[i + 1][c];
      if (std::isnan(v)) {
        CHECK(cell.empty());
      } else {
        REQUIRE_FALSE(cell.empty());
        CHECK_THAT(std::stod(cell), WithinRel(v, 1e-10));
      }
    }
  }
  CHECK(std::stod(rows[1][col("V_L")]) == 60.0); // 10 H + theta
  CHECK(std::stod(rows[3][col("T_b_stderr")]) == 0.25);
}

TEST_CASE("index: parse_csv edge cases", "[sweep][index][csv]") {
  const auto r = sweep::parse_csv("a,b\n\"x\r\ny\",\"\"\"\"\n,\n");
  REQUIRE(r.size() == 3);
  CHECK(r[1][0] == "x\r\ny");
  CHECK(r[1][1] == "\"");
  CHECK(r[2] == std::vector<std::string>{"", ""});
  CHECK_THROWS_AS(sweep::parse_csv("a,\"b\n"), InputError);
}

TEST_CASE("index: HDF5 round trip", "[sweep][index][h5]") {
  const auto dir = test::sweep_scratch("index_h5");
  const sweep::IndexTable t = sweep::build_index({"geometry.holdup"}, three_entries());
  sweep::IndexMeta meta{"chute sweep run g.toml", "2026-01-01T00:00:00Z", "[vary]\n"};
  sweep::write_index_h5(dir / "index.h5", t, meta);
  sweep::IndexMeta back_meta;
  const sweep::IndexTable back = sweep::read_index_h5(dir / "index.h5", &back_meta);
  CHECK(back_meta.grid_toml == "[vary]\n");
  CHECK(back_meta.command == meta.command);
  REQUIRE(back.columns.size() == t.columns.size());
  CHECK(back.rows == 3);
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    CHECK(back.columns[c].name == t.columns[c].name);
    REQUIRE(back.columns[c].numeric == t.columns[c].numeric);
    for (std::size_t i = 0; i < t.rows; ++i) {
      if (t.columns[c].numeric) {
        const double a = t.columns[c].numbers[i], b = back.columns[c].numbers[i];
        CHECK((std::isnan(a) ? std::isnan(b) : a == b));
      } else {
        CHECK(back.columns[c].texts[i] == t.columns[c].texts[i]);
      }
    }
  }
  CHECK_THROWS_AS(sweep::read_index_h5(dir / "missing.h5"), InputError);
}

TEST_CASE("index: sweep index over run files (not a sweep: no varied columns)", "[sweep][index]") {
  const auto dir = test::sweep_scratch("index_files");
  std::filesystem::create_directories(dir / "data" / "sub");
  runfile::write_run_summary_file((dir / "data" / "b_H6.h5").string(),
                                  test::synthetic_summary(6, 25));
  runfile::write_run_summary_file((dir / "data" / "sub" / "a_H4.h5").string(),
                                  test::synthetic_summary(4, 20, "running"));
  std::ofstream(dir / "data" / "notes.h5") << "not hdf5"; // skipped with a note
  std::filesystem::path where;
  const std::size_t n = sweep::write_index_for({(dir / "data").string()}, "", &where);
  CHECK(n == 2);
  CHECK(where == dir / "data");
  const auto rows = sweep::parse_csv(slurp(dir / "data" / "index.csv"));
  REQUIRE(rows.size() == 3);
  CHECK(rows[0][0] == "run");
  CHECK(rows[0][3] == "state"); // no vary columns
  CHECK(rows[1][0] == "b_H6");
  CHECK(rows[1][1] == "b_H6.h5");
  CHECK(rows[1][2] == "done");
  CHECK(rows[2][0] == "a_H4");
  CHECK(rows[2][1] == "sub/a_H4.h5");
  CHECK(rows[2][2] == "interrupted");
  // A rerun does not index its own index.h5; an explicit non-run file is an error.
  CHECK(sweep::write_index_for({(dir / "data").string()}, (dir / "out").string()) == 2);
  CHECK(std::filesystem::exists(dir / "out" / "index.h5"));
  CHECK_THROWS_AS(sweep::write_index_for({(dir / "data" / "notes.h5").string()}, ""), InputError);
}

TEST_CASE("index: the Markdown table a dataset README shows", "[sweep][index]") {
  const sweep::IndexTable t = sweep::build_index({"geometry.holdup"}, three_entries());
  const std::string md = sweep::to_markdown(t);
  std::istringstream in(md);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  REQUIRE(lines.size() == 5); // header, rule, three runs
  CHECK(lines[0] == "| run | H | θ (°) | k_n | state | regime | duration | steady since | V_L | "
                    "mu_b |");
  CHECK(lines[1] == "|---|---|---|---|---|---|---|---|---|---|");
  // V_L = 10 H + theta with stderr 0.01 H; mu_b has no stderr; a pending run has empty cells.
  CHECK(lines[2] == "| r0000_holdup-4 | 4 | 20 | 2e+05 | steady | SR | 500 | 120.5 | 60 ± 0.04 | "
                    "0.3 |");
  CHECK(lines[3] == "| r0001_holdup-6 |  |  |  |  |  |  |  |  |  |");
  CHECK(lines[4] == "| odd, \"name\" | 8 | 30 | 2e+05 | tripped | not steady | 500 |  | 110 ± "
                    "0.08 | 0.3 |");
}
