// [diag] checkpoints restart the averages bit for bit; the run file for the fields notebook.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <chrono>
#include <random>

#include "chute/dem/diagnostics/coarse_graining.hpp"

#include "chute/dem/diagnostics/h5io.hpp"
#include "chute/dem/units.hpp"
#include "test_diag_support.hpp"

using namespace chute::dem;
using namespace chute::dem::test;

namespace {
/// A small tilted chute between walls, stepped: contacts, walls and a sheared gas.
std::unique_ptr<Simulation> small_chute(const Scene& s) {
  Particles p;
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::int64_t id = 0;
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i < 5; ++i)
        p.add(id++, {0.55 + 1.1 * i + u(rng), 0.6 + 1.1 * j + u(rng), 0.495 + 1.1 * k}, 0.5, 1.0,
              {2.0 + 0.5 * k, 0.3 * std::sin(j), 0.0});
  return make_sim(s, std::move(p));
}

void advance(Diagnostics& d, Simulation& sim, int samples, int steps_between) {
  for (int k = 0; k < samples; ++k) {
    sim.run(steps_between - 1);
    StepTally t;
    std::vector<ContactRecord> rec;
    sim.step(&t, d.needs_records() ? &rec : nullptr);
    d.sample(sim, t, d.needs_records() ? &rec : nullptr);
  }
}

Scene chute_scene() {
  return diag_scene({"geometry.length=5.5", "geometry.width=10", "geometry.angle_deg=28",
                     "contact.stiffness=2e4", "output.field_dy=0.5", "output.field_dz=0.25",
                     "output.field_zmax=12", "output.cg_width=0.3"});
}
} // namespace

TEST_CASE("diag: save/load restarts the averages bit for bit", "[diag][sanitize]") {
  const Scene s = chute_scene();
  auto a = small_chute(s);
  Diagnostics da(s);
  // 37 samples: the blocks merge (16 -> 8) on the way, and the checkpoint falls mid-block.
  advance(da, *a, 21, 20);
  const std::string path = temp_h5("ckpt");
  {
    const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    diag::h5::Handle g = diag::h5::fresh_group(f, "diag");
    da.save(g.get());
    H5Fclose(f);
  }
  const EngineState state = a->save_state();
  advance(da, *a, 16, 20);

  auto b = small_chute(s);
  b->load_state(state);
  Diagnostics db(s);
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    diag::h5::Handle g = diag::h5::open_group(f, "diag");
    db.load(g.get());
    H5Fclose(f);
  }
  std::filesystem::remove(path);
  advance(db, *b, 16, 20);
  REQUIRE(da.sample_count() == 37);
  REQUIRE(db.sample_count() == 37);
  DiagResult ra = diagnose(da, *a), rb = diagnose(db, *b);
  REQUIRE(!ra.summary.scalars.empty());
  for (const auto& [k, v] : ra.summary.scalars) {
    INFO(k);
    const auto& w = rb.summary.scalars.at(k);
    CHECK(((v.value == w.value) || (std::isnan(v.value) && std::isnan(w.value))));
    CHECK(((v.stderr_ == w.stderr_) || (std::isnan(v.stderr_) && std::isnan(w.stderr_))));
  }
  for (const auto& [k, v] : ra.fields) {
    INFO(k);
    const auto& w = rb.fields.at(k);
    REQUIRE(v.size() == w.size());
    bool same = true;
    for (std::size_t i = 0; i < v.size(); ++i)
      same = same && (v[i] == w[i] || (std::isnan(v[i]) && std::isnan(w[i])));
    CHECK(same);
  }
  CHECK(ra.summary.regime == rb.summary.regime);
  // Every requested scalar is there, each with an error bar.
  for (const char* k : {"V_L", "V_b", "V_w", "Fr_b", "Fr_w", "mu_b", "mu_w", "mu_b_tangential",
                        "mu_w_tangential", "lambda", "T_b", "g_b", "omega_b", "layering_index",
                        "max_packing", "max_vorticity", "skewness_std", "skewness_mean",
                        "holdup_check", "balance_residual"}) {
    INFO(k);
    REQUIRE(ra.summary.scalars.count(k) == 1);
    CHECK(std::isfinite(ra.summary.scalars.at(k).value));
    CHECK(std::isfinite(ra.summary.scalars.at(k).stderr_));
  }
}

TEST_CASE("diag: a run file with fields for the notebook", "[diag]") {
  // Written where CHUTE_DIAG_RUN_FILE says (tests/notebooks_fields.cmake), else a temp file.
  const char* env = std::getenv("CHUTE_DIAG_RUN_FILE");
  const std::string path = env ? env : temp_h5("runfile");
  const Scene s = chute_scene();
  auto sim = small_chute(s);
  Diagnostics d(s);
  advance(d, *sim, 24, 25);
  chute::runfile::RunSummary sum;
  sum.state = "finished";
  sum.steady = true;
  sum.duration = sim->time();
  sum.holdup = static_cast<double>(sim->particles().size()) * kPi / 6.0 / (s.length * s.width);
  sum.angle_deg = s.angle_deg();
  sum.length = s.length;
  sum.width = s.width;
  d.finalize(*sim, sum);
  chute::runfile::write_run_summary_file(path, sum);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  d.write_hdf5(f);
  H5Fclose(f);
  const auto back = chute::runfile::read_run_summary(path);
  CHECK(back.profiles.count("phi_z") == 1);
  CHECK(back.has("mu_b"));
  if (!env) std::filesystem::remove(path);
}

TEST_CASE("diag: cost of one sample at the paper's geometry (prints, asserts nothing on time)",
          "[.][diag_bench]") {
  const Scene s = diag_scene({"contact.stiffness=2e5"}); // L 20, W 68, H 6: N = 15585
  auto sim = make_sim(s, make_initial_packing(s));
  sim->run(200);
  Diagnostics d(s);
  using clock = std::chrono::steady_clock;
  double t_step = 0, t_rec = 0, t_sample = 0;
  const int n = 10;
  for (int k = 0; k < n; ++k) {
    auto t0 = clock::now();
    sim->step();
    auto t1 = clock::now();
    StepTally t;
    std::vector<ContactRecord> rec;
    sim->step(&t, &rec);
    auto t2 = clock::now();
    d.sample(*sim, t, &rec);
    auto t3 = clock::now();
    t_step += std::chrono::duration<double>(t1 - t0).count();
    t_rec += std::chrono::duration<double>(t2 - t1).count();
    t_sample += std::chrono::duration<double>(t3 - t2).count();
  }
  auto t0 = clock::now();
  chute::runfile::RunSummary sum;
  d.finalize(*sim, sum);
  const double t_fin = std::chrono::duration<double>(clock::now() - t0).count();
  WARN("N = " << sim->particles().size() << ", grid " << diag::make_grid(s).y.n << " x "
              << diag::make_grid(s).z.n << ": plain step " << 1e3 * t_step / n
              << " ms, measured step with records " << 1e3 * t_rec / n << " ms, sample() "
              << 1e3 * t_sample / n << " ms, finalize " << 1e3 * t_fin << " ms, steps per sample "
              << s.sample_interval / sim->dt());
  CHECK(d.sample_count() == static_cast<std::size_t>(n));
}
