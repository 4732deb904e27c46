#pragma once
// The summary of a DEM run: the product of a run and the interface between the DEM, calibration,
// the fit-and-compare suite and the notebooks. Stored in the run's HDF5 file under /summary
// (layout in docs/runs.md, "Run file layout"). This library depends on HDF5 only, never on the
// engine.
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace chute::runfile {

inline constexpr const char* kFormatName = "chute-run";
inline constexpr int kFormatVersion = 1;

struct Scalar {
  double value = std::numeric_limits<double>::quiet_NaN();
  double stderr_ = std::numeric_limits<double>::quiet_NaN(); // standard error (block averaging)
};

struct RunSummary {
  std::string path;              // where it was read from (not stored)
  std::string state = "running"; // running | finished | steady | tripped
  bool steady = false;
  double steady_since = std::numeric_limits<double>::quiet_NaN(); // time the steady state began
  std::string regime = "not steady"; // U, SR, R-, C, AC or "not steady"
  /// Set when `chute dem export` classified the run again with later criteria and the label
  /// changed: the label the run itself wrote. Empty otherwise.
  std::string regime_at_run;
  /// Which code gave `regime` ("export, chute <version>" / "run, kept by export, ..."); empty
  /// for a run file, whose label is the run's.
  std::string regime_classified_by;
  double duration = 0.0; // simulated time units
  // Scene facts the downstream fits need (the full scene is in /scene as TOML text).
  double holdup = std::numeric_limits<double>::quiet_NaN();
  double angle_deg = std::numeric_limits<double>::quiet_NaN();
  double length = std::numeric_limits<double>::quiet_NaN();
  double width = std::numeric_limits<double>::quiet_NaN(); // NaN when periodic in y
  /// The file records a width (NaN there: periodic). A summary without one is not read as
  /// periodic: compare refuses it.
  bool width_recorded = false;
  double grain_friction = std::numeric_limits<double>::quiet_NaN();
  double wall_friction = std::numeric_limits<double>::quiet_NaN();
  double stiffness = std::numeric_limits<double>::quiet_NaN();
  /// Named scalars with standard errors: V_L, V_b, V_w, Fr_b, Fr_w, mu_b, mu_w, lambda, T_b, g_b,
  /// layering_index, max_packing, max_vorticity, skewness_std, holdup_check, balance_residual ...
  std::map<std::string, Scalar> scalars;
  /// 1-D profiles: y, phi_y, vx_y, T_y (depth-integrated), z, phi_z, vx_z, T_z (averaged over y).
  std::map<std::string, std::vector<double>> profiles;

  bool has(const std::string& key) const {
    auto it = scalars.find(key);
    return it != scalars.end() && std::isfinite(it->second.value);
  }
  double value(const std::string& key) const;     // throws InputError naming the key if absent
  double stderr_of(const std::string& key) const; // NaN when unknown
};

/// Reads /summary of a chute run file. Throws chute::InputError (clear message, never a crash)
/// for a missing file, a file that is not a chute run, a newer format version or a damaged file.
RunSummary read_run_summary(const std::string& path);

/// V_L(t) since the flow started from rest: the run's /observables/V_L on the clock of the chain
/// (its /initial@time_offset), preceded, for a continuation, by the parts of its sources that
/// `chute dem export` copied to /history (each up to where the next continued). `from_rest` is
/// false, with `why`, when a source ran at another angle or a source's series is missing.
struct SpinUpSeries {
  std::vector<double> time, v_l;
  bool from_rest = true;
  std::string why;
};
/// Throws chute::InputError naming the file for a missing or damaged series.
SpinUpSeries read_spin_up_series(const std::string& path);

/// Writes (replaces) /summary in an open HDF5 file (hid_t passed as int64 to keep HDF5 out of
/// this header).
void write_run_summary(long long file_id, const RunSummary& summary);

/// Creates a standalone run file holding only the format attributes and /summary (used for
/// synthetic data in tests and for the committed dataset's summaries).
void write_run_summary_file(const std::string& path, const RunSummary& summary);

} // namespace chute::runfile
