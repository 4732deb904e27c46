#pragma once
// Inputs of the calibration: DEM run files (their /summary) and CSV tables.
//
// Every input file is either an HDF5 run file (chute::runfile) or a CSV table with a header
// line. The header decides the kind of table (documented in docs/calibration.md, "Inputs"):
//   friction table   Fr,mu,sigma[,boundary]          boundary = basal | wall (optional column)
//   scaling table    H,theta_deg,V_L,sigma
//   runs table       holdup,angle_deg[,width,wall_friction,steady,<key>,<key>_stderr ...]
//                    one row per run, <key> any summary scalar (V_L, V_b, V_w, Fr_b, Fr_w, mu_b,
//                    mu_w, lambda, T_b, g_b ...); an empty cell is a missing value.
// Lines starting with '#' and blank lines are ignored. Bad input (missing column, NaN, a
// non-number, Fr <= 0, sigma <= 0, ragged rows) is refused with chute::InputError naming the
// file, line, column and value.
#include <string>
#include <vector>

#include "chute/runfile/summary.hpp"

namespace chute::calibration {

enum class Boundary { basal, wall, unspecified };
std::string to_string(Boundary b);

/// One (Fr, mu) measurement of the effective friction at a boundary (paper, sec. 6).
struct FrictionPoint {
  double fr = 0.0;    ///< Froude number V_boundary / sqrt(g H cos theta)
  double mu = 0.0;    ///< effective friction (tangential / normal stress)
  double sigma = 0.0; ///< standard error of mu (errors of Fr are neglected)
  Boundary boundary = Boundary::unspecified;
  std::string source; ///< run path or "file.csv:line"
};

/// One mean-velocity measurement for the scaling law (paper, sec. 3).
struct ScalingPoint {
  double holdup = 0.0; ///< H/D
  double theta = 0.0;  ///< radians
  double v_l = 0.0;    ///< V_L / sqrt(gD)
  double sigma = 0.0;  ///< standard error of V_L
  std::string source;
};

struct SkippedInput {
  std::string source;
  std::string reason;
};

/// All inputs of one command, sorted by kind.
struct InputSet {
  std::vector<runfile::RunSummary> runs;      ///< steady runs only (from run files or runs tables)
  std::vector<SkippedInput> skipped;          ///< runs not used, with the reason
  std::vector<std::string> unsteady_included; ///< not-steady runs used (--include-unsteady)
  std::vector<FrictionPoint> friction_points; ///< from friction tables
  std::vector<ScalingPoint> scaling_points;   ///< from scaling tables
  std::vector<std::string> friction_tables, scaling_tables, run_sources;
};

/// Reads every path (run file or CSV table). Throws chute::InputError for an unreadable or
/// malformed input; non-steady runs are listed in `skipped`, unless `include_unsteady` (the
/// closures are local relations, usable on a slowly accelerating flow as quasi-steady data;
/// such runs are then listed in `unsteady_included` so every report says so).
InputSet read_inputs(const std::vector<std::string>& paths, bool include_unsteady = false);

/// A parsed CSV table (header + rows of raw cells).
struct CsvTable {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::size_t> lines; ///< line number of each row (1-based)
  bool has(const std::string& column) const;
  std::size_t column(const std::string& column) const; ///< throws InputError when missing
  /// A finite number; throws InputError naming file:line, column and the cell otherwise.
  double number(std::size_t row, std::size_t column) const;
  std::string where(std::size_t row) const; ///< "file.csv:LINE"
};
CsvTable read_csv(const std::string& path);
CsvTable parse_csv(const std::string& text, const std::string& path);

enum class TableKind { friction, scaling, runs };
/// Which kind of table a header describes; throws InputError listing the accepted headers.
TableKind table_kind(const CsvTable& t);

std::vector<FrictionPoint> friction_points_from_table(const CsvTable& t);
std::vector<ScalingPoint> scaling_points_from_table(const CsvTable& t);
std::vector<runfile::RunSummary> runs_from_table(const CsvTable& t);

/// Friction points of steady runs: (Fr_b, mu_b) basal and (Fr_w, mu_w) wall. Fr is the stored
/// Fr_b / Fr_w, else computed from V_b / V_w, H and theta (chute::laws::froude). A run without
/// the keys, or without a positive standard error, contributes no point; the reason is added
/// to `skipped`.
std::vector<FrictionPoint> friction_points_from_runs(const std::vector<runfile::RunSummary>& runs,
                                                     std::vector<SkippedInput>& skipped);
std::vector<ScalingPoint> scaling_points_from_runs(const std::vector<runfile::RunSummary>& runs,
                                                   std::vector<SkippedInput>& skipped);

/// Wall friction of the runs (mu_sat default): the common value, NaN when no run records one;
/// throws InputError when the runs disagree (then mu_sat must be given).
double common_wall_friction(const std::vector<runfile::RunSummary>& runs);

} // namespace chute::calibration
