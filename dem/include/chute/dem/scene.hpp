#pragma once
// The declarative, validated description of a chute run. Loaded from TOML (schema in
// docs/scenes.md); every key has a type, a default and an allowed range, and anything else is
// refused before a run starts, with a message naming the key, the value and the allowed range.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace chute::dem {

/// Coefficients of one contact type (grain-grain or grain-wall), as the user gave them.
struct ContactTypeSpec {
  double restitution = 0.0;            ///< normal restitution e_n, (0, 1]
  double tangential_restitution = 0.0; ///< beta_0 of a sticking collision, (-1, 1]
  double friction = 0.0;               ///< Coulomb mu >= 0
  std::optional<double> kt_over_kn;    ///< expert: k_t / k_n directly (LAMMPS convention)
  std::optional<double> gamma_n;       ///< expert: normal damping rate (force = m_eff gamma_n v)
  std::optional<double> gamma_t;       ///< expert: tangential damping rate
};

/// The most cells a cross-section grid may have (output.field_dy, field_dz, field_zmax): scenes
/// asking for more are refused at parsing.
inline constexpr double kMaxFieldCells = 5e7;

struct Scene {
  // [geometry]
  double length = 20.0;
  bool periodic_y = false;
  double width = 68.0; ///< channel width between the side walls, or the period when periodic_y
  double holdup = 6.0; ///< H: depth-integrated volume fraction, N = 6 H L W / pi
  double angle = 0.0;  ///< radians (scene key geometry.angle_deg)
  // [grain], [wall]
  ContactTypeSpec grain, wall;
  // [contact]
  double stiffness = 2e5;                ///< k_n [m g / D], grain-grain
  std::optional<double> wall_stiffness;  ///< k_n of grain-wall contacts (default: stiffness)
  double steps_per_collision = 50.0;     ///< dt = t_c,min / steps_per_collision
  std::optional<double> dt;              ///< explicit time step (overrides steps_per_collision)
  double skin = 0.2;                     ///< Verlet skin [D]
  double near_skin = 0.02;               ///< skin of the near list inside the Verlet list [D]; 0: none
  bool calibrate_discrete = true;        ///< tune gamma_n, k_t so the *measured* e, beta hit targets
  bool limit_damping = true;             ///< clamp F_n >= 0 (see normal_spring_dashpot.hpp)
  std::string force_loop = "auto";       ///< "auto" | "general" (the full frictional variant)
  // [run]
  double duration = 2.0;
  std::uint64_t seed = 1;
  std::string mode = "duration"; ///< "duration" | "until_steady"
  double max_duration = 5000.0;
  double average_window = 30.0;
  double checkpoint_interval = 50.0;       ///< time units between checkpoints (0: off)
  double checkpoint_wall_seconds = 600.0;  ///< wall-clock seconds between checkpoints (0: off)
  double steady_tolerance = 0.01;
  double steady_window = 100.0;
  int threads = 0; ///< 0: OpenMP default
  // [output]
  double series_interval = 0.5;
  double snapshot_interval = 0.0; ///< 0: only the final snapshot
  double sample_interval = 0.05;  ///< diagnostics sampling period during the averaging window
  std::vector<std::string> diagnostics;
  double field_dy = 0.5, field_dz = 0.1, field_zmax = 40.0;
  std::string cg_kernel = "gaussian"; ///< "gaussian" | "bins"
  double cg_width = 0.1;              ///< Gaussian width w [D] (Weinhart et al. 2012)
  double cg_cutoff = 3.0;             ///< kernel cut-off in units of w
  // [initial]
  std::string lammps_data; ///< start from a LAMMPS data file (atom_style sphere)
  std::string run_file;    ///< start from the checkpoint of a chute run file (a continuation)
  double initial_speed = 0.5;
  // [limits]
  double max_overlap = 0.1; ///< tripwire, fraction of D
  double max_speed = 500.0; ///< tripwire, sqrt(gD)

  std::string origin;    ///< file name or "<embedded default>"
  std::string toml_text; ///< the full validated scene (defaults filled in), as TOML

  bool has_side_walls() const noexcept { return !periodic_y; }
  bool wants(const std::string& diagnostic) const;
  double angle_deg() const noexcept;
  /// Number of grains from the holdup: N = 6 H L W / pi (H = N V_grain / (L W), V_grain = pi/6).
  std::size_t grain_count() const noexcept;
};

/// Parses and validates TOML text; `overrides` are "dotted.key=value" strings applied first.
/// Throws chute::InputError on any problem.
Scene parse_scene(const std::string& text, const std::string& origin,
                  const std::vector<std::string>& overrides = {});
Scene load_scene_file(const std::string& path, const std::vector<std::string>& overrides = {});
/// The embedded default: the paper's geometry at H = 6, theta = 27 deg (scenes/default.toml).
Scene default_scene(const std::vector<std::string>& overrides = {});
const std::string& default_scene_text();

/// One documented scene key: for `chute dem keys` and the table in docs/scenes.md.
struct SceneKeyDoc {
  std::string key, type, default_value, range, doc;
};
std::vector<SceneKeyDoc> scene_key_docs();

} // namespace chute::dem
