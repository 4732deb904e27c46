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
# Strict mode uses only the steady runs (20, 25, 30 deg): enough for mu(Fr).
"$chute" calibrate closures "$@" -o "$out/strict.toml" >/dev/null 2>&1
[ $? -eq 0 ] || { echo "FAIL: strict calibration on the three steady runs should fit (exit 0)"; fail=1; }
for f in "$out/calib.toml" "$out/strict.toml"; do
/usr/bin/python3 - "$f" <<'PY' || fail=1
import sys, tomllib
c = tomllib.load(open(sys.argv[1], "rb"))
f = c["friction"]
print(sys.argv[1], "mu_min", f["mu_min"], "+-", f["mu_min_stderr"], "fr0", f["fr0"], "+-", f["fr0_stderr"])
# Our runs against the paper's constants (0.22, 5.46): within 3 sigma, as README reports.
assert abs(f["mu_min"] - 0.22) < 3 * f["mu_min_stderr"], f
assert abs(f["fr0"] - 5.46) < 3 * f["fr0_stderr"], f
assert "scaling" not in c, "one holdup cannot identify alpha; the scaling table must be absent"
PY
done
echo "$log" | grep -q "not identifiable" || { echo "FAIL: scaling not reported as not identifiable"; fail=1; }
# The steady 20 and 25 deg runs agree with the model at the default tolerance ...
"$chute" compare --calib "$out/calib.toml" --include-unsteady "$1" "$2" || { echo "FAIL: compare 20/25 deg"; fail=1; }
# ... at 30 deg (steady, supported core) V_L agrees but the transverse v_x(y) profile does not,
# and 40 deg (not steady, still accelerating) is far below the model's steady V_L.
"$chute" compare --calib "$out/calib.toml" --include-unsteady "$3" "$4" >"$out/compare_fast.txt" 2>&1
[ $? -eq 1 ] || { echo "FAIL: compare 30/40 deg should fail"; fail=1; }
cat "$out/compare_fast.txt"
grep -A1 "H4_theta30.h5  (H 4, theta 30 deg): profile_vx_y off" "$out/compare_fast.txt" | grep -q "V_L: .* ok" ||
  { echo "FAIL: 30 deg: V_L should agree and only the profile differ"; fail=1; }
grep -A1 "H4_theta40.h5" "$out/compare_fast.txt" | grep -q "V_L: .* FAIL" ||
  { echo "FAIL: 40 deg: V_L should be off (not steady)"; fail=1; }
exit $fail
