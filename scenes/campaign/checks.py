#!/usr/bin/python3
"""The campaign's checks (issue 22) from its exported runs: softening, seed scatter,
continuation and what accuracy costs at H = 6, 27 deg.

usage: scenes/campaign/checks.py [DATASET_DIR] [-o OUT.md] [--figure OUT.png]
       (default data/dem/campaign, its checks.md and checks_accuracy_cost.png)

Reads the run files `scenes/campaign/run_campaign.sh export` writes (names there):
  H<H>_theta<θ>.h5            the map's run, seed 1, at the campaign setting (k_n = 2e4 at 20
                               steps per collision, stiffened where the overlap guard tripped)
  H<H>_theta<θ>_seed<k>.h5    the same point, another seed
  H6_soft_theta<θ>_r*.h5      the paper's k_n = 2e5 at 50 steps per collision
  H6_cost_theta27_r*.h5       k_n x steps per collision at 27 deg
  H6_cont_theta<θ>_r*.h5      started from the steady state at another angle (/initial)
Everything it prints comes from the files' /summary, /scene, /parameters, /provenance and
/initial; a check whose runs are not there yet says so. Tests: tests/scripts/campaign_checks.sh.

Criteria (issue 22): softening and continuation agree when V_L is within 3 % and mu_b, mu_w,
lambda within 2 sigma combined (sigma = sqrt(se_a^2 + se_b^2) of the two runs' standard
errors), the continuation also in the same regime. The accuracy-cost errors are against the
stiffest, finest run of the cost grid; the seed band is the standard deviation of V_L (and
each mu) over the seeds at that angle.
"""
import argparse
import glob
import math
import os
import re
import sys

import h5py
import numpy as np

QUANTITIES = ["V_L", "mu_b", "mu_w", "lambda"]
VL_TOL, SIGMA_TOL = 0.03, 2.0


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def read(path):
    with h5py.File(path, "r") as f:
        s, sc = f["summary"].attrs, f["scene"].attrs
        r = {
            "path": path, "name": os.path.basename(path),
            "state": text(s.get("state", "")), "regime": text(s.get("regime", "")),
            "steady": bool(s.get("steady", 0)),
            "holdup": float(sc["holdup"]), "angle_deg": float(sc["angle_deg"]),
            "kn": float(sc["stiffness"]), "spc": float(sc["steps_per_collision"]),
            "seed": int(sc["seed"]), "duration": float(s.get("duration", math.nan)),
            "steady_since": float(s.get("steady_since", math.nan)),
            "dt": float(f["parameters"].attrs["dt"]),
            "wall_s": float(f["provenance"].attrs.get("wall_seconds", math.nan)),
            "source_angle_deg": math.nan, "source": "", "source_path": "",
            "exported_from": text(f["provenance"].attrs.get("exported_from", "")),
        }
        # Time to the steady verdict since this run's own start. A run that tripped went on
        # stiffer: its tripped segments are in /history (same angle, state "tripped"), and
        # steady_since is of the last segment. A continuation's origin is the first other
        # source (another angle, or not a trip): its time since rest is where this run began,
        # and the trips' time offsets count from the origin's rest.
        hist = [f["history"][k].attrs for k in sorted(f["history"], key=lambda k: int(k[6:]))] \
            if "history" in f else []
        trips = [a for a in hist if text(a.get("state", "")) == "tripped"
                 and float(a.get("angle_deg", math.nan)) == r["angle_deg"]]
        origin = next((a for a in hist if not (text(a.get("state", "")) == "tripped"
                       and float(a.get("angle_deg", math.nan)) == r["angle_deg"])), None)
        began = float(origin["time_offset"]) + float(origin["continued_at"]) if origin is not None else 0.0
        last = max((float(a["time_offset"]) + float(a["continued_at"]) for a in trips), default=began)
        r["t_steady"] = last - began + r["steady_since"]
        r["origin_angle_deg"] = float(origin["angle_deg"]) if origin is not None else math.nan
        if "initial" in f:
            ia = f["initial"].attrs
            # /initial of a continuation that tripped is its own tripped segment: the source
            # is the origin in /history then.
            r["source_angle_deg"] = (r["origin_angle_deg"] if np.isfinite(r["origin_angle_deg"])
                                     else float(ia.get("angle_deg", math.nan)))
            r["source_path"] = text(ia.get("run_file", ""))
            r["source"] = os.path.basename(r["source_path"])
        for q in QUANTITIES:
            r[q] = float(s[q]) if q in s else math.nan
            r[q + "_se"] = float(s[q + "_stderr"]) if q + "_stderr" in s else math.nan
    return r


def compare(a, b):
    """b against a: relative V_L difference and the mu's, lambda's differences in sigma."""
    out = {"dV_L": (b["V_L"] - a["V_L"]) / a["V_L"]}
    for q in QUANTITIES[1:]:
        sig = math.hypot(a[q + "_se"], b[q + "_se"])
        out["z_" + q] = (b[q] - a[q]) / sig if sig > 0 else math.nan
    out["agree"] = (abs(out["dV_L"]) <= VL_TOL and
                    all(abs(out["z_" + q]) <= SIGMA_TOL for q in QUANTITIES[1:]))
    return out


def fmt(v, d=3):
    return "-" if not np.isfinite(v) else f"{v:.{d}f}"


def pm(r, q, d=3):
    return f"{fmt(r[q], d)} ± {fmt(r[q + '_se'], d)}"


def zcells(c):
    return " | ".join(f"{c['z_' + q]:+.1f}σ" if np.isfinite(c["z_" + q]) else "-"
                      for q in QUANTITIES[1:])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dataset", nargs="?", default="data/dem/campaign")
    ap.add_argument("-o", "--output")
    ap.add_argument("--figure")
    a = ap.parse_args()
    out = a.output or os.path.join(a.dataset, "checks.md")
    fig_path = a.figure or os.path.join(a.dataset, "checks_accuracy_cost.png")
    if not os.path.isdir(a.dataset):
        sys.exit(f"checks.py: no dataset directory {a.dataset}")
    runs = [read(p) for p in sorted(glob.glob(os.path.join(a.dataset, "*.h5")))
            if not os.path.basename(p).startswith("index")]
    by = lambda pat: [r for r in runs if re.fullmatch(pat, r["name"])]
    main_run = {(r["holdup"], r["angle_deg"]): r for r in by(r"H\d+_theta[\d.]+\.h5")}
    lines = ["# The campaign's checks (issue 22)", "",
             f"Generated by `scenes/campaign/checks.py {a.dataset}` from the exported runs "
             f"({len(runs)} files); criteria: V_L within {100*VL_TOL:g} %, μ_b, μ_w, λ within "
             f"{SIGMA_TOL:g}σ combined. Runs not yet in the dataset are listed as such.", ""]

    # Softening: the paper's stiffness against the campaign setting at the same point.
    lines += ["## Softening: k_n = 2·10⁵ at 50 steps per collision against the campaign setting", "",
              "| θ | campaign run (regime; k_n, steps) | V_L campaign | V_L 2·10⁵/50 | ΔV_L | Δμ_b | Δμ_w | Δλ | verdict |",
              "|---|---|---|---|---|---|---|---|---|"]
    soft = by(r"H6_soft_theta[\d.]+_r\d+\.h5") + [r for r in by(r"H6_cost_theta27_r\d+\.h5")
                                                   if r["kn"] == 2e5 and r["spc"] == 50]
    done = set()
    # The reference is the campaign run a check started from (its steady state, /initial), so a
    # point with more than one steady branch is compared on its branch; else the map's run.
    # Paths differ by the link to the state directory: matched on <grid>.sweep/runs/<run>.h5.
    tail = lambda p: "/".join(p.split("/")[-3:]) if p else ""
    by_export = {tail(r["exported_from"]): r for r in runs if r["exported_from"]}
    for s in sorted(soft, key=lambda r: r["angle_deg"]):
        ref = by_export.get(tail(s["source_path"])) or main_run.get((s["holdup"], s["angle_deg"]))
        done.add(s["angle_deg"])
        if not s["steady"]:
            lines.append(f"| {s['angle_deg']:g}° | - | - | - | - | - | - | - | `{s['name']}` not steady ({s['state']}) |")
            continue
        if ref is None:
            lines.append(f"| {s['angle_deg']:g}° | not in the dataset | - | {pm(s, 'V_L', 2)} | - | - | - | - | no campaign run |")
            continue
        c = compare(ref, s)
        lines.append(f"| {s['angle_deg']:g}° | `{ref['name']}` ({ref['regime']}; {ref['kn']:.0e}, {ref['spc']:g}) | {pm(ref, 'V_L', 2)} | "
                     f"{pm(s, 'V_L', 2)} | {100*c['dV_L']:+.1f} % | {zcells(c)} | "
                     f"{'agree' if c['agree'] else '**differ**'} |")
    for th in (20, 27, 40):
        if th not in done:
            lines.append(f"| {th}° | | | | | | | | not run yet |")

    # Seeds.
    lines += ["", "## Seed scatter at H = 6", "",
              "| θ | seeds | regimes | V_L (mean ± std) | std/⟨stderr⟩ V_L | μ_b | μ_w | λ |",
              "|---|---|---|---|---|---|---|---|"]
    seeds_at = {}
    for th in (20, 27, 40):
        rs = [main_run[(6.0, th)]] if (6.0, th) in main_run else []
        rs += [r for r in by(rf"H6_theta{th}_seed\d+\.h5") if r["steady"]]
        rs = [r for r in rs if r["steady"]]
        seeds_at[th] = rs
        if len(rs) < 2:
            lines.append(f"| {th}° | {len(rs)} | other seeds not run yet | | | | | |")
            continue
        cells = []
        for q in QUANTITIES:
            v = np.array([r[q] for r in rs])
            cells.append(f"{v.mean():.3f} ± {v.std(ddof=1):.3f}")
        v = np.array([r["V_L"] for r in rs])
        se = np.nanmean([r["V_L_se"] for r in rs])
        lines.append(f"| {th}° | {', '.join(str(r['seed']) for r in rs)} | "
                     f"{', '.join(r['regime'] for r in rs)} | {cells[0]} | {v.std(ddof=1)/se:.1f} | "
                     + " | ".join(cells[1:]) + " |")

    # Continuation.
    lines += ["", "## Continuation: from the steady state of another angle", "",
              "| θ | from | V_L from rest | V_L continued | ΔV_L | Δμ_b | Δμ_w | Δλ | regimes | verdict | "
              "time units to steady: from rest → continued |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    conts = by(r"H6_cont_theta[\d.]+_r\d+\.h5")
    for c_run in sorted(conts, key=lambda r: (r["angle_deg"], r["source_angle_deg"])):
        ref = main_run.get((c_run["holdup"], c_run["angle_deg"]))
        src = f"{c_run['source_angle_deg']:g}°" if np.isfinite(c_run["source_angle_deg"]) else "?"
        if not c_run["steady"] or ref is None:
            why = "not steady" if not c_run["steady"] else "no run from rest"
            lines.append(f"| {c_run['angle_deg']:g}° | {src} | | {pm(c_run, 'V_L', 2)} | | | | | | {why} | |")
            continue
        c = compare(ref, c_run)
        same = c["agree"] and ref["regime"] == c_run["regime"]
        lines.append(f"| {c_run['angle_deg']:g}° | {src} | {pm(ref, 'V_L', 2)} | {pm(c_run, 'V_L', 2)} | "
                     f"{100*c['dV_L']:+.1f} % | {zcells(c)} | {ref['regime']} → {c_run['regime']} | "
                     f"{'same state' if same else '**hysteresis**'} | "
                     f"{ref['t_steady']:.0f} → {c_run['t_steady']:.0f} |")
    if not conts:
        lines.append("| 27°, 40° | | | | | | | | | not run yet | |")

    # Accuracy against cost at 27 deg.
    cost = [r for r in by(r"H6_cost_theta27_r\d+\.h5")]
    lines += ["", "## What accuracy costs at H = 6, 27°", ""]
    ref = [r for r in cost if r["steady"] and r["kn"] == max(x["kn"] for x in cost)
           and r["spc"] == max(x["spc"] for x in cost)] if cost else []
    if not ref:
        lines.append("Not run yet (or its stiffest, finest run is not steady)." if cost else "Not run yet.")
    else:
        ref = ref[0]
        band = {q: np.std([r[q] for r in seeds_at.get(27, [])], ddof=1)
                if len(seeds_at.get(27, [])) > 1 else math.nan for q in QUANTITIES}
        lines += [f"Reference: `{ref['name']}` (k_n {ref['kn']:.0e}, {ref['spc']:g} steps per "
                  f"collision). Each run starts from the steady state of the campaign's 27° run "
                  f"(`/initial`), so its wall time is the time to settle again and average, one "
                  f"thread on the shared machine; per time unit it is the cost of the setting. "
                  f"Seed band (std over the seeds at 27°): V_L {fmt(band['V_L'], 3)}, μ_b "
                  f"{fmt(band['mu_b'], 4)}, μ_w {fmt(band['mu_w'], 4)}, λ {fmt(band['lambda'], 4)}.", "",
                  "| k_n | steps per collision | dt | steady | wall time (min) | s per time unit | "
                  "V_L | error V_L | error μ_b | error μ_w | error λ |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in sorted(cost, key=lambda r: (r["kn"], r["spc"])):
            errs = [f"{100*(r[q]-ref[q])/ref[q]:+.2f} %" if r["steady"] else "-" for q in QUANTITIES]
            lines.append(f"| {r['kn']:.0e} | {r['spc']:g} | {r['dt']:.2e} | {'yes' if r['steady'] else r['state']} | "
                         f"{r['wall_s']/60:.1f} | {r['wall_s']/r['duration']:.2f} | "
                         f"{pm(r, 'V_L', 2) if r['steady'] else '%.2f at t = %.1f' % (r['V_L'], r['duration'])} | "
                         + " | ".join(errs) + " |")
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, len(QUANTITIES), figsize=(4 * len(QUANTITIES), 3.6))
        for ax, q in zip(axes, QUANTITIES):
            for spc, mk in ((20, "o"), (50, "s")):
                pts = [r for r in cost if r["steady"] and r["spc"] == spc and r is not ref]
                ax.plot([r["wall_s"] / r["duration"] for r in pts],
                        [100 * abs(r[q] - ref[q]) / ref[q] for r in pts], mk, label=f"{spc} steps/collision")
                for r in pts:
                    ax.annotate(f"{r['kn']:.0e}", (r["wall_s"] / r["duration"], 100 * abs(r[q] - ref[q]) / ref[q]),
                                fontsize=7, xytext=(3, 3), textcoords="offset points")
            if np.isfinite(band[q]):
                ax.axhspan(0, 100 * band[q] / ref[q], color="0.85", label="seed scatter")
            ax.set_xlabel("wall seconds per time unit")
            ax.set_ylabel(f"|error| of {q} (%)")
            ax.set_xscale("log")
        axes[0].legend(fontsize=7)
        fig.suptitle("H = 6, 27°: error against the stiffest, finest run vs cost", fontsize=10)
        fig.tight_layout()
        fig.savefig(fig_path, dpi=110)
        lines += ["", f"![accuracy against cost]({os.path.basename(fig_path)})"]
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"checks.py: wrote {out}")


if __name__ == "__main__":
    main()
