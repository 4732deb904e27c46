// `chute dem info` on good and bad files: a clear error and exit 2 for anything that is not a
// complete chute run file of a known version, never a crash.
#include <catch2/catch.hpp>

#include <random>

#include "chute/dem/io/h5.hpp"
#include "chute/runfile/summary.hpp"
#include "test_run_support.hpp"

using namespace chute;
namespace fs = std::filesystem;
namespace h5 = chute::dem::h5;

namespace {
fs::path make_run(const fs::path& dir) {
  const fs::path out = dir / "good.h5";
  REQUIRE(test::run_cli(test::with_sets({"dem", "run", "-o", out.string(), "--quiet"},
                                        test::tiny_channel(0.3)),
                        dir) == 0);
  return out;
}
void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream o(p, std::ios::binary | std::ios::trunc);
  o << bytes;
}
} // namespace

TEST_CASE("dem info: a good run file, text and JSON", "[dem][run][info]") {
  const fs::path dir = test::scratch("info_good");
  const fs::path good = make_run(dir);
  std::string out;
  REQUIRE(test::run_cli({"dem", "info", good.string(), "--json"}, dir, &out) == 0);
  for (const char* key :
       {"\"state\": \"finished\"", "\"steady\": false", "\"regime\": \"not steady\"",
        "\"holdup\": 1", "\"angle_deg\": 27",
        "\"V_L\": ", "\"V_L_stderr\": ", "\"duration\": ", "\"width\": 6", "\"scene\": "}) {
    INFO(key << " in " << out);
    CHECK(out.find(key) != std::string::npos);
  }
  REQUIRE(test::run_cli({"dem", "info", good.string()}, dir, &out) == 0);
  CHECK(out.find("state finished") != std::string::npos);
  CHECK(out.find("[geometry]") != std::string::npos);
}

TEST_CASE("dem info: missing, foreign, truncated, corrupted and newer files", "[dem][run][info]") {
  const fs::path dir = test::scratch("info_bad");
  const fs::path good = make_run(dir);
  const std::string bytes = test::slurp(good);
  std::string out;
  auto expect_error = [&](const fs::path& p, const std::string& words) {
    const int rc = test::run_cli({"dem", "info", p.string()}, dir, &out);
    INFO(p << ": " << out);
    CHECK(rc == 2);
    CHECK(out.find(words) != std::string::npos);
  };
  expect_error(dir / "absent.h5", "not a readable HDF5 file");
  write_bytes(dir / "text.h5", "[geometry]\nlength = 6\n");
  expect_error(dir / "text.h5", "not a readable HDF5 file");
  write_bytes(dir / "empty.h5", "");
  expect_error(dir / "empty.h5", "not a readable HDF5 file");
  write_bytes(dir / "half.h5", bytes.substr(0, bytes.size() / 2));
  expect_error(dir / "half.h5", "truncated or damaged");
  write_bytes(dir / "head.h5", bytes.substr(0, 600));
  expect_error(dir / "head.h5", "truncated or damaged");
  {
    h5::Quiet q;
    auto f = h5::create_file((dir / "foreign.h5").string());
    h5::attr(f.id(), "creator", "someone else");
  }
  expect_error(dir / "foreign.h5", "not a chute run file");
  runfile::RunSummary s;
  runfile::write_run_summary_file((dir / "newer.h5").string(), s);
  {
    h5::Quiet q;
    auto f = h5::open_file((dir / "newer.h5").string(), true);
    h5::attr(f.id(), "chute_format_version", runfile::kFormatVersion + 1);
  }
  expect_error(dir / "newer.h5", "newer than this chute reads");
  // The superblock overwritten with garbage after the signature.
  std::string bad = bytes;
  for (std::size_t i = 8; i < 64; ++i) bad[i] = char(0xA5);
  write_bytes(dir / "superblock.h5", bad);
  expect_error(dir / "superblock.h5", "damaged");
  // Random corruption anywhere: a clear error or a (possibly partial) description, never a
  // crash (a signal) or an uncaught failure (exit 1).
  std::mt19937 rng(5);
  for (int k = 0; k < 12; ++k) {
    std::string c = bytes;
    const std::size_t at = std::uniform_int_distribution<std::size_t>(64, c.size() - 256)(rng);
    for (std::size_t i = 0; i < 256; ++i) c[at + i] = char(rng());
    const fs::path p = dir / ("random" + std::to_string(k) + ".h5");
    write_bytes(p, c);
    const int rc = test::run_cli({"dem", "info", p.string(), "--json"}, dir, &out);
    INFO("corruption at byte " << at << ": rc " << rc << ", " << out.substr(0, 300));
    CHECK((rc == 0 || rc == 2));
  }
}

TEST_CASE("a summary's regime provenance survives a write and a read, and is absent by default",
          "[dem][run][info]") {
  const fs::path dir = test::scratch("info_regime_provenance");
  runfile::RunSummary s;
  s.state = "steady";
  s.steady = true;
  s.regime = "R-";
  s.scalars["V_L"] = {1.5, 0.1};
  runfile::write_run_summary_file((dir / "plain.h5").string(), s);
  const auto plain = runfile::read_run_summary((dir / "plain.h5").string());
  CHECK(plain.regime == "R-");
  CHECK(plain.regime_at_run.empty());
  CHECK(plain.regime_classified_by.empty());
  s.regime_at_run = "SR";
  s.regime_classified_by = "export, chute test";
  runfile::write_run_summary_file((dir / "relabelled.h5").string(), s);
  const auto back = runfile::read_run_summary((dir / "relabelled.h5").string());
  CHECK(back.regime == "R-");
  CHECK(back.regime_at_run == "SR");
  CHECK(back.regime_classified_by == "export, chute test");
  CHECK(back.scalars.size() == 1); // the labels are not read as scalars
}
