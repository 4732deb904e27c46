#pragma once
// Helpers shared by the sweep's translation units (not installed).
#include <filesystem>
#include <optional>
#include <string>

#include "chute/runfile/summary.hpp"
#include "chute/sweep/state.hpp"

namespace chute::sweep::detail {

/// DIR/sweep.toml: what the sweep was made from.
struct SweepMeta {
  std::string name, grid, created;
};
SweepMeta read_meta(const std::filesystem::path& dir);

std::string read_file(const std::filesystem::path& p);
/// A tripped file's /tripwire reason and every file's stiffness, into `f`.
void fill_trip_facts(const std::filesystem::path& path, const runfile::RunSummary& s,
                     RunFileState& f);
/// Probes a run file and reads its summary when it can.
void read_run(const std::filesystem::path& path, RunFileState& f,
              std::optional<runfile::RunSummary>& s);
/// `file` relative to `dir` (generic separators), or absolute when it cannot be.
std::string relative_to(const std::filesystem::path& file, const std::filesystem::path& dir);

/// %.6g
std::string number(double v);

} // namespace chute::sweep::detail
