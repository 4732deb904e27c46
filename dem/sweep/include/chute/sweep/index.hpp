#pragma once
// The index of a set of runs (DIR/index.csv and DIR/index.h5): one row per run with its varied
// values and its summary numbers, the table the notebooks and the calibration read. Columns, in
// this order:
//   run, file, status, <one per varied key, dotted name>,
//   state, steady (0/1), steady_since, regime, duration, holdup, angle_deg, length, width,
//   grain_friction, wall_friction, stiffness,
//   then for every scalar key found in any run's summary, sorted: K, K_stderr.
// Unknown or missing: an empty cell in the CSV, NaN (numbers) or "" (text) in HDF5.
// CSV: RFC 4180 (CRLF, a header row, fields quoted when they hold , " CR or LF), numbers %.10g.
// HDF5: root attributes chute_format = "chute-sweep-index", chute_format_version = 1,
// code_version, command, created, grid_toml (a sweep's); one 1-D dataset per column under /runs
// (float64, or variable-length UTF-8 strings), /runs@columns listing their order.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "chute/runfile/summary.hpp"
#include "chute/sweep/grid.hpp"

namespace chute::sweep {

inline constexpr const char* kIndexFormatName = "chute-sweep-index";
inline constexpr int kIndexFormatVersion = 1;

/// One run of the index, before it becomes a row.
struct IndexEntry {
  std::string run;                            ///< run id, or the file's stem
  std::string file;                           ///< run file, relative to the index directory
  std::string status;                         ///< pending | running | done | failed | interrupted
  std::vector<VaryValue> vary;                ///< one per varied key (none when not a sweep)
  std::optional<runfile::RunSummary> summary; ///< absent: no readable run file yet
};

struct IndexColumn {
  std::string name;
  bool numeric = false;
  std::vector<double> numbers;    ///< numeric columns
  std::vector<std::string> texts; ///< text columns
};

struct IndexTable {
  std::vector<IndexColumn> columns;
  std::size_t rows = 0;
  const IndexColumn* find(const std::string& name) const;
};

/// The fixed columns after the varied ones (state .. stiffness).
const std::vector<std::string>& fixed_summary_columns();

IndexTable build_index(const std::vector<std::string>& vary_keys,
                       const std::vector<IndexEntry>& entries);

/// The table as RFC 4180 CSV text.
std::string to_csv(const IndexTable& table);
/// A Markdown table of the index for people: run, holdup, angle, k_n, state, regime, duration,
/// steady_since, then `value ± stderr` (4 significant digits) of V_L, V_b, V_w, mu_b, mu_w,
/// lambda, balance_residual and final_acceleration; a column no run has is left out.
std::string to_markdown(const IndexTable& table);
/// Parses RFC 4180 CSV text into rows of fields (CRLF or LF line ends). Throws InputError.
std::vector<std::vector<std::string>> parse_csv(const std::string& text);

struct IndexMeta {
  std::string command;
  std::string created;
  std::string grid_toml; ///< a sweep's grid text ("" when the index is not a sweep's)
};

/// Both write a temporary file and rename it over `path` (readers never see half a file).
void write_index_csv(const std::filesystem::path& path, const IndexTable& table);
void write_index_h5(const std::filesystem::path& path, const IndexTable& table,
                    const IndexMeta& meta);
/// Reads index.h5 back (tests, tools). Throws InputError for a file that is not an index.
IndexTable read_index_h5(const std::filesystem::path& path, IndexMeta* meta = nullptr);

} // namespace chute::sweep
