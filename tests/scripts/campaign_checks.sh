#!/usr/bin/env bash
# scenes/campaign/checks.py on synthetic run files of known truth: a softening run 1 % faster
# with mu's 1 sigma off agrees, one 5 % faster differs; three seeds give their mean and std; a
# continuation in another regime is hysteresis, one in the same state is not; the cost grid's
# errors are against its stiffest, finest run. A missing dataset directory is an error.
set -u
src=$(realpath "$1")
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
$py - <<'PY' || exit 1
import h5py, numpy as np, os
os.makedirs("ds")
def run(name, theta, V, mub=0.40, muw=0.45, lam=0.30, se=0.01, kn=2e4, spc=20, seed=1,
        regime="C", steady=True, src_angle=None, wall=600.0, dur=300.0, history=()):
    with h5py.File("ds/" + name, "w") as f:
        s = f.create_group("summary").attrs
        s["state"] = np.bytes_("steady" if steady else "finished"); s["regime"] = np.bytes_(regime)
        s["steady"] = 1.0 if steady else 0.0; s["duration"] = dur; s["steady_since"] = 100.0
        for q, v in (("V_L", V), ("mu_b", mub), ("mu_w", muw), ("lambda", lam)):
            s[q] = v; s[q + "_stderr"] = se
        sc = f.create_group("scene").attrs
        sc["holdup"] = 6.0; sc["angle_deg"] = float(theta); sc["stiffness"] = kn
        sc["steps_per_collision"] = float(spc); sc["seed"] = np.int64(seed)
        f.create_group("parameters").attrs["dt"] = 1e-3 / spc
        f.create_group("provenance").attrs["wall_seconds"] = wall
        for k, (a, state, off, at) in enumerate(history):   # earlier segments, as a resume keeps them
            h = f.require_group("history").create_group("source%d" % (k + 1)).attrs
            h["angle_deg"] = float(a); h["state"] = np.bytes_(state)
            h["time_offset"] = float(off); h["continued_at"] = float(at)
        if src_angle is not None:
            i = f.create_group("initial").attrs
            i["angle_deg"] = float(src_angle); i["run_file"] = np.bytes_("/x/src.h5")
run("H6_theta20.h5", 20, 12.0)
run("H6_theta40.h5", 40, 74.0, kn=2e5)
run("H6_theta27.h5", 27, 31.0)
# sigma combined = 0.01 * sqrt(2) = 0.01414: +0.0141 is 1 sigma, +0.05 is 3.5 sigma
run("H6_soft_theta20_r0000.h5", 20, 12.12, mub=0.40 + 0.0141, kn=2e5, spc=50)
run("H6_soft_theta40_r0000.h5", 40, 77.7, kn=2e5, spc=50)
run("H6_theta27_seed2.h5", 27, 32.0, seed=2)
run("H6_theta27_seed3.h5", 27, 33.0, seed=3)
# From the 25 deg state at t = 900 since its rest (400 + 500); tripped 150 later (offsets count
# from the origin's rest), then steady 100 into its last segment: 250 to steady. /initial is
# its own tripped segment (27 deg), as a resume at another stiffness writes it.
run("H6_cont_theta27_r0000.h5", 27, 31.1, src_angle=27,
    history=[(27, "tripped", 900.0, 150.0), (25, "steady", 400.0, 500.0)])
run("H6_cont_theta27_r0001.h5", 27, 31.0, regime="AC", src_angle=35)
# errors against the stiffest, finest run: 2e4/20 +2 %, the others smaller
err = {(2e4, 20): 0.02, (2e4, 50): 0.015, (5e4, 20): 0.01, (5e4, 50): 0.005, (2e5, 20): 0.002, (2e5, 50): 0.0}
for k, ((kn, spc), e) in enumerate(sorted(err.items())):
    run(f"H6_cost_theta27_r{k:04d}.h5", 27, 31.0 * (1 + e), kn=kn, spc=spc,
        wall=100.0 * spc * (kn / 2e4) ** 0.5)
print("synthetic:", sorted(os.listdir("ds")))
PY
$py "$src/scenes/campaign/checks.py" ds -o checks.md --figure cost.png > /dev/null || { echo "FAIL: checks.py failed"; exit 1; }
$py - <<'PY'
import re, sys
t = open("checks.md").read()
def row(prefix, section):
    part = t.split(section)[1].split("\n## ")[0]
    r = [l for l in part.splitlines() if l.startswith(prefix)]
    assert r, (prefix, section, part)
    return r[0]
ok = True
def check(cond, what):
    global ok
    print(("ok   " if cond else "FAIL ") + what)
    ok &= bool(cond)
r = row("| 20°", "## Softening")
check("+1.0 %" in r and "+1.0σ" in r and r.endswith("agree |"), "softening at 20°: +1 %, 1σ: agree")
r = row("| 40°", "## Softening")
check("+5.0 %" in r and "**differ**" in r and "2e+05, 20" in r, "softening at 40°: +5 % differs (campaign run stiffened to 2e5)")
r = row("| 27°", "## Softening")
check("agree" in r, "softening at 27° from the cost grid's 2e5/50 run")
r = row("| 27°", "## Seed scatter")
check("1, 2, 3" in r and "32.000 ± 1.000" in r and "| 100.0 |" in r, "seeds at 27°: mean 32, std 1, 100x the stderr")
c = t.split("## Continuation")[1].split("\n## ")[0]
check("| 27° | 25° |" in c and "same state" in c, "continuation from 25°: same state")
check([l for l in c.splitlines() if l.startswith("| 27° | 25° |")][0].endswith("| 100 → 250 |"),
      "time to steady counts the tripped segment from the continuation's start; source 25 deg")
check("| 27° | 35° |" in c and "C → AC" in c and "**hysteresis**" in c, "continuation from 35°: another regime")
a = t.split("## What accuracy costs")[1]
check("Reference: `H6_cost_theta27_r0005.h5` (k_n 2e+05, 50 steps" in a, "cost reference: 2e5 at 50")
r = [l for l in a.splitlines() if l.startswith("| 2e+04 | 20 |")][0]
check("+2.00 %" in r, "cost: 2e4/20 is 2 % off the reference")
check("V_L 1.000" in a, "cost: the seed band is the seeds' std")
sys.exit(0 if ok else 1)
PY
rc=$?
test -s cost.png || { echo "FAIL: no cost figure"; rc=1; }
if $py "$src/scenes/campaign/checks.py" nowhere -o x.md > /dev/null 2>&1; then echo "FAIL: a missing dataset passed"; rc=1; else echo "ok   a missing dataset is refused"; fi
exit $rc
