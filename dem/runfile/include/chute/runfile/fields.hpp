#pragma once
// The cross-section fields of a run file, /fields (layout in docs/diagnostics.md, "HDF5 layout
// of the diagnostics"): cell centres y (n_y) and z (n_z), attributes dy, dz, width, periodic_y,
// and 2-D maps of shape [n_z][n_y] (rows z, columns y). Maps come back as doubles whatever the
// stored precision (`chute dem export --float32-fields` keeps them as float32). HDF5 only, no
// engine, like summary.hpp.
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace chute::runfile {

/// The engine refuses field grids of more cells (output.field_dy/field_dz, kMaxFieldCells);
/// a header claiming more is damaged, and is refused before anything is allocated.
inline constexpr std::size_t kMaxFieldGridCells = 50'000'000;

/// What /fields of a file holds, read without the maps.
struct FieldsInventory {
  bool present = false;          ///< the file has a /fields group
  std::vector<std::string> maps; ///< its 2-D datasets, by name
  std::string dropped;           ///< attribute dropped_fields (what an export left out), or ""
  bool has(const std::string& name) const;
};

/// The grid and the maps that were asked for.
struct CrossSectionFields {
  std::string path;
  std::size_t n_y = 0, n_z = 0;
  std::vector<double> y, z; ///< cell centres [D]
  double dy = 0.0, dz = 0.0, width = 0.0;
  bool periodic_y = false;
  std::string kernel;   ///< attribute kernel ("gaussian" or "bins"), "" if absent
  double cg_width = -1; ///< attribute cg_width [D], -1 if absent
  std::map<std::string, std::vector<double>> maps; ///< row-major [z][y]: index k * n_y + j

  bool has(const std::string& name) const { return maps.count(name) != 0; }
  /// The map `name`; InputError naming the file and the map when it was not read.
  const std::vector<double>& map(const std::string& name) const;
};

/// Lists /fields of a run file. InputError for a file that is not readable HDF5.
FieldsInventory inspect_fields(const std::string& path);

/// Reads the grid and the maps `required` and, where present, `optional`. InputError naming
/// the file and the dataset or attribute for: no /fields, a missing grid attribute (dy, dz,
/// width) or non-positive one, y or z not 1-D or too large, cell centres off the grid they
/// declare, a required map absent, or any map read that is not numbers of shape [n_z][n_y].
CrossSectionFields read_fields(const std::string& path, const std::vector<std::string>& required,
                               const std::vector<std::string>& optional = {});

} // namespace chute::runfile
