#!/usr/bin/env bash
# Calibration and compare on the committed dataset: what data/dem/README.md reports must hold.
set -u
chute=$1 out=$2; shift 2
mkdir -p "$out"
fail=0
log=$("$chute" calibrate closures "$@" --include-unsteady --allow-partial -o "$out/calib.toml" 2>&1)
rc=$?
echo "$log"
[ $rc -eq 0 ] || { echo "FAIL: calibrate closures exit $rc"; fail=1; }
# Strict mode refuses to write a calibration with an unusable fit: with the H = 6 run the scaling
# V_L = H^alpha (A + B sin theta) is now attempted (two holdups) but alpha comes out with a
# standard error above 100 % (H = 6 has one angle, and A + B sin theta does not follow the four
# H = 4 angles), so strict mode fails and says which fit.
strict=$("$chute" calibrate closures "$@" -o "$out/strict.toml" 2>&1)
[ $? -eq 1 ] || { echo "FAIL: strict calibration should refuse the unidentifiable scaling (exit 1)"; fail=1; }
echo "$strict" | grep -q "fits not usable: scaling" ||
  { echo "FAIL: strict mode should name the scaling fit"; fail=1; }
/usr/bin/python3 - "$out/calib.toml" <<'PY' || fail=1
import sys, tomllib
c = tomllib.load(open(sys.argv[1], "rb"))
f = c["friction"]
print(sys.argv[1], "mu_min", f["mu_min"], "+-", f["mu_min_stderr"], "fr0", f["fr0"], "+-", f["fr0_stderr"])
# Our runs against the paper's constants (0.22, 5.46): within 3 sigma, as data/dem/README.md
# reports.
assert abs(f["mu_min"] - 0.22) < 3 * f["mu_min_stderr"], f
assert abs(f["fr0"] - 5.46) < 3 * f["fr0_stderr"], f
assert "scaling" not in c, "alpha is not identifiable: the scaling table must be left out"
PY
echo "$log" | grep -q "not identifiable" || { echo "FAIL: scaling not reported as not identifiable"; fail=1; }
# The 20 deg runs (H = 4 and 6) agree with the model at the default tolerance (25 %) in V_L, V_b,
# mu_b and the transverse profile v_x(y) ...
"$chute" compare --calib "$out/calib.toml" "$1" "$5" || { echo "FAIL: compare 20 deg"; fail=1; }
# ... and with the fitted transverse viscosity ([transverse_stress], docs/calibration.md) so do
# 25, 30 and 40 deg, profiles included (in sample: v_x(y) 15 %, 5 %, 11 %).
grep -q '^form = "viscous"' "$out/calib.toml" ||
  { echo "FAIL: the calibration should carry the viscous [transverse_stress]"; fail=1; }
"$chute" compare --calib "$out/calib.toml" "$2" "$3" "$4" >"$out/compare_fast.txt" 2>&1 ||
  { echo "FAIL: compare 25/30/40 deg with the transverse viscosity"; fail=1; }
cat "$out/compare_fast.txt"
for a in 25 30 40; do
  grep -A4 "H4_theta$a.h5  (H 4, theta $a deg)" "$out/compare_fast.txt" |
    grep -Eq "^ +profile_vx_y: .* ok" || { echo "FAIL: $a deg: the profile should agree"; fail=1; }
done
# Without the table (files before it) the mu(I) stress is used: V_L, V_b and mu_b still agree but
# v_x(y) does not: 25 deg just outside (26 %), 30 deg (supported core) far off, and at 40 deg the
# transverse model has no steady state.
# (the writer puts [transverse_stress] last: cut the file there)
sed '/^\[transverse_stress\]/,$d' "$out/calib.toml" >"$out/calib_mu_i.toml"
"$chute" compare --calib "$out/calib_mu_i.toml" "$2" "$3" "$4" >"$out/compare_mu_i.txt" 2>&1
[ $? -eq 1 ] || { echo "FAIL: compare 25/30/40 deg with mu(I) should fail (profiles)"; fail=1; }
cat "$out/compare_mu_i.txt"
for a in 25 30 40; do
  grep -A3 "H4_theta$a.h5  (H 4, theta $a deg): profile_vx_y" "$out/compare_mu_i.txt" |
    grep -q "V_L: .* ok" || { echo "FAIL: $a deg: V_L should agree and only the profile differ"; fail=1; }
  grep -A3 "H4_theta$a.h5  (H 4" "$out/compare_mu_i.txt" | grep -Eq "^ +(V_b|mu_b): .* FAIL" &&
    { echo "FAIL: $a deg: V_b, mu_b should agree"; fail=1; }
done
grep -q "H4_theta40.h5  (H 4, theta 40 deg): profile_vx_y: the transverse model predicts runaway" \
  "$out/compare_mu_i.txt" || { echo "FAIL: 40 deg: the transverse model should be reported runaway"; fail=1; }
exit $fail
