#!/usr/bin/env bash
# `chute demo --quick`: the README's first command, cut to two runs of 5 time units. It must exit
# 0 and write the sweep's index (every run done), calibration.toml, compare.json and, when
# /usr/bin/python3 has nbconvert, the figures as PNG; a second invocation reuses the runs (their
# files are not rewritten) and prints the same table. Without notebooks the figures are skipped
# (exit 0); a notebook that fails is a broken pipeline (exit 1); a bad option is exit 2.
set -u
chute=$(realpath "$1")
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
bad() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3

# --- 1. first run ------------------------------------------------------------------------------
"$chute" demo --quick --out out > demo1.log 2>&1
rc=$?
[[ $rc -eq 0 ]] || bad "first demo: exit $rc: $(tail -n 40 demo1.log)"
grep -q "SHORT AND SMALL" demo1.log || bad "the demo does not say its runs are short and small"
grep -q "chute sweep run scenes/sweeps/example_grid.toml" demo1.log \
  || bad "the demo does not say how to run the real thing"
for f in demo_quick_grid.toml demo_quick_base.toml sweep_quick/index.csv sweep_quick/index.h5 \
         calibration.toml calibrate.log compare.json predict_grid.json predict_grid.txt; do
  [[ -s out/$f ]] || bad "no out/$f"
done
# index.csv: two runs, each done, each with its run file and a V_L
$py - out/sweep_quick/index.csv <<'PY' || bad "index.csv is not complete"
import csv, sys, pathlib
rows = list(csv.DictReader(open(sys.argv[1], newline="")))
assert len(rows) == 2, f"{len(rows)} rows"
for r in rows:
    assert r["status"] == "done", r
    assert (pathlib.Path(sys.argv[1]).parent / r["file"]).exists(), r["file"]
    assert r["V_L"] != "" and float(r["V_L"]) > 0, r
print("index ok:", [r["run"] for r in rows])
PY
# calibration.toml: a chute calibration file (with tables, or none: the paper's constants)
grep -q '^format = "chute-calibration"' out/calibration.toml || bad "calibration.toml has no format line"
# compare.json: the suite's JSON over both runs
$py - out/compare.json <<'PY' || bad "compare.json is not the compare suite's output"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["summary"]["runs"] == 2, d["summary"]
assert len(d["runs"]) == 2
s = d["summary"]
assert s["passed"] + s["failed"] + s["skipped"] == 2, s
print("compare ok:", s)
PY
# figures, when python3 can run notebooks
if $py -c "import nbconvert, ipykernel, matplotlib, h5py, numpy" 2>/dev/null; then
  n=$(find out/figures -name '*.png' -size +1k | wc -l)
  [[ $n -ge 7 ]] || bad "only $n PNGs in out/figures: $(ls out/figures 2>&1)"
  for nb in paper_friction paper_scaling paper_profiles; do
    [[ -s out/notebooks/$nb.ipynb ]] || bad "no executed notebook $nb.ipynb"
    compgen -G "out/figures/${nb}_*.png" > /dev/null || bad "no PNG of $nb"
  done
else
  grep -q "figures skipped" demo1.log || bad "no python3 nbconvert, and the demo does not say so"
fi

# --- 2. second run: the runs are reused, not rewritten -----------------------------------------
declare -A before
for f in out/sweep_quick/runs/*.h5; do before[$f]="$(stat -c '%Y.%y %s' "$f") $(md5sum < "$f")"; done
[[ ${#before[@]} -eq 2 ]] || bad "${#before[@]} run files, wanted 2"
sleep 1.1
"$chute" demo --quick --out out > demo2.log 2>&1
rc=$?
[[ $rc -eq 0 ]] || bad "second demo: exit $rc: $(tail -n 40 demo2.log)"
for f in "${!before[@]}"; do
  now="$(stat -c '%Y.%y %s' "$f") $(md5sum < "$f")"
  [[ "$now" == "${before[$f]}" ]] || bad "$f was rewritten by the second demo"
done
grep -q "kept  out/demo_quick_grid.toml" demo2.log || bad "the second demo did not keep the grid file"
grep -q "2 of 2 runs done" demo2.log || bad "the second demo does not report 2 of 2 runs done"
# the same table both times (the runs and everything after them are deterministic)
diff <(grep -E '^  r000[01]_' demo1.log) <(grep -E '^  r000[01]_' demo2.log) > /dev/null \
  || bad "the second demo's table differs: $(diff <(grep -E '^  r000' demo1.log) <(grep -E '^  r000' demo2.log))"

# --- 3. figures: no notebooks is a skip (exit 0); a notebook that fails breaks the pipeline (1) -
mkdir nonb
CHUTE_NOTEBOOKS=$tmp/nonb "$chute" demo --quick --out out > demo4.log 2>&1
rc=$?
[[ $rc -eq 0 ]] || bad "no notebooks: exit $rc, wanted 0 (a skip): $(tail -n 20 demo4.log)"
grep -q "figures skipped" demo4.log || bad "no notebooks, and the demo does not say figures are skipped"
if $py -c "import nbconvert, ipykernel" 2>/dev/null; then
  mkdir badnb
  $py - badnb/paper_friction.ipynb <<'PY'
import json, sys
cell = {"cell_type": "code", "metadata": {}, "execution_count": None, "outputs": [],
        "source": ["raise RuntimeError('a broken notebook')"]}
nb = {"cells": [cell], "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
      "language": "python"}}, "nbformat": 4, "nbformat_minor": 5}
json.dump(nb, open(sys.argv[1], "w"))
PY
  CHUTE_NOTEBOOKS=$tmp/badnb "$chute" demo --quick --out out > demo5.log 2>&1
  rc=$?
  [[ $rc -eq 1 ]] || bad "a failing notebook: exit $rc, wanted 1: $(tail -n 20 demo5.log)"
  grep -q "notebook paper_friction failed" demo5.log || bad "the failing notebook is not named"
  [[ -s out/compare.json ]] || bad "a failing notebook: the steps before it did not run"
fi

# --- 4. bad usage: exit 2, nothing run ---------------------------------------------------------
"$chute" demo --quick --out bad --workers 0 > demo3.log 2>&1
rc=$?
[[ $rc -eq 2 ]] || bad "--workers 0: exit $rc, wanted 2"
grep -q "workers" demo3.log || bad "--workers 0: the message does not name the option"
[[ ! -e bad/sweep_quick ]] || bad "--workers 0 ran something"

[[ $fail -eq 0 ]] && echo "ok   chute demo --quick: files, reuse, skipped and failing figures, bad usage"
exit $fail
