#pragma once
// LAMMPS data files, atom_style sphere, so that a chute scene and a LAMMPS run can start from the
// identical packing (scene key initial.lammps_data). Only what a granular bed needs is read:
//   header  "N atoms", "N atom types", "xlo xhi", "ylo yhi", "zlo zhi" (others refused by name)
//   Atoms   id type diameter density x y z [ix iy iz]    (mass = density pi/6 d^3)
//   Velocities (optional)  id vx vy vz [wx wy wz]
//   Masses  (optional, ignored: a sphere's mass is its density times its volume)
// Every problem is an InputError naming the file, the line and what is wrong.
#include <string>

#include "chute/dem/particles.hpp"

namespace chute::dem {

/// The simulation box of a data file (LAMMPS's xlo xhi etc.).
struct LammpsBox {
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0, zlo = 0, zhi = 0;
};

/// Reads an atom_style sphere data file. Grains are returned sorted by atom id; radius = d/2,
/// mass = density pi/6 d^3, angular velocity from the Velocities section when it has 7 columns,
/// periodic image flags (ix, iy) when given. `box`, when not null, receives the box.
Particles read_lammps_data(const std::string& path, LammpsBox* box = nullptr);

/// Writes `p` as an atom_style sphere data file that read_lammps_data (and LAMMPS's read_data)
/// reads back exactly: numbers with 17 significant digits, one atom type, image flags, and a
/// Velocities section with spins.
void write_lammps_data(const std::string& path, const Particles& p, const LammpsBox& box,
                       const std::string& title = "chute packing");

} // namespace chute::dem
