#!/usr/bin/env bash
# scenes/campaign/report.py on synthetic runs of known truth: steady states of the reduced model
# with the paper's closures (chute predict) at H = 4 and 6, theta = 18, 22, 26, 30, 34 deg (H = 4
# runs away at 34), labelled R- below 25 deg, C above, AC from 30 deg at H = 4 only, each with a
# balance residual of known size in sigma (3 at H = 6, 22 deg, 0.5 elsewhere). The report must
# bracket the transitions (rolls -> supported 22-26 deg, C -> AC 26-30 deg at H = 4, none at
# H = 6), flag exactly the 3-sigma run, and find one friction law for base and walls (the
# paper's closures use one). A check grid's run next to them is left out.
set -u
chute=$(realpath "$1"); src=$(realpath "$2")
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
"$chute" predict --calib paper --holdup-grid 4:6:2 --angle-grid-deg 18:34:5 --json > grid.json || exit 1
$py - grid.json <<'PY' || exit 1
import json, os, sys
import h5py, numpy as np
grid = json.load(open(sys.argv[1])); os.makedirs("runs")
for p in grid["points"]:
    if p["status"] != "steady":
        continue
    H, th = p["holdup"], p["angle_deg"]
    regime = "R-" if th < 25 else ("AC" if (H == 4 and th >= 30) else "C")
    z = 3.0 if (H, th) == (6, 22) else 0.5      # the balance residual in sigma
    with h5py.File("runs/H%g_theta%g.h5" % (H, th), "w") as f:
        f.attrs["chute_format"] = np.bytes_("chute-run"); f.attrs["chute_format_version"] = np.int64(1)
        g = f.create_group("summary")
        g.attrs["state"] = np.bytes_("steady"); g.attrs["regime"] = np.bytes_(regime)
        for k, v in {"steady": 1.0, "holdup": H, "angle_deg": th, "width": 68.0, "duration": 500.0,
                     "wall_friction": 0.593, "balance_residual": z * 0.001,
                     "balance_residual_stderr": 0.001}.items():
            g.attrs[k] = float(v)
        for k in ("V_L", "V_b", "V_w", "Fr_b", "Fr_w", "mu_b", "mu_w", "lambda"):
            g.attrs[k] = float(p[k]); g.attrs[k + "_stderr"] = 1e-3 * abs(float(p[k]))
# A check grid's run (another setting of a map point) is not a map point: the report leaves it out.
import shutil
shutil.copy("runs/H6_theta26.h5", "runs/H6_cost_theta26_r0000.h5")
with h5py.File("runs/H6_cost_theta26_r0000.h5", "a") as f:
    f["summary"].attrs["balance_residual"] = 0.009
print("runs:", sorted(os.listdir("runs")))
PY
$py "$src/scenes/campaign/report.py" "$chute" runs/*.h5 -o out > /dev/null || { echo "FAIL: report.py failed"; exit 1; }
$py - out/report.md <<'PY'
import sys
t = open(sys.argv[1]).read()
ok = True
def check(cond, what):
    global ok
    print(("ok   " if cond else "FAIL ") + what); ok &= bool(cond)
rows = {l.split("|")[1].strip(): l for l in t.split("## Regime transitions")[1].split("\n## ")[0].splitlines()
        if l.startswith("| 4 ") or l.startswith("| 6 ")}
check("22°–26°" in rows["4"], "H = 4: rolls -> supported between 22 and 26 deg")
check("26°–30°" in rows["4"], "H = 4: C -> AC between 26 and 30 deg")
check("22°–26°" in rows["6"] and "above 34°" in rows["6"], "H = 6: rolls -> supported 22-26, no AC up to 34")
check("below 18° (no U run)" in rows["6"], "no U run: the first transition is below the lowest angle")
b = t.split("## The steady balance")[1]
check("| H6_theta22.h5 | 6 | 22° |" in b and "(+3.0σ) | **no** |" in b, "the 3 sigma run is flagged")
check("H6_cost_theta26_r0000" not in t, "a check grid's run is not a map point")
check(b.count("**no**") == 1 and "Closes within 2σ on 8 of 9 steady runs." in b, "only that one")
c = t.split("## One friction law")[1].split("\n## ")[0]
all_row = [l for l in c.splitlines() if l.startswith("| all steady runs")][0]
check(all_row.rstrip().endswith("yes |"), "one friction law for base and walls (the paper's closures)")
sys.exit(0 if ok else 1)
PY
