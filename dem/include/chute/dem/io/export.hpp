#pragma once
// `chute dem export`: the summary copy of a run file, the form committed under data/ and shared.
#include <string>

namespace chute::dem::io {

struct ExportOptions {
  bool keep_particles = false; ///< keep /particles (snapshots); /checkpoint is always dropped
  bool overwrite = false;
  int deflate_level = 6; ///< gzip level for the copied whole datasets (0: none)
};

/// Copies `in` to `out` without /checkpoint (and without /particles unless asked): scene,
/// parameters, provenance, observables, diagnostics, fields and /summary, with every whole
/// numeric dataset re-written shuffled + gzip-compressed (bitwise the same values). The copy
/// records where it came from in /provenance (exported_from, export_command). `chute dem info`
/// and every reader of the summary read it like the run file; it cannot be resumed.
/// Throws InputError for a missing/foreign/unfinished input or an existing output.
void export_run(const std::string& in, const std::string& out, const ExportOptions& options);

} // namespace chute::dem::io
