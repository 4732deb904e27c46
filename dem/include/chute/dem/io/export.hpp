#pragma once
// `chute dem export`: the summary copy of a run file, the form committed under data/ and shared.
#include <cstddef>
#include <string>
#include <vector>

namespace chute::dem::io {

struct ExportOptions {
  bool keep_particles = false; ///< keep /particles (snapshots); /checkpoint is always dropped
  bool overwrite = false;
  int deflate_level = 6; ///< gzip level for the copied whole datasets (0: none)
  /// Cross-section fields (2-D datasets of /fields) to keep. Empty: default_export_fields()
  /// (those the file has). Every name must be a field of the input (InputError otherwise).
  std::vector<std::string> fields;
  bool all_fields = false; ///< keep every field of the input (not together with `fields`)
  /// Drop the rows of the (y, z) grid above the last row where phi is non-zero anywhere, keeping
  /// `crop_margin` [D] above it (for every kept field and /fields/z alike).
  bool crop = true;
  double crop_margin = 1.0;
  /// Store the kept cross-section fields as 32-bit floats (7 significant digits, far below the
  /// fields' statistical errors; half the bytes). Recorded in /fields@precision.
  bool float32_fields = false;
};

/// The regime label, classified again at export with this build's criteria (regime.hpp) from the
/// file's summary scalars and its phi_smoothed and streamfunction fields. The label is replaced
/// only when the core and roll centres found again equal those the run wrote (reproduced); the
/// run's own label is then kept as /summary@regime_at_run, and /summary@regime_classified_by
/// says which code gave the label. So a classifier fixed after a run does not leave stale labels
/// in shared summaries.
struct RegimeCheck {
  std::string before, after; ///< the input's label, the label written
  bool reproduced = false;   ///< the inputs found again equal the run's
  std::string note;          ///< why the label was or was not classified again
};

/// What an export kept and dropped of /fields (also recorded in the attributes of /fields).
struct ExportReport {
  RegimeCheck regime;
  std::vector<std::string> kept_fields;    ///< 2-D fields written, in name order
  std::vector<std::string> dropped_fields; ///< by this export or an earlier one, in name order
  std::size_t n_z_original = 0, n_z = 0;   ///< grid rows of the run / of the output
  double z_max_original = 0, z_max = 0;    ///< top edge of the grid of the run / of the output
  /// Every dropped row of every kept field is a copy of its top kept row (nothing lost).
  bool crop_lossless = true;
};

/// The cross-section fields kept by default: those the project's readers use (notebooks,
/// chute_nb.py, the tests): phi, phi_smoothed, vx, vy, vz, T, vorticity, streamfunction. The
/// rest (rho, the components T_ab, the stress tensors) is dropped unless asked for.
const std::vector<std::string>& default_export_fields();

/// Copies `in` to `out` without /checkpoint (and without /particles unless asked): scene,
/// parameters, provenance, observables, diagnostics, the selected fields (cropped in z) and
/// /summary, with every whole numeric dataset and every kept field re-written shuffled +
/// gzip-compressed (bitwise the same values). The copy records where it came from in
/// /provenance (exported_from, export_command; a re-export keeps the first ones as
/// original_exported_from, original_export_command) and in /fields what was dropped and cropped
/// (dropped_fields, crop, crop_lossless, n_z, z_min, z_max, n_z_original, z_max_original). An
/// export can be exported again (the committed summaries). `chute dem info` and every reader of the
/// summary read it like the run file; it cannot be resumed. Throws InputError for a
/// missing/foreign/unfinished input, an unknown field name or an existing output.
ExportReport export_run(const std::string& in, const std::string& out,
                        const ExportOptions& options);

} // namespace chute::dem::io
