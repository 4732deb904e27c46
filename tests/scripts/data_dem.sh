#!/usr/bin/env bash
# Calibration and compare on the committed dataset: what README "Dataset" reports must hold.
set -u
chute=$1 out=$2; shift 2
mkdir -p "$out"
fail=0
log=$("$chute" calibrate closures "$@" --include-unsteady --allow-partial -o "$out/calib.toml" 2>&1)
rc=$?
echo "$log"
[ $rc -eq 0 ] || { echo "FAIL: calibrate closures exit $rc"; fail=1; }
# Strict mode uses only the steady run: one run cannot fit mu(Fr) (a clear refusal, exit 2).
"$chute" calibrate closures "$@" -o "$out/strict.toml" >/dev/null 2>&1
[ $? -eq 2 ] || { echo "FAIL: strict calibration on one steady run should refuse (exit 2)"; fail=1; }
/usr/bin/python3 - "$out/calib.toml" <<'PY' || fail=1
import sys, tomllib
c = tomllib.load(open(sys.argv[1], "rb"))
f = c["friction"]
print("mu_min", f["mu_min"], "+-", f["mu_min_stderr"], "fr0", f["fr0"], "+-", f["fr0_stderr"])
# Our runs against the paper's constants (0.22, 5.46): within 3 sigma, as README reports.
assert abs(f["mu_min"] - 0.22) < 3 * f["mu_min_stderr"], f
assert abs(f["fr0"] - 5.46) < 3 * f["fr0_stderr"], f
assert "scaling" not in c, "one holdup cannot identify alpha; the scaling table must be absent"
PY
echo "$log" | grep -q "not identifiable" || { echo "FAIL: scaling not reported as not identifiable"; fail=1; }
# The two runs closest to steady agree with the model at the default tolerance ...
"$chute" compare --calib "$out/calib.toml" --include-unsteady "$1" "$2" || { echo "FAIL: compare 20/25 deg"; fail=1; }
# ... the two still accelerating (30, 40 deg) are below the model's steady V_L: compare says so.
"$chute" compare --calib "$out/calib.toml" --include-unsteady "$3" "$4" >"$out/compare_fast.txt" 2>&1
[ $? -eq 1 ] || { echo "FAIL: compare 30/40 deg should fail (runs not steady yet)"; fail=1; }
exit $fail
