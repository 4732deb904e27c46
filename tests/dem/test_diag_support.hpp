#pragma once
// Helpers of the [diag] tests: synthetic scenes, grain arrangements and simulations.
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/diagnostics/diagnostics.hpp"
#include "chute/dem/scene.hpp"
#include "chute/dem/simulation.hpp"

namespace chute::dem::test {

/// A scene for synthetic states: one thread, no discrete calibration (cheap), given overrides.
inline Scene diag_scene(std::vector<std::string> sets) {
  std::vector<std::string> base = {"contact.calibrate_discrete=false", "run.threads=1"};
  base.insert(base.end(), sets.begin(), sets.end());
  return default_scene(base);
}

/// A simulation of the given grains (forces evaluated once at construction; never stepped
/// unless the test does it).
inline std::unique_ptr<Simulation> make_sim(const Scene& s, Particles p) {
  return std::make_unique<Simulation>(s, derive_contacts(s), std::move(p));
}

/// Simple-cubic lattice of spacing a: centres at ((i+1/2) a, (j+1/2) a, z0 + k a).
inline Particles cubic_lattice(double L, double W, double a, int layers, double z0 = 0.5) {
  Particles p;
  const int nx = static_cast<int>(L / a + 1e-9), ny = static_cast<int>(W / a + 1e-9);
  std::int64_t id = 0;
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) p.add(id++, {(i + 0.5) * a, (j + 0.5) * a, z0 + k * a}, 0.5, 1.0);
  return p;
}

} // namespace chute::dem::test

#include <filesystem>
#include <map>
#include <unistd.h>

#include "chute/dem/diagnostics/h5io.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::dem::test {

/// What a finalized Diagnostics produced: the summary, /fields datasets, S(t).
struct DiagResult {
  runfile::RunSummary summary;
  std::map<std::string, std::vector<double>> fields;
  std::vector<double> skewness;
};

inline std::string temp_h5(const std::string& tag) {
  static int counter = 0;
  return (std::filesystem::temp_directory_path() /
          ("chute_diag_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".h5"))
      .string();
}

inline DiagResult diagnose(const Diagnostics& d, const Simulation& sim, bool steady = true) {
  DiagResult r;
  r.summary.steady = steady;
  d.finalize(sim, r.summary);
  const std::string path = temp_h5("fields");
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  d.write_hdf5(f);
  if (diag::h5::exists(f, "fields")) {
    diag::h5::Handle g = diag::h5::open_group(f, "fields");
    for (const auto& k : diag::h5::list(g.get())) r.fields[k] = diag::h5::read(g.get(), k);
  }
  if (diag::h5::exists(f, "diagnostics/skewness")) {
    diag::h5::Handle g = diag::h5::open_group(f, "diagnostics/skewness");
    r.skewness = diag::h5::read(g.get(), "value");
  }
  H5Fclose(f);
  std::filesystem::remove(path);
  return r;
}

/// Samples the simulation's current state `n` times with an empty tally.
inline void sample_n(Diagnostics& d, const Simulation& sim, int n,
                     const std::vector<ContactRecord>* rec = nullptr) {
  StepTally t;
  for (int k = 0; k < n; ++k) d.sample(sim, t, rec);
}

} // namespace chute::dem::test
