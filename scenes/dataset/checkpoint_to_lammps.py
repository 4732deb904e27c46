#!/usr/bin/python3
"""Writes the grains of a chute run file's /checkpoint (positions, image flags, velocities, spins)
as a LAMMPS data file (atom_style sphere, the layout read by initial.lammps_data), so that a new
run can continue a state whose own run cannot be resumed (e.g. one stopped by a tripwire) under
other run limits. What the data file cannot carry is lost, and a run started from it says so in
its scene: the tangential springs of the contacts (pair and wall history start at zero) and the
time (the new run starts at t = 0).

  checkpoint_to_lammps.py RUN.h5 OUT.data
Only /usr/bin/python3 with h5py and numpy (Debian packages).
"""
import math
import sys

import h5py
import numpy as np


def main(run, out):
    with h5py.File(run, "r") as f:
        c = f["checkpoint"]
        x, v, w = c["x"][:], c["v"][:], c["w"][:]
        r, m, ids = c["r"][:], c["m"][:], c["id"][:]
        ix, iy = c["img_x"][:], c["img_y"][:]
        t = float(c.attrs["time"])
        scene = f["parameters"].attrs
        L = float(f["summary"].attrs["length"])
        W = float(f["summary"].attrs["width"])
    d = 2.0 * r
    rho = m / (math.pi / 6.0 * d ** 3)
    order = np.argsort(ids)
    with open(out, "w") as o:
        o.write(f"chute checkpoint of {run} at t = {t!r} (atom_style sphere; tangential springs not kept)\n\n")
        o.write(f"{len(x)} atoms\n1 atom types\n\n")
        o.write(f"0 {L!r} xlo xhi\n0 {W!r} ylo yhi\n0 {float(x[:, 2].max() + 1.0)!r} zlo zhi\n\n")
        o.write("Atoms # sphere\n\n")
        for k in order:
            o.write(f"{int(ids[k]) + 1} 1 {d[k]!r} {rho[k]!r} {x[k, 0]!r} {x[k, 1]!r} {x[k, 2]!r} "
                    f"{int(ix[k])} {int(iy[k])} 0\n")
        o.write("\nVelocities\n\n")
        for k in order:
            o.write(f"{int(ids[k]) + 1} {v[k, 0]!r} {v[k, 1]!r} {v[k, 2]!r} {w[k, 0]!r} {w[k, 1]!r} {w[k, 2]!r}\n")
    print(f"{out}: {len(x)} grains of {run} at t = {t:.6g}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
