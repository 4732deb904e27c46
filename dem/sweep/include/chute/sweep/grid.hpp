#pragma once
// A sweep grid (`chute sweep run GRID.toml`): a base scene and lists of values for some of its
// keys; every combination (cartesian product) is one run. The grid is validated in full before
// anything is written or run: every varied key must be a scene key, and every combination must
// be a valid scene (the scene parser of chute::dem checks it, so a value is refused with the
// same message, naming key, value and allowed range, as `chute dem run --set` would give).
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "chute/dem/scene.hpp"

namespace chute::sweep {

/// One value of a varied key.
struct VaryValue {
  std::string toml;     ///< as TOML, for the scene: 4, 30.5, "periodic", ["fields"]
  std::string text;     ///< as a cell (index, run id): 4, 30.5, periodic, [fields]
  bool numeric = false; ///< integer, float or boolean (bool as 0/1)
  double number = std::numeric_limits<double>::quiet_NaN();
};

/// One varied key with its values, in file order.
struct VaryAxis {
  std::string key; ///< dotted scene key, e.g. geometry.holdup
  std::vector<VaryValue> values;
};

struct Grid {
  std::string path;        ///< the grid file ("" when parsed from text)
  std::string name;        ///< `name`, default: the grid file's stem
  std::string text;        ///< the grid file's text, stored in DIR/grid.toml
  std::string base_text;   ///< the base scene as TOML text
  std::string base_origin; ///< the base file, "<grid>[base]" or "<embedded default>"
  std::string base_dir;    ///< directory that relative paths in the base are relative to
  std::vector<VaryAxis> axes;
  /// Keys set in the base and varied too (the vary values win; reported as a note).
  std::vector<std::string> overridden;
  /// [stiffen] ladder: contact.stiffness values, increasing. A run that trips the overlap guard
  /// goes on from its tripped state at the next value above its own k_n (initial.run_file);
  /// empty: a tripped run fails.
  std::vector<double> stiffen_ladder;
  /// engine = "chute" | "lammps": who steps every point (a [vary] "engine" axis chooses per
  /// point instead). LAMMPS points run `chute dem run-lammps` with the [lammps] settings.
  std::string engine = "chute";
  int lammps_ranks = 1;                   ///< [lammps] ranks: mpirun -np K lmp
  std::string lammps_lmp = "lmp";         ///< [lammps] lmp
  std::string lammps_mpirun = "mpirun";   ///< [lammps] mpirun
  std::vector<std::string> lammps_accept; ///< [lammps] accept: export-lammps --accept names

  std::size_t size() const noexcept; ///< number of combinations (1 when nothing is varied)
};

/// One combination: which value of each axis, and the run's id.
struct Combination {
  std::size_t index = 0;
  std::string id;                  ///< r0003_holdup-4_angle_deg-30
  std::vector<std::size_t> choice; ///< value index per axis
};

/// Parses a grid. `load_base`: read and check the base scene's text (off for `sweep status`,
/// which needs only the axes). Throws chute::InputError naming the grid key at fault.
Grid parse_grid(const std::string& text, const std::string& path, bool load_base = true);
Grid load_grid_file(const std::string& path, bool load_base = true);

/// Every combination, deterministic order: axes in file order, the last axis varying fastest.
std::vector<Combination> combinations(const Grid& grid);

/// The engine of one combination: its "engine" axis value, else the grid's engine.
std::string engine_of(const Grid& grid, const Combination& c);

/// The `key=value` overrides of one combination (applied to the base scene; not the engine).
std::vector<std::string> overrides_of(const Grid& grid, const Combination& c);

/// A combination expanded to a full, validated scene.
struct ExpandedRun {
  Combination combination;
  dem::Scene scene;
  std::string scene_file_text; ///< runs/<id>.toml: a comment header, then the full scene
};

/// Expands and validates every combination; throws chute::InputError naming the combination,
/// the key, the value and the allowed range of the first bad one (and how many are bad).
std::vector<ExpandedRun> expand(const Grid& grid);

/// "geometry.holdup = 4, geometry.angle_deg = 30"
std::string describe(const Grid& grid, const Combination& c);

} // namespace chute::sweep
