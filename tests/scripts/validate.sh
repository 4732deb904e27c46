#!/usr/bin/env bash
# `chute validate` on synthetic runs of known truth: steady states of the reduced model with the
# paper's closures at H = 4 and 6 (chute predict), written as run summaries. Trained on either
# holdup, the refitted closures must predict the other to rounding; one run made 30 % too fast
# must fail alone (the others still pass, exit 1); bad inputs are refused with exit 2.
set -u
chute=$(realpath "$1")
py=/usr/bin/python3
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
check() { # check NAME EXPECTED_RC CMD... ; stdout+stderr in $out
  local name=$1 want=$2; shift 2
  out=$("$@" 2>&1); local rc=$?
  if [[ $rc -ne $want ]]; then echo "FAIL $name: exit $rc, wanted $want: $out"; fail=1; else echo "ok   $name"; fi
}
contains() { if [[ "$out" != *"$1"* ]]; then echo "FAIL: output lacks '$1': $out"; fail=1; fi; }

"$chute" predict --calib paper --holdup-grid 4:6:2 --angle-grid-deg 18:26:5 --json > grid.json || exit 1
cat > write_runs.py <<'PY'
import json, os, sys
import h5py, numpy as np
grid = json.load(open(sys.argv[1])); out = sys.argv[2]; os.makedirs(out)
n = 0
for p in grid["points"]:
    assert p["status"] == "steady", p
    with h5py.File(os.path.join(out, "H%g_theta%g.h5" % (p["holdup"], p["angle_deg"])), "w") as f:
        f.attrs["chute_format"] = np.bytes_("chute-run")
        f.attrs["chute_format_version"] = np.int64(1)
        g = f.create_group("summary")
        for k, v in {"state": "steady", "regime": "SR"}.items():
            g.attrs[k] = np.bytes_(v)
        for k, v in {"steady": 1.0, "holdup": p["holdup"], "angle_deg": p["angle_deg"],
                     "width": 68.0, "duration": 500.0, "wall_friction": 0.593}.items():
            g.attrs[k] = float(v)
        for k in ("V_L", "V_b", "V_w", "Fr_b", "Fr_w", "mu_b", "mu_w", "lambda"):
            g.attrs[k] = float(p[k])
            g.attrs[k + "_stderr"] = 1e-3 * abs(float(p[k]))
        n += 1
print("wrote", n)
PY
$py write_runs.py grid.json runs || exit 1

check "both ways, known truth" 0 "$chute" validate runs/*.h5 --train-holdups 4 -o out
contains "Trained on H4 (5 runs), predicting H6"; contains "Trained on H6 (5 runs), predicting H4"
[[ -f out/calibration_train_H4.toml && -f out/calibration_train_H6.toml && -f out/validate.json ]] ||
  { echo "FAIL: validate wrote no calibration files or JSON"; fail=1; }
# Every held-out metric of known truth within 0.5 % (the fits see exact values).
$py - out/validate.json <<'PY' || fail=1
import json, sys
v = json.load(open(sys.argv[1]))
assert len(v["splits"]) == 2
worst = 0.0
for s in v["splits"]:
    assert s["calibration_error"] == "", s["calibration_error"]
    assert len(s["runs"]) == 5
    for r in s["runs"]:
        assert r["verdict"] == "pass" and r["model_status"] == "steady", r
        for k in ("V_L", "V_b", "V_w", "mu_b", "mu_w", "lambda"):
            worst = max(worst, r["metrics"][k]["rel_error"])
assert worst < 5e-3, worst
print("ok   held-out worst relative error %.2e" % worst)
PY

# The saturating side-wall velocity (docs/calibration.md, eq. (V1)) as truth: refitted on
# either holdup with --wall-velocity saturating, it predicts the other to rounding.
printf 'format = "chute-calibration"\nformat_version = 1\n[wall_velocity]\nform = "froude_saturating"\nr0 = 0.35\nf1 = 12.0\n' > sat.toml
"$chute" predict --calib sat.toml --holdup-grid 4:6:2 --angle-grid-deg 18:26:5 --json > grid_sat.json || exit 1
$py write_runs.py grid_sat.json runs_sat > /dev/null || exit 1
check "saturating V_w, known truth" 0 "$chute" validate runs_sat/*.h5 --train-holdups 4 -o out_sat --wall-velocity saturating
grep -q 'form = "froude_saturating"' out_sat/calibration_train_H6.toml ||
  { echo "FAIL: no [wall_velocity] in the calibration file"; fail=1; }
$py - out_sat/validate.json out/validate.json <<'PY' || fail=1
import json, sys
v, lin = (json.load(open(f)) for f in sys.argv[1:])
assert v["wall_velocity"] == "saturating" and lin["wall_velocity"] == "linear"
worst = max(r["metrics"][k]["rel_error"] for s in v["splits"] for r in s["runs"]
            for k in ("V_L", "V_b", "V_w", "mu_w", "lambda"))
assert worst < 5e-3, worst
print("ok   saturating V_w: held-out worst relative error %.2e" % worst)
PY
check "saturating V_w, the linear line cannot stand in" 1 "$chute" validate runs_sat/*.h5 --train-holdups 4 -o out_lin
$py - runs/H6_theta22.h5 <<'PY'
import sys, h5py
with h5py.File(sys.argv[1], "r+") as f:
    f["summary"].attrs["V_L"] = 1.3 * f["summary"].attrs["V_L"]
PY
check "one bad run fails alone" 1 "$chute" validate runs/*.h5 --train-holdups 4 --one-way -o bad
contains "1 held-out runs or onset angles miss"
$py - bad/validate.json <<'PY' || fail=1
import json, sys
runs = json.load(open(sys.argv[1]))["splits"][0]["runs"]
bad = [r for r in runs if r["verdict"] != "pass"]
assert len(runs) == 5 and len(bad) == 1 and bad[0]["angle_deg"] == 22, runs
assert not bad[0]["metrics"]["V_L"]["pass"] and bad[0]["metrics"]["V_b"]["pass"], bad
print("ok   only the 30 % run fails, on V_L")
PY

# The DEM's spin-up through a continuation chain: V_L = t from rest to the steady 10, the first
# 6 time units in /history/source1 (whose later samples, after the continuation, are ignored),
# the rest in the run on the chain's clock (/initial@time_offset = 6): t50 = 5, t90 = 9.
cp runs/H6_theta22.h5 chain.h5
$py - chain.h5 <<'PY' || exit 1
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r+") as f:
    f["summary"].attrs["V_L"] = 10.0
    t = np.arange(0.0, 10.01, 0.5)
    f.create_dataset("observables/V_L/time", data=t)
    f.create_dataset("observables/V_L/value", data=np.minimum(6.0 + t, 10.0))
    f.create_group("initial").attrs["time_offset"] = 6.0
    h = f.create_group("history")
    h.attrs["sources"] = np.int64(1)
    h.attrs["missing"] = np.bytes_("")
    g = h.create_group("source1")
    g.attrs["angle_deg"] = 22.0
    g.attrs["time_offset"] = 0.0
    g.attrs["continued_at"] = 6.0
    ts = np.arange(0.0, 12.01, 0.5)
    g.create_dataset("time", data=ts)
    g.create_dataset("V_L", data=np.where(ts <= 6.0, ts, 100.0))
PY
"$chute" compare --calib paper chain.h5 --spin-up --json > chain.json 2> /dev/null
$py - chain.json <<'PY' || fail=1
import json, sys
m = json.load(open(sys.argv[1]))["runs"][0]["metrics"]
assert abs(m["t50"]["dem"] - 5.0) < 1e-9 and abs(m["t90"]["dem"] - 9.0) < 1e-9, m
print("ok   DEM t50 = 5, t90 = 9 through /history")
PY

# validate.json carries the curves its spin-up metrics come from: the chain's 34 samples as
# they are (fewer than the 240 kept) and the lumped model's V_L(t), rising from 0 at t = 0.
mkdir -p runs2 && cp runs/H4_*.h5 runs/H6_theta18.h5 runs2/ && cp chain.h5 runs2/H6_theta22.h5
"$chute" validate runs2/*.h5 --train-holdups 4 --one-way -o curves > /dev/null 2>&1
$py - curves/validate.json <<'PY' || fail=1
import json, sys
import numpy as np
runs = json.load(open(sys.argv[1]))["splits"][0]["runs"]
r = [r for r in runs if r["angle_deg"] == 22][0]
c = r["curves"]
t, vd, vm = (np.array(c[k]) for k in ("t", "V_L_dem", "V_L_model"))
want_t = np.concatenate([np.arange(0.0, 6.01, 0.5), 6.0 + np.arange(0.5, 10.01, 0.5)])
assert np.array_equal(t, want_t), t
assert np.array_equal(vd, np.minimum(t, 10.0)), vd
assert vm[0] == 0.0 and np.all(np.diff(vm) > 0) and vm[-1] < r["metrics"]["V_L"]["model"], vm
assert c["y_dem"] == [] and c["vx_y_dem"] == [], c  # no profile in these runs
print("ok   validate.json curves: the DEM's series and the model's spin-up")
PY

# A series that starts fast (here V_L = 60 at t = 0.5, as a run started from another run's
# state without /initial) is not a spin-up from rest: no t50, t90, and a note says why.
cp runs/H6_theta22.h5 moving.h5
$py - moving.h5 <<'PY' || exit 1
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r+") as f:
    t = np.arange(0.5, 10.01, 0.5)
    f.create_dataset("observables/V_L/time", data=t)
    f.create_dataset("observables/V_L/value", data=60.0 + 0 * t)
PY
"$chute" compare --calib paper moving.h5 --spin-up --json > moving.json 2> /dev/null
$py - moving.json <<'PY' || fail=1
import json, sys
r = json.load(open(sys.argv[1]))["runs"][0]
assert "t50" not in r["metrics"] and any("not from rest" in n for n in r["notes"]), r
print("ok   a series that starts at speed is not compared as a spin-up")
PY

check "unknown training holdup" 2 "$chute" validate runs/*.h5 --train-holdups 8 -o x
contains "no run at H = 8"
check "nothing held out" 2 "$chute" validate runs/*.h5 --train-holdups 4,6 -o x
contains "nothing is left to predict"
check "a file twice" 2 "$chute" validate runs/H4_theta18.h5 runs/H4_theta18.h5 runs/H6_theta18.h5 --train-holdups 4 -o x
contains "given twice"
$py - runs/H6_theta18.h5 <<'PY'
import sys, h5py
with h5py.File(sys.argv[1], "r+") as f:
    del f["summary"].attrs["width"]
PY
check "no width" 2 "$chute" validate runs/*.h5 --train-holdups 4 -o x
contains "H6_theta18.h5': its summary lacks holdup, angle_deg or width"
exit $fail
