#!/usr/bin/env bash
# `chute demo` (the README's first command) on the committed dataset, its short DEM run cut to
# 0.6 time units. Its table must be the committed runs' summaries (DEM columns) next to what
# `chute compare` (in sample) and `chute validate` (out of sample) wrote; its calibration must be
# the one `chute calibrate closures` gives on the same files; its figures real PNGs; its short
# run labelled, with a progress line and V_L(t) from the run files. A missing dataset or a bad
# option is exit 2 with a message that says how to fix it.
# usage: demo_dataset.sh CHUTE SOURCE_DIR
set -u
chute=$(realpath "$1")
src=$(realpath "$2")
data=$src/data/dem
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
bad() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3

# --- 1. the demo --------------------------------------------------------------------------------
"$chute" demo --data "$data" --out out --dem-duration 0.6 > demo.log 2>&1
rc=$?
[[ $rc -eq 0 ]] || bad "demo: exit $rc: $(tail -n 40 demo.log)"
grep -q "A DEMONSTRATION, NOT A RESULT" demo.log || bad "the short DEM run is not labelled"
grep -q "^  \[short DEM run\] t = " demo.log || bad "no progress line of the short DEM run"
for f in dataset/index.csv calibration.toml compare.json validate/validate.json model_vs_dem.txt \
         predict_grid.json short_run/H6_theta27.toml short_run/H6_theta27_short.h5; do
  [[ -s out/$f ]] || bad "no out/$f"
done

# --- 2. the table: DEM columns = the committed summaries; model columns = compare / validate ---
$py - "$data" out demo.log <<'PY' || bad "the table does not match the committed data and the suites"
import csv, json, math, pathlib, re, sys
data, out, log = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]), sys.argv[3]
# The dataset as the demo defines it, from the committed indexes (not from the demo's code): one
# steady run a point (H, theta, W), the campaign's first, then the first dataset's; by file name.
# The campaign's map points only (H<h>_theta<a>.h5: not its checks, other seeds or reruns).
camp = sorted((r for r in csv.DictReader(open(data / "campaign" / "index.csv", newline=""))
               if re.fullmatch(r"H[0-9.]+_theta[0-9.]+", pathlib.Path(r["file"]).stem)),
              key=lambda r: r["file"])
top = sorted((r for r in csv.DictReader(open(data / "index.csv", newline=""))
              if "/" not in r["file"]), key=lambda r: r["file"])
point = lambda r: (float(r["holdup"]), float(r["angle_deg"]), r["width"])
want, taken = {}, set()
for r in camp + top:
    if r["steady"] == "1" and point(r) not in taken:
        taken.add(point(r))
        want[pathlib.Path(r["file"]).stem] = r
table = [l for l in open(out / "model_vs_dem.txt") if re.match(r"^  H\d", l)]
assert table, "no rows in model_vs_dem.txt"
assert [l for l in open(log) if re.match(r"^  H\d+_theta", l)] == table, "printed table != file"
cmp_ = {pathlib.Path(r["path"]).stem: r for r in json.load(open(out / "compare.json"))["runs"]}
val = {}
for s in json.load(open(out / "validate" / "validate.json"))["splits"]:
    for r in s["runs"]:
        val[pathlib.Path(r["path"]).stem] = r
seen = set()
for line in table:
    cells = [c.split() for c in line.split("|")]
    run, h, theta, regime = cells[0]
    vl_dem, vl_in, _, vl_out, _ = cells[1]
    vb_dem = cells[2][0]
    mub_dem, mub_model = cells[3]
    r = want[run]
    seen.add(run)
    assert float(h) == float(r["holdup"]) and float(theta) == float(r["angle_deg"]), line
    assert regime == r["regime"], (run, regime, r["regime"])
    for cell, key, fmt in [(vl_dem, "V_L", "%.2f"), (vb_dem, "V_b", "%.2f"), (mub_dem, "mu_b", "%.3f")]:
        assert cell == fmt % float(r[key]), (run, key, cell, r[key])
    m = cmp_[run]["metrics"]
    assert vl_in == "%.2f" % m["V_L"]["model"], (run, vl_in, m["V_L"])
    assert mub_model == "%.3f" % m["mu_b"]["model"], (run, mub_model, m["mu_b"])
    assert vl_out == "%.2f" % val[run]["metrics"]["V_L"]["model"], (run, vl_out)
    verdict = cmp_[run]["outcome"]
    assert line.rstrip().split("| ")[-1].startswith(verdict), (run, verdict, line)
assert seen == set(want), f"table runs {sorted(seen)} != dataset {sorted(want)}"
print(f"table ok: {len(seen)} runs")
PY

# --- 3. the calibration is `chute calibrate closures` on the same files --------------------------
files=$(sed -n 's/^runs = \[\(.*\)\]$/\1/p' out/calibration.toml | tr -d '",')
# shellcheck disable=SC2086
"$chute" calibrate closures $files --allow-partial -o ref.toml > ref.log 2>&1 \
  || bad "chute calibrate closures on the demo's files: $(tail -n 5 ref.log)"
diff <(grep -vE '^(created|command) = ' out/calibration.toml) \
     <(grep -vE '^(created|command) = ' ref.toml) > cal.diff \
  || bad "the demo's calibration differs from chute calibrate closures: $(head -n 20 cal.diff)"
grep -q '^\[friction\]' out/calibration.toml || bad "calibration.toml has no [friction] fit"

# --- 4. figures: real PNGs, the paper's and the model's -----------------------------------------
if $py -c "import nbconvert, ipykernel, matplotlib, h5py, numpy" 2>/dev/null; then
  for f in paper_friction_mu_Fr paper_scaling_collapse paper_phase_diagram_map \
           paper_cross_sections_phi paper_profiles_transverse paper_order_parameters_vs_theta \
           model_vs_dem_VL_theta model_vs_dem_VL_scaled model_vs_dem_profiles; do
    p=out/figures/$f.png
    [[ $(head -c 8 "$p" 2>/dev/null | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]] \
      || bad "$p is not a PNG"
    [[ $(stat -c %s "$p" 2>/dev/null || echo 0) -gt 10000 ]] || bad "$p is nearly empty"
  done
else
  grep -q "figures skipped" demo.log || bad "no python3 nbconvert, and the demo does not say so"
fi

# --- 5. the short run's V_L(t): this run's file and the committed run's -------------------------
$py - out/short_run/H6_theta27_short.h5 "$data/campaign/H6_theta27.h5" demo.log <<'PY' \
  || bad "the short run's V_L(t) is not its run file's"
import re, sys
import h5py
mine, ref, log = sys.argv[1:]
rows = []
on = False
for line in open(log):
    if line.startswith("  V_L(t) so far"):
        on = True
    elif on and re.match(r"^\s+\d+\.\d+\s+\d", line):
        rows.append([float(x) for x in line.split()])
    elif on and rows:
        break
assert rows, "no V_L(t) rows"
series = lambda f: (f["observables/V_L/time"][()], f["observables/V_L/value"][()])
with h5py.File(mine) as a, h5py.File(ref) as b:
    (ta, va), (tb, vb) = series(a), series(b)
    for t, v, *committed in rows:
        k = min(range(len(ta)), key=lambda i: abs(ta[i] - t))
        assert "%.4f" % va[k] == "%.4f" % v, (t, v, va[k])
        if committed:
            assert "%.4f" % vb[k] == "%.4f" % committed[0], (t, committed, vb[k])
print("short run ok:", rows)
PY

# --- 6. errors: no dataset (another directory, or a wrong --data), bad options: exit 2 ----------
"$chute" demo --out nowhere > err1.log 2>&1
rc=$?
[[ $rc -eq 2 ]] || bad "no data/dem here: exit $rc, wanted 2"
grep -q "no DEM dataset at 'data/dem'" err1.log && grep -q -- "--data" err1.log \
  || bad "no data/dem: the message does not name the path and --data: $(cat err1.log)"
[[ ! -e nowhere ]] || bad "no dataset, and the demo wrote nowhere/"
"$chute" demo --data "$tmp/missing" --out nowhere > err2.log 2>&1
[[ $? -eq 2 ]] && grep -q "$tmp/missing" err2.log || bad "--data missing: $(cat err2.log)"
"$chute" demo --data "$data" --out nowhere --dem-duration 0 > err3.log 2>&1
[[ $? -eq 2 ]] && grep -q -- "--dem-duration" err3.log || bad "--dem-duration 0: $(cat err3.log)"
"$chute" demo --data "$data" --out nowhere --workers 2 > err4.log 2>&1
[[ $? -eq 2 ]] && grep -q -- "--workers" err4.log || bad "--workers without --sweep: $(cat err4.log)"

[[ $fail -eq 0 ]] && echo "ok   chute demo: table = dataset + compare + validate, calibration, figures, short run, errors"
exit $fail
