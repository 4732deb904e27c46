#pragma once
// The run's diagnostics (paper, secs. 3-6): only those the scene lists in output.diagnostics
// are built and computed. The run driver calls sample() every output.sample_interval during the
// averaging window, and finalize()/write_hdf5() at the end; save()/load() carry the
// accumulators through checkpoints so a resumed run averages exactly as an uninterrupted one.
#include <memory>
#include <vector>

#include "chute/dem/simulation.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::dem {

class Diagnostics {
public:
  explicit Diagnostics(const Scene& scene);
  ~Diagnostics();
  Diagnostics(Diagnostics&&) noexcept;
  Diagnostics& operator=(Diagnostics&&) noexcept;

  /// True when sample() needs the step's contact records (contact stresses).
  bool needs_records() const noexcept;
  /// One sample of the current state; `tally` and `records` are of the step just taken.
  void sample(const Simulation& sim, const StepTally& tally,
              const std::vector<ContactRecord>* records);
  std::size_t sample_count() const noexcept;
  /// Fills summary.scalars (each with a standard error), summary.profiles and summary.regime.
  void finalize(const Simulation& sim, runfile::RunSummary& summary) const;
  /// Writes /fields (cross-section maps) and /diagnostics (time series such as S(t)).
  void write_hdf5(long long file_id) const;
  /// Checkpoint of the accumulators into / from an open HDF5 group.
  void save(long long group_id) const;
  void load(long long group_id);

  struct Impl;

private:
  std::unique_ptr<Impl> impl_;
};

} // namespace chute::dem
