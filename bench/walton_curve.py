#!/usr/bin/env python3
"""beta(psi) of chute's oblique impacts next to Walton's three-parameter model.

Usage: bench/walton_curve.py CHUTE_BINARY OUT_DIR
Writes OUT_DIR/walton_curve.csv and OUT_DIR/walton_curve.png (no physics here: every number
comes from `chute dem collide --json`)."""
import csv, json, math, subprocess, sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

chute, out = sys.argv[1], sys.argv[2]
rows = []
for pair in ("grain-grain", "grain-wall"):
    for k in range(1, 120):
        angle = 89.5 * k / 120
        r = json.loads(subprocess.run([chute, "dem", "collide", "--pair", pair, "--angle-deg",
                                       f"{angle:.6f}", "--json"], check=True,
                                      capture_output=True, text=True).stdout)
        rows.append({"pair": pair, "angle_deg": angle, "psi": r["psi"],
                     "beta": r["tangential_restitution"],
                     "walton": r["walton_tangential_restitution"],
                     "psi_star": r["walton_psi_star"], "e_n": r["restitution"],
                     "energy_ratio": r["energy_out"] / r["energy_in"]})
with open(f"{out}/walton_curve.csv", "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)

fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
for ax, pair in zip(axes, ("grain-grain", "grain-wall")):
    sel = [r for r in rows if r["pair"] == pair]
    ps = sel[0]["psi_star"]
    x = [r["psi"] / ps for r in sel]
    ax.plot(x, [r["beta"] for r in sel], "o", ms=3, label="chute (linear spring + Coulomb)")
    ax.plot(x, [r["walton"] for r in sel], "-", label="Walton (e_n, mu, beta_0)")
    ax.set_xscale("log")
    ax.set_xlabel("psi / psi*  (psi = |v_t|/|v_n| at impact)")
    ax.set_title(f"{pair}: psi* = {ps:.3f}")
    ax.axhline(0, color="0.8", lw=0.5)
    ax.legend(fontsize=8)
axes[0].set_ylabel("tangential restitution beta")
fig.tight_layout()
fig.savefig(f"{out}/walton_curve.png", dpi=110)
dev = max(abs(r["beta"] - r["walton"]) for r in rows)
worst = max(rows, key=lambda r: abs(r["beta"] - r["walton"]))
print(f"largest |beta - walton| = {dev:.3f} at {worst['pair']} psi/psi* = {worst['psi']/worst['psi_star']:.2f}")
for pair in ("grain-grain", "grain-wall"):
    sel = [r for r in rows if r["pair"] == pair]
    deep = [abs(r["beta"] - r["walton"]) for r in sel if r["psi"] >= 3 * r["psi_star"]]
    print(f"{pair}: max deviation for psi >= 3 psi*: {max(deep):.4f}; max energy ratio {max(r['energy_ratio'] for r in sel):.4f}")
