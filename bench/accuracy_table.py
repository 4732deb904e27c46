#!/usr/bin/python3
"""Tabulator of bench/accuracy_cost.sh (issue 5): what accuracy costs in time (DEM).

Reads the run files listed in the manifest (study,value,kn,spc[,seed],path) and the long window
run, writes one CSV row per (study, knob value, quantity) and prints markdown tables.

  stiffness / resolution: V_L, mu_b, mu_w, layering_index of each point. One seed: the run
    summary's value and standard error. Several seeds (an ensemble, one run per seed): the mean
    over the seeds and its standard error from their spread, std / sqrt(n), which contains the
    within-run noise and the scatter between trajectories (a flow with more than one state
    scatters far beyond its runs' block errors); the mean within-run stderr / sqrt(n) is written
    next to it (within_stderr) so the two can be compared. error = value - reference (the
    stiffest k_n / the finest steps_per_collision), sigma = sqrt(stderr^2 + stderr_ref^2),
    z = error / sigma.
  window: the long run's averaging span is tiled with consecutive windows of w time units; each
    window's estimate is computed as the run does it (V_L: mean of the sampled V_L; mu_b, mu_w:
    ratios of mean forces, /diagnostics/series; layering_index: from phi_z of the particle
    snapshots by exact sphere-slab volumes, the definition of diag_layering.cpp); error = rms over
    the windows of (estimate - whole-span estimate), stderr = mean in-window block-average
    stderr (Flyvbjerg-Petersen, as statistics.hpp), wall time = w x the run's seconds per time
    unit.
The CSV starts with '# ' provenance lines (machine, date, commit, command; SMOKE=1 marks a
pipeline check). Only /usr/bin/python3 with numpy and h5py (Debian packages).
"""
import argparse
import csv
import math
import sys

import h5py
import numpy as np

QUANTITIES = ["V_L", "mu_b", "mu_w", "layering_index"]
COLUMNS = ["study", "value", "kn", "steps_per_collision", "dt", "steps", "sim_time", "avg_window",
           "n_windows", "wall_s", "steady", "steady_since", "quantity", "mean", "stderr",
           "ref_mean", "ref_stderr", "error", "rel_error", "z", "n_seeds", "within_stderr",
           "seed_values"]


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def read_run(path):
    with h5py.File(path, "r") as f:
        s = f["summary"].attrs
        run = {
            "dt": float(f["parameters"].attrs["dt"]),
            "wall_s": float(f["provenance"].attrs["wall_seconds"]),
            "sim_time": float(s["duration"]),
            "steady": int(s["steady"]),
            "steady_since": float(s["steady_since"]),
            "avg_window": float(f["run"].attrs["average_end"]) - float(f["run"].attrs["average_start"]),
            "state": text(s["state"]),
        }
        run["steps"] = int(round(run["sim_time"] / run["dt"]))
        for q in QUANTITIES:
            run[q] = (float(s[q]) if q in s else math.nan,
                      float(s[q + "_stderr"]) if q + "_stderr" in s else math.nan)
    return run


def ensemble(runs):
    """Per quantity (mean, stderr, within_stderr, per-seed values) over one point's seed runs."""
    out = {}
    for q in QUANTITIES:
        v = np.array([r[q][0] for r in runs], dtype=float)
        se = np.array([r[q][1] for r in runs], dtype=float)
        n = len(v)
        within = float(np.sqrt(np.nanmean(se ** 2) / n)) if np.isfinite(se).any() else math.nan
        spread = float(np.std(v, ddof=1) / math.sqrt(n)) if n > 1 else float(se[0])
        out[q] = (float(np.mean(v)), spread, within, v)
    return out


def block_stderr(x):
    """statistics.hpp block_average: the largest estimate with at least 4 blocks."""
    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return math.nan
    m, best = x.mean(), 0.0
    while len(x) >= 4:
        best = max(best, math.sqrt(((x - m) ** 2).sum() / (len(x) - 1) / len(x)))
        x = 0.5 * (x[0:len(x) // 2 * 2:2] + x[1:len(x) // 2 * 2:2])
    if best == 0 and len(x) >= 2:
        best = math.sqrt(((x - m) ** 2).sum() / (len(x) - 1) / len(x))
    return best


def ratio(a, b):
    """<a>/<b> and its stderr by the delta method (statistics.hpp ratio_average)."""
    r = a.mean() / b.mean()
    return r, block_stderr((a - r * b) / b.mean())


def slab_volumes(zc, r, edges):
    """Volume of each sphere (centre zc, radius r) in each slab [edges[k], edges[k+1])."""
    def prim(u):  # pi * integral of (r^2 - u^2) du, u clipped to the sphere
        u = np.clip(u, -r[:, None], r[:, None])
        return math.pi * (r[:, None] ** 2 * u - u ** 3 / 3.0)
    F = prim(edges[None, :] - zc[:, None])
    return (F[:, 1:] - F[:, :-1]).sum(axis=0)


def layering_index(z, phi, dz, threshold=0.05):
    """diag_layering.cpp: fraction of layers [i, i+1) (i >= 1, top below z_95) whose mean phi_z
    exceeds its minimum by more than the threshold."""
    total = np.nansum(phi) * dz
    if not total > 0:
        return math.nan
    cum, z95 = 0.0, z[-1] + 0.5 * dz
    for k in range(len(phi)):
        if np.isfinite(phi[k]):
            cum += phi[k] * dz
        if cum >= 0.95 * total:
            z95 = z[k] + 0.5 * dz
            break
    layers = layered = 0
    i = 1
    while i + 1 <= z95 + 1e-9:
        sel = (z >= i) & (z < i + 1) & np.isfinite(phi)
        if sel.any():
            layers += 1
            layered += (phi[sel].mean() - phi[sel].min() - threshold) > 0
        i += 1
    return layered / layers if layers else math.nan


def window_study(path, transient, windows):
    with h5py.File(path, "r") as f:
        ser = {k: f["diagnostics/series"][k][:] for k in f["diagnostics/series"]}
        t = ser["time"]
        nb = -ser["Fb_z"]
        fwx = ser["Flo_x"] + ser["Fhi_x"]
        nw = -ser["Flo_y"] + ser["Fhi_y"]
        pos = f["particles/all/position"]
        ts = pos["time"][:]
        fa = f["fields"].attrs
        zc_grid = f["fields/z"][:]
        dz = float(fa["dz"])
        area = float(fa["length"]) * float(fa["width"])
        r = f["checkpoint/r"][:] if "checkpoint/r" in f else None
        edges = np.concatenate([zc_grid - 0.5 * dz, [zc_grid[-1] + 0.5 * dz]])
        keep = ts > float(f["run"].attrs["average_start"]) + 1e-9
        phis, tphi = [], ts[keep]
        for k in np.nonzero(keep)[0]:
            x = pos["value"][k]
            rr = r if r is not None else np.full(len(x), 0.5)
            phis.append(slab_volumes(x[:, 2], rr, edges) / (area * dz))
        phis = np.array(phis)
        wall, dur = float(f["provenance"].attrs["wall_seconds"]), float(f["summary"].attrs["duration"])
        summ = {q: float(f["summary"].attrs[q]) for q in QUANTITIES}
        dt = float(f["parameters"].attrs["dt"])
        a0, a1 = float(f["run"].attrs["average_start"]), float(f["run"].attrs["average_end"])
    # The run's own averaging span (samples at (a0, a1]); windows tile it from its start.
    transient = max(transient, a0)
    end = a1 + 1e-9
    span = a1 - transient

    def estimates(a, b):
        m = (t > a + 1e-9) & (t <= b + 1e-9)
        mp = (tphi > a + 1e-9) & (tphi <= b + 1e-9)
        out = {"V_L": (ser["V_L"][m].mean(), block_stderr(ser["V_L"][m])),
               "mu_b": ratio(ser["Fb_x"][m], nb[m]), "mu_w": ratio(fwx[m], nw[m]),
               "layering_index": (layering_index(zc_grid, phis[mp].mean(axis=0), dz)
                                  if mp.any() else math.nan, math.nan)}
        return out
    whole = estimates(transient, a1)
    rows = []
    for w in sorted(windows) + [span]:
        n = int(math.floor(span / w + 1e-3))  # a window may end a few steps early
        if n < 1:
            continue
        ests = [estimates(transient + i * w, transient + (i + 1) * w) for i in range(n)]
        for q in QUANTITIES:
            vals = np.array([e[q][0] for e in ests], dtype=float)
            ses = np.array([e[q][1] for e in ests], dtype=float)
            err = math.sqrt(np.nanmean((vals - whole[q][0]) ** 2)) if n > 1 else 0.0
            rows.append({"study": "window", "value": w, "avg_window": w, "n_windows": n,
                         "wall_s": w * wall / dur, "steps": int(round(w / dt)), "dt": dt,
                         "sim_time": w, "quantity": q, "mean": float(np.nanmean(vals)),
                         "stderr": float(np.nanmean(ses)) if np.isfinite(ses).any() else math.nan,
                         "ref_mean": whole[q][0], "ref_stderr": whole[q][1], "error": err,
                         "rel_error": err / abs(whole[q][0]) if whole[q][0] else math.nan,
                         "z": err / np.nanmean(ses) if np.isfinite(ses).any() and np.nanmean(ses) > 0 else math.nan})
    check = [(q, summ[q], whole[q][0]) for q in QUANTITIES]
    return rows, check, wall / dur


def recommend(rows, study, against=None):
    """The decision rule of bench/results/2026-12-14-accuracy_cost-study.md ("Recommended
    default for calibration runs"): the cheapest setting whose error in each of V_L, mu_b, mu_w
    is at most half the one-run uncertainty s* of the reference setting (so it adds at most ~12 %
    to one run's error in quadrature).
    s* = the scatter of one run: the standard deviation over the seeds of the reference when
    there is an ensemble, else its run's stderr. An error above s*/2 is "inconclusive" when not
    resolved from noise (|z| < 2) and "fails" when resolved; neither qualifies: an error bar too
    wide to tell is not evidence that the knob is harmless.
    Returns (value or None, lines saying why each setting passes or fails)."""
    sr = [r for r in rows if r["study"] == study]
    if not sr:
        return None, []
    ref_rows = [r for r in rows if r["study"] == (against or study)]
    if not ref_rows:
        return None, []
    ref_v = max(r["value"] for r in ref_rows)
    s_star = {}
    for q in ("V_L", "mu_b", "mu_w"):
        r = next(r for r in ref_rows if r["value"] == ref_v and r["quantity"] == q)
        s_star[q] = r["stderr"] * math.sqrt(r["n_seeds"]) if r.get("n_seeds", 1) > 1 else r["stderr"]
    lines, chosen = [], None
    for v in sorted({r["value"] for r in sr},
                    key=lambda v: next(r["wall_s"] for r in sr if r["value"] == v)):
        why, ok = [], True
        for q in ("V_L", "mu_b", "mu_w"):
            r = next(r for r in sr if r["value"] == v and r["quantity"] == q)
            small = abs(r["error"]) <= 0.5 * s_star[q] or (v == ref_v and against is None)
            unresolved = math.isfinite(r["z"]) and abs(r["z"]) < 2
            ok = ok and small
            verdict = "ok" if small else ("inconclusive" if unresolved else "fails")
            why.append(f"{q} error {g(r['error'], 2)} vs s*/2 {g(0.5 * s_star[q], 2)}, "
                       f"z {g(r['z'], 2)} ({verdict})")
        wall = next(r["wall_s"] for r in sr if r["value"] == v)
        spc = next(r["steps_per_collision"] for r in sr if r["value"] == v)
        label = f"k_n {g(v)}, steps_per_collision {g(spc)}" if against else g(v)
        lines.append(f"- {label} (wall {g(wall, 3)} s): {'qualifies' if ok else 'does not qualify'}; "
                     + "; ".join(why))
        if ok and chosen is None:
            chosen = v
    return chosen, lines


def recommend_window(rows):
    """Rule 3 of the study (bench/results/2026-12-14-accuracy_cost-study.md): the shortest
    window whose rms error over the tiling is matched by its own mean in-window stderr
    (z <= 1.5 for V_L, mu_b, mu_w), i.e. whose error bar is honest."""
    sr = [r for r in rows if r["study"] == "window" and r["n_windows"] > 1]
    lines, chosen = [], None
    for v in sorted({r["value"] for r in sr}):
        zs = {q: next(r["z"] for r in sr if r["value"] == v and r["quantity"] == q)
              for q in ("V_L", "mu_b", "mu_w")}
        ok = all(math.isfinite(z) and z <= 1.5 for z in zs.values())
        lines.append(f"- w = {g(v)}: {'honest' if ok else 'error bar too small'} ("
                     + ", ".join(f"{q} z {g(z, 2)}" for q, z in zs.items()) + ")")
        if ok and chosen is None:
            chosen = v
    return chosen, lines


def g(x, p=4):
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{p}g}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manifest", required=True)
    ap.add_argument("--window-run")
    ap.add_argument("--transient", type=float, default=0)
    ap.add_argument("--windows", default="")
    ap.add_argument("--kn-ref", type=float)
    ap.add_argument("--spc-ref", type=float)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--note", action="append", default=[],
                    help="provenance line written as a leading '# ' comment of the CSV")
    a = ap.parse_args()

    man = list(csv.DictReader(open(a.manifest)))
    runs = {m["path"]: read_run(m["path"]) for m in man}
    rows = []
    seeds_of = {}
    refs = {}
    # "combined": (k_n, steps_per_collision) pairs off both axes (one pair per k_n), measured
    # against the stiffness study's reference.
    for study, key in (("stiffness", "kn"), ("resolution", "spc"), ("combined", "kn")):
        pts = {}
        for m in man:
            if m["study"] == study:
                pts.setdefault(float(m[key]), []).append(m)
        if not pts or (study == "combined" and "stiffness" not in refs):
            continue
        stats = {v: ensemble([runs[m["path"]] for m in ms]) for v, ms in pts.items()}
        R = refs["stiffness"] if study == "combined" else stats[max(pts)]  # stiffest / finest
        refs[study] = R
        for v in sorted(pts):
            ms = pts[v]
            rs = [runs[m["path"]] for m in ms]
            r, e = rs[0], stats[v]
            seeds_of[(study, v)] = [m.get("seed", "-") for m in ms]
            for q in QUANTITIES:
                mean, se, within, vals = e[q]
                rv, rse = R[q][0], R[q][1]
                err = mean - rv
                sig = math.hypot(se, rse) if math.isfinite(se) and math.isfinite(rse) else math.nan
                rows.append({"study": study, "value": v, "kn": float(ms[0]["kn"]),
                             "steps_per_collision": float(ms[0]["spc"]), "dt": r["dt"],
                             "steps": r["steps"], "sim_time": r["sim_time"],
                             "avg_window": r["avg_window"], "n_windows": 1,
                             "wall_s": float(np.mean([x["wall_s"] for x in rs])),
                             "steady": sum(x["steady"] for x in rs),
                             "steady_since": float(np.nanmedian([x["steady_since"] for x in rs]))
                             if any(math.isfinite(x["steady_since"]) for x in rs) else math.nan,
                             "quantity": q, "mean": mean,
                             "stderr": se, "ref_mean": rv, "ref_stderr": rse, "error": err,
                             "rel_error": err / abs(rv) if rv else math.nan,
                             "z": err / sig if sig and sig > 0 else math.nan,
                             "n_seeds": len(rs), "within_stderr": within,
                             "seed_values": ";".join(f"{x:.6g}" for x in vals)})
    check = None
    if a.window_run:
        wrows, check, per_unit = window_study(a.window_run, a.transient,
                                              [float(w) for w in a.windows.split()])
        for r in wrows:
            r.update(kn=a.kn_ref, steps_per_collision=a.spc_ref, steady=math.nan,
                     steady_since=math.nan)
        rows += wrows
    with open(a.csv, "w", newline="") as f:
        for note in a.note:
            f.write("# " + note.replace("\n", " ") + "\n")
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            r.setdefault("n_seeds", 1)
            r.setdefault("within_stderr", math.nan)
            r.setdefault("seed_values", "")
            w.writerow({k: (f"{r[k]:.10g}" if isinstance(r[k], float) else r[k]) for k in COLUMNS})

    titles = {"stiffness": "Stiffness k_n (steps_per_collision %g); error vs the stiffest" % (a.spc_ref or 0),
              "resolution": "Resolution steps_per_collision (k_n %g); error vs the finest" % (a.kn_ref or 0),
              "combined": "Combined settings (k_n, steps_per_collision); error vs the stiffest of the stiffness study",
              "window": "Averaging window (one long run at k_n %g, steps_per_collision %g); error = rms over the windows tiling the span vs the whole span" % (a.kn_ref or 0, a.spc_ref or 0)}
    for study in ("stiffness", "resolution", "combined", "window"):
        sr = [r for r in rows if r["study"] == study]
        if not sr:
            continue
        print(f"### {titles[study]}")
        print()
        ens = study != "window" and max(r["n_seeds"] for r in sr) > 1
        head = "| value | steps | wall s |" + ("" if study == "window" else
                                               (" seeds | steady |" if ens else " steady (since) |"))
        head += "".join(f" {q} +- se (error, z) |" for q in QUANTITIES)
        print(head)
        print("|" + "---|" * (head.count("|") - 1))
        for v in sorted({r["value"] for r in sr}):
            rr = {r["quantity"]: r for r in sr if r["value"] == v}
            r0 = rr[QUANTITIES[0]]
            label = g(v) + (f" ({r0['n_windows']} windows)" if study == "window" else
                            f" / {g(r0['steps_per_collision'])}" if study == "combined" else "")
            line = f"| {label} | {r0['steps']} | {g(r0['wall_s'], 3)} |"
            if ens:
                line += f" {r0['n_seeds']} | {r0['steady']}/{r0['n_seeds']} |"
            elif study != "window":
                line += f" {'yes' if r0['steady'] else 'no'} ({g(r0['steady_since'], 3)}) |"
            for q in QUANTITIES:
                r = rr[q]
                line += f" {g(r['mean'])} +- {g(r['stderr'], 2)} ({g(r['error'], 2)}, {g(r['z'], 2)}) |"
            print(line)
        print()
        if ens:
            print(f"Per seed (seeds {', '.join(seeds_of[(study, sorted({r['value'] for r in sr})[0])])}), "
                  "and the ensemble stderr from the spread over seeds next to the within-run one "
                  "(stderr spread / within):")
            print()
            print("| value |" + "".join(f" {q} per seed | {q} se spread / within |" for q in QUANTITIES))
            print("|" + "---|" * (1 + 2 * len(QUANTITIES)))
            for v in sorted({r["value"] for r in sr}):
                rr = {r["quantity"]: r for r in sr if r["value"] == v}
                line = f"| {g(v)} |"
                for q in QUANTITIES:
                    r = rr[q]
                    vals = ", ".join(g(float(x)) for x in r["seed_values"].split(";"))
                    line += f" {vals} | {g(r['stderr'], 2)} / {g(r['within_stderr'], 2)} |"
                print(line)
            print()
    for study, knob in (("stiffness", "k_n"), ("resolution", "steps_per_collision"),
                        ("combined", "k_n")):
        chosen, lines = recommend(rows, study, "stiffness" if study == "combined" else None)
        if not lines:
            continue
        print(f"Decision rule, {study} (cheapest first; s* = one-run scatter of the reference):")
        print()
        print("\n".join(lines))
        print()
        print(f"-> cheapest qualifying {knob}: {g(chosen)}")
        print()
    chosen, lines = recommend_window(rows)
    if lines:
        print("Decision rule, window (shortest first; honest: rms error <= 1.5 x its in-window stderr):")
        print()
        print("\n".join(lines))
        print()
        print(f"-> shortest honest window: {g(chosen) if chosen is not None else 'none of those tried'}")
        print()
    if check:
        print("Check of the window analysis, whole span recomputed here vs the run's summary: " +
              ", ".join(f"{q} {g(w, 6)} vs {g(s, 6)}" for q, s, w in check) +
              f" (layering_index here from the particle snapshots, there from every sample); "
              f"cost {g(per_unit, 3)} wall s per time unit.")
        print()
    print("z = error / sigma (sigma: stderrs of the point and the reference in quadrature; for "
          "the windows: error / mean in-window stderr, so z ~ 1 says the in-window error bar is "
          "honest). Errors of the reference row are 0 by construction.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
