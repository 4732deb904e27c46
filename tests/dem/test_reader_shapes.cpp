// The run-file readers on well-formed HDF5 of the wrong type or shape (a summary rewritten with
// h5py, a file written by another tool): an InputError naming the file, the object and what was
// expected, exit 2 from the CLI; never a crash (an array attribute read into one double used to
// overwrite the stack: `dem info`, `compare` and `calibrate closures` died of SIGSEGV).
#include <catch2/catch.hpp>

#include <functional>

#include "chute/common/error.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/runfile/summary.hpp"
#include "test_run_support.hpp"

using namespace chute;
namespace fs = std::filesystem;
namespace h5 = chute::dem::h5;

namespace {

runfile::RunSummary plain_summary() {
  runfile::RunSummary s;
  s.state = "steady";
  s.steady = true;
  s.regime = "SR";
  s.holdup = 4;
  s.angle_deg = 25;
  s.width = 6;
  s.duration = 100;
  s.scalars["V_L"] = {1.5, 0.1};
  for (int i = 0; i < 8; ++i) {
    s.profiles["y"].push_back((i + 0.5) * 6 / 8);
    s.profiles["vx_y"].push_back(1 + 0.1 * i);
  }
  return s;
}

/// A good summary at `p`, then `edit` applied to its /summary group (HDF5 C API, as h5py would).
fs::path mutated(const fs::path& p, const std::function<void(hid_t)>& edit) {
  runfile::write_run_summary_file(p.string(), plain_summary());
  h5::Quiet q;
  auto f = h5::open_file(p.string(), true);
  auto g = h5::open_group(f.id(), "summary");
  edit(g.id());
  return p;
}

/// The message of the InputError that read_run_summary throws on `p` ("" when it throws none).
std::string refusal(const fs::path& p) {
  try {
    runfile::read_run_summary(p.string());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void check_names(const std::string& msg, const fs::path& p, const std::string& object,
                 const std::string& expected) {
  INFO(msg);
  CHECK(msg.find(p.string()) != std::string::npos);
  CHECK(msg.find(object) != std::string::npos);
  CHECK(msg.find(expected) != std::string::npos);
}

void replace_dataset(hid_t g, const std::string& name, const std::vector<hsize_t>& dims) {
  H5Ldelete(g, name.c_str(), H5P_DEFAULT);
  std::vector<double> v(1);
  for (hsize_t d : dims) v.resize(v.size() * d);
  h5::write(g, name, v.data(), dims);
}

} // namespace

TEST_CASE("run summary: attributes of the wrong shape or type are refused by name",
          "[dem][run][info][sanitize]") {
  const fs::path dir = test::scratch("reader_shapes_attrs");
  // The control: the summary as written reads back.
  const fs::path good = mutated(dir / "good.h5", [](hid_t) {});
  CHECK(refusal(good).empty());
  CHECK(runfile::read_run_summary(good.string()).value("V_L") == 1.5);

  const std::vector<double> three{1, 2, 3};
  check_names(
      refusal(mutated(dir / "duration.h5", [&](hid_t g) { h5::attr(g, "duration", three); })),
      dir / "duration.h5", "attribute '/summary/duration'",
      "an array of shape 3; expected one number");
  check_names(refusal(mutated(dir / "vl.h5", [&](hid_t g) { h5::attr(g, "V_L", three); })),
              dir / "vl.h5", "'/summary/V_L'", "expected one number");
  check_names(
      refusal(mutated(dir / "stderr.h5", [&](hid_t g) { h5::attr(g, "V_L_stderr", three); })),
      dir / "stderr.h5", "'/summary/V_L_stderr'", "expected one number");
  check_names(refusal(mutated(dir / "state.h5", [&](hid_t g) { h5::attr(g, "state", 3.5); })),
              dir / "state.h5", "'/summary/state'", "8-byte float, a scalar; expected one string");
  check_names(refusal(mutated(dir / "regime.h5",
                              [&](hid_t g) {
                                h5::attr(g, "regime", std::vector<std::string>{"SR", "R-"});
                              })),
              dir / "regime.h5", "'/summary/regime'", "array of shape 2; expected one string");
  check_names(refusal(mutated(dir / "version.h5",
                              [&](hid_t g) {
                                h5::Handle f(H5Iget_file_id(g), H5Fclose);
                                h5::attr(f.id(), "chute_format_version", three);
                              })),
              dir / "version.h5", "'/chute_format_version'", "expected one number");
}

TEST_CASE("run summary: profiles of the wrong rank, type or size are refused by name",
          "[dem][run][info][sanitize]") {
  const fs::path dir = test::scratch("reader_shapes_profiles");
  auto in_profiles = [](const std::function<void(hid_t)>& edit) {
    return [edit](hid_t g) {
      h5::Handle p(H5Gopen2(g, "profiles", H5P_DEFAULT), H5Gclose);
      edit(p.id());
    };
  };
  check_names(refusal(mutated(dir / "rank2.h5", in_profiles([](hid_t p) {
                                replace_dataset(p, "vx_y", {2, 4});
                              }))),
              dir / "rank2.h5", "dataset '/summary/profiles/vx_y'",
              "array of shape 2 x 4; expected an array of rank 1");
  check_names(refusal(mutated(dir / "text.h5", in_profiles([](hid_t p) {
                                H5Ldelete(p, "vx_y", H5P_DEFAULT);
                                h5::write_text(p, "vx_y", "not numbers");
                              }))),
              dir / "text.h5", "'/summary/profiles/vx_y'", "holds a string; expected numbers");
  // A shape of 2^40 doubles (8 TiB) in a file of a few kB: refused before any allocation.
  check_names(refusal(mutated(dir / "huge.h5", in_profiles([](hid_t p) {
                                H5Ldelete(p, "vx_y", H5P_DEFAULT);
                                const hsize_t n = hsize_t{1} << 40;
                                h5::Handle s(H5Screate_simple(1, &n, nullptr), H5Sclose);
                                h5::Handle d(H5Dcreate2(p, "vx_y", H5T_NATIVE_DOUBLE, s.id(),
                                                        H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                             H5Dclose);
                                REQUIRE(d);
                              }))),
              dir / "huge.h5", "'/summary/profiles/vx_y'", "more than the file's");
}

TEST_CASE("dem info, compare and calibrate closures exit 2 on an array-valued summary attribute",
          "[dem][run][info]") {
  const fs::path dir = test::scratch("reader_shapes_cli");
  // Long arrays: read into one double they ran far over the stack (SIGSEGV before the fix).
  const std::vector<double> many(5000, 1.0);
  for (const char* attr : {"duration", "V_L"}) {
    const fs::path p =
        mutated(dir / (std::string(attr) + ".h5"), [&](hid_t g) { h5::attr(g, attr, many); });
    const std::vector<std::vector<std::string>> commands{
        {"dem", "info", p.string()},
        {"compare", "--calib", "paper", p.string()},
        {"calibrate", "closures", p.string(), "-o", (dir / "calib.toml").string()}};
    for (const auto& args : commands) {
      std::string out;
      const int rc = test::run_cli(args, dir, &out);
      INFO(args[0] << " " << args[1] << " on " << attr << ": rc " << rc << ", " << out);
      CHECK(rc == 2);
      CHECK(out.find(p.string()) != std::string::npos);
      CHECK(out.find(std::string("/summary/") + attr + "'") != std::string::npos);
      CHECK(out.find("expected one number") != std::string::npos);
    }
  }
}
