#!/usr/bin/env python3
"""A run imported from LAMMPS against chute's own run of the same scene (tests/scripts/lammps_bridge.sh).

usage: lammps_agree.py CHUTE.h5 LAMMPS.h5 TOLERANCE [--label L] [--fields-tol T]

Compares, over the whole (short, still deterministic) run:
  V_L(t)            the series, |a - b| / max(|a|, 0.1)  (V_L starts near 0: an absolute floor of
                    0.1 sqrt(gD), which is 1 % of the speed reached)
  wall forces       each wall's force series, |F_a - F_b| / max(|F_a|, |F_b|) at each time (0
                    when no grain touches the wall in either run)
  elastic energy    the series, |a - b| / max(|a|, |b|) (0 when both are 0); the imported
                    one holds the tangential springs of the pairs at their Coulomb cap at a
                    lower bound (/observables/elastic_energy@includes), reported apart
  fields            each /fields map common to both, max |a - b| / max |a| over the finite
                    cells; the cells that are NaN (no grains) must be the same in both. Maps
                    that are ratios to the density (velocities, temperatures, vorticity) are
                    judged where phi >= PHI_MIN: in the flow's thin edge a cell holds the tail
                    of one grain's kernel, and a ratio of two tiny sums is not a mean
Prints one line per quantity (the largest difference) and exits 1 when any exceeds TOLERANCE (the
/fields maps: T when --fields-tol is given).
"""
import sys

import h5py
import numpy as np

PHI_MIN = 0.05
RATIO = ("vx", "vy", "vz", "T", "Txx", "Txy", "Txz", "Tyy", "Tyz", "Tzz", "vorticity")


def series(f, name):
    g = f["observables"][name]
    return np.asarray(g["step"]), np.asarray(g["value"])


def main():
    a_path, b_path, tol = sys.argv[1], sys.argv[2], float(sys.argv[3])
    opts = dict(zip(sys.argv[4::2], sys.argv[5::2]))
    label = opts.get("--label", b_path)
    fields_tol = float(opts.get("--fields-tol", tol))
    worst = {}
    with h5py.File(a_path, "r") as a, h5py.File(b_path, "r") as b:
        engine = b["provenance"].attrs.get("engine", b"")
        if (engine.decode() if isinstance(engine, bytes) else engine) != "LAMMPS":
            sys.exit(f"{b_path}: /provenance@engine is not LAMMPS")
        sa, va = series(a, "V_L")
        sb, vb = series(b, "V_L")
        if not np.array_equal(sa, sb):
            sys.exit(f"series steps differ: {sa} vs {sb}")
        worst["V_L(t)"] = float(np.max(np.abs(va - vb) / np.maximum(np.abs(va), 0.1)))
        for w in ("force_base", "force_wall_low", "force_wall_high"):
            if w not in a["observables"]:
                continue
            fa, fb = series(a, w)[1], series(b, w)[1]
            scale = np.maximum(np.linalg.norm(fa, axis=1), np.linalg.norm(fb, axis=1))
            diff = np.linalg.norm(fa - fb, axis=1)
            worst[w] = float(np.max(np.where(scale > 0, diff / np.where(scale > 0, scale, 1), 0)))
        ea, eb = series(a, "elastic_energy")[1], series(b, "elastic_energy")[1]
        if not (np.isfinite(ea).all() and np.isfinite(eb).all()):
            sys.exit("elastic_energy is not finite in both files")
        escale = np.maximum(np.abs(ea), np.abs(eb))
        worst["elastic_energy"] = float(
            np.max(np.where(escale > 0, np.abs(ea - eb) / np.where(escale > 0, escale, 1), 0)))
        info = {}  # reported, not judged: one contact more is 1/N, a count not a mean
        if "elastic_energy_inexact_part" in b["observables"]:
            part = series(b, "elastic_energy_inexact_part")[1]
            info["elastic_energy at a bound"] = float(np.max(part / np.where(eb > 0, eb, 1)))
        for name in ("wall_contacts", "pair_contacts"):
            ca, cb = series(a, name)[1], series(b, name)[1]
            info[name] = float(np.max(np.abs(ca - cb) / np.maximum(ca, 1)))
        phi = np.asarray(a["fields"]["phi"])
        common = sorted(k for k in a["fields"] if k in b["fields"] and a["fields"][k].ndim == 2)
        if not common:
            sys.exit("no /fields map in both files")
        missing = sorted(k for k in a["fields"] if a["fields"][k].ndim == 2 and k not in b["fields"])
        for k in common:
            fa, fb = np.asarray(a["fields"][k]), np.asarray(b["fields"][k])
            na, nb = np.isnan(fa), np.isnan(fb)
            if not np.array_equal(na, nb):
                worst[f"fields/{k} (NaN cells)"] = float(np.sum(na != nb)) / fa.size + 1.0
                continue
            if k in RATIO:
                keep = phi >= PHI_MIN
                fa, fb = np.where(keep, fa, np.nan), np.where(keep, fb, np.nan)
            if np.isnan(fa).all():
                continue  # no grains anywhere: nothing to compare
            m = np.nanmax(np.abs(fa))
            d = np.nanmax(np.abs(fa - fb))
            worst[f"fields/{k}"] = float(d / m) if m > 0 else float(d)
        sum_a, sum_b = a["summary"].attrs, b["summary"].attrs
    bad = []
    for k, v in worst.items():
        t = fields_tol if k.startswith("fields/") else tol
        flag = "ok" if v <= t else "EXCEEDS"
        print(f"{label}: {k:28s} max relative difference {v:.3e}  {flag}")
        if v > t:
            bad.append(k)
    for k, v in info.items():
        what = "largest share" if k.startswith("elastic") else "max relative difference"
        print(f"{label}: {k:28s} {what} {v:.3e}  (not judged)")
    print(f"{label}: fields only in chute's run (not imported): {', '.join(missing) or 'none'}")
    if bad:
        print(f"{label}: beyond {tol} (fields {fields_tol}): {', '.join(bad)}")
        sys.exit(1)


if __name__ == "__main__":
    main()
