// Local rheology, bad input: the fields reader is strict (absent, misshapen or oversized maps,
// missing grid attributes, centres off the grid are InputErrors naming file and dataset) and
// runs without the stress maps are skipped with the reason.
#include <catch2/catch.hpp>

#include <fstream>
#include <functional>

#include "chute/calibration/rheology.hpp"
#include "chute/common/error.hpp"
#include "rheology_synthetic.hpp"
#include "synthetic.hpp"

using namespace chute::calibration;
using namespace chute::calibration::testing;
using Catch::Matchers::Contains;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const chute::InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

FieldsFile without_stress() {
  FieldsFile f = sheared_layer(RheologyTruth{});
  for (auto it = f.maps.begin(); it != f.maps.end();)
    it = it->first.rfind("stress_", 0) == 0 ? f.maps.erase(it) : std::next(it);
  return f;
}

} // namespace

TEST_CASE("rheology inputs: runs without stress are skipped with the reason",
          "[calibration][rheology][sanitize]") {
  const auto dir = temp_dir("rheology_skip");
  const std::string good = (dir / "good.h5").string(), bare = (dir / "bare.h5").string(),
                    exported = (dir / "exported.h5").string(),
                    summary = (dir / "summary.h5").string();
  write_fields_file(good, sheared_layer(RheologyTruth{}));
  write_fields_file(bare, without_stress());
  FieldsFile e = without_stress();
  e.dropped = "rho,stress_contact_xx,stress_xx,stress_xy";
  write_fields_file(exported, e);
  chute::runfile::write_run_summary_file(summary, fields_summary(summary, 20)); // no /fields

  const RheologyInputs in = read_rheology_inputs({good, bare, exported, summary}, false);
  REQUIRE(in.fields.size() == 1);
  REQUIRE(in.skipped.size() == 3);
  CHECK(in.skipped[0].source == bare);
  CHECK_THAT(in.skipped[0].reason, Contains("stress_xx"));
  CHECK_THAT(in.skipped[0].reason, Contains("'fields' diagnostics"));
  CHECK_THAT(in.skipped[1].reason, Contains("--all-fields"));
  CHECK_THAT(in.skipped[2].reason, Contains("no /fields"));

  SECTION("no usable run is bad input, naming each reason") {
    const std::string msg = error_of([&] { read_rheology_inputs({bare, summary}, false); });
    CHECK_THAT(msg, Contains("no usable run"));
    CHECK_THAT(msg, Contains(bare));
    CHECK_THAT(msg, Contains("no /fields"));
  }
  SECTION("a CSV table is refused") {
    std::ofstream(dir / "t.csv") << "Fr,mu,sigma\n1,0.3,0.01\n";
    CHECK_THAT(error_of([&] { read_rheology_inputs({(dir / "t.csv").string()}, false); }),
               Contains("not a run file"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("rheology inputs: the fields reader refuses damaged layouts by name",
          "[calibration][rheology][sanitize]") {
  const auto dir = temp_dir("rheology_bad");
  const std::string path = (dir / "bad.h5").string();
  const auto& need = rheology_required_maps();

  SECTION("a map of the wrong shape") {
    FieldsFile f = sheared_layer(RheologyTruth{});
    f.maps["stress_xz"].resize(f.n_z * (f.n_y + 1), 0.0); // [n_z][n_y + 1]
    write_fields_file(path, f);
    const std::string msg = error_of([&] { read_rheology_inputs({path}, false); });
    CHECK_THAT(msg, Contains(path));
    CHECK_THAT(msg, Contains("/fields/stress_xz"));
    CHECK_THAT(msg, Contains("expected shape 48 x 40"));
  }
  SECTION("an optional transpose of the wrong shape is refused too") {
    FieldsFile f = sheared_layer(RheologyTruth{});
    f.maps["stress_zx"].resize(f.n_y * (f.n_z - 1));
    write_fields_file(path, f);
    CHECK_THAT(error_of([&] { read_rheology_inputs({path}, false); }),
               Contains("/fields/stress_zx"));
  }
  SECTION("a required map absent, read directly") {
    write_fields_file(path, without_stress());
    const std::string msg = error_of([&] { chute::runfile::read_fields(path, need); });
    CHECK_THAT(msg, Contains("/fields/stress_xx is absent"));
  }
  SECTION("a grid attribute missing") {
    write_fields_file(path, sheared_layer(RheologyTruth{}), "dz");
    CHECK_THAT(error_of([&] { chute::runfile::read_fields(path, need); }),
               Contains("no attribute 'dz'"));
  }
  SECTION("cell centres that are not on the declared grid") {
    write_fields_file(path, sheared_layer(RheologyTruth{}));
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t g = H5Gopen2(file, "fields", H5P_DEFAULT);
    H5Adelete(g, "dz");
    put_attr(g, "dz", 0.25 * 1.01); // the centres stay at (k + 1/2) 0.25
    H5Gclose(g);
    H5Fclose(file);
    CHECK_THAT(error_of([&] { chute::runfile::read_fields(path, need); }),
               Contains("/fields/z[0] = 0.125 is not the centre"));
  }
  SECTION("a header claiming a huge axis is refused before any allocation") {
    write_fields_file(path, sheared_layer(RheologyTruth{}));
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t g = H5Gopen2(file, "fields", H5P_DEFAULT);
    H5Ldelete(g, "y", H5P_DEFAULT);
    hsize_t n = hsize_t{1} << 40, chunk = 1024;
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 1, &chunk); // chunked: nothing is stored, only the header claims it
    H5Dclose(H5Dcreate2(g, "y", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT));
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Gclose(g);
    H5Fclose(file);
    const std::string msg = error_of([&] { chute::runfile::read_fields(path, need); });
    CHECK_THAT(msg, Contains("/fields/y"));
    CHECK_THAT(msg, Contains("1099511627776"));
  }
  SECTION("float32 maps come back as the stored floats") {
    FieldsFile f = sheared_layer(RheologyTruth{});
    write_fields_file(path, f);
    const auto r = chute::runfile::read_fields(path, {"phi"}, {"no_such_map"});
    CHECK_FALSE(r.has("no_such_map"));
    const std::size_t q = 5 * f.n_y + 7;
    CHECK(r.map("phi")[q] == static_cast<double>(static_cast<float>(f.maps["phi"][q])));
    CHECK(r.map("phi")[q] != f.maps["phi"][q]);
    const auto inv = chute::runfile::inspect_fields(path);
    CHECK(inv.present);
    CHECK(inv.has("stress_yz"));
    CHECK_FALSE(inv.has("y")); // 1-D: not a map
  }
  std::filesystem::remove_all(dir);
}
