#!/usr/bin/env bash
# `chute calibrate rheology` on a real, short DEM run (issue 23): a small channel flowing for 5
# time units with the stress fields. Checked: it does not crash (exit 0, or 1 for a fit the
# short run cannot constrain; never a signal), the JSON report has its keys, the file exists
# exactly when the fit is usable; the not-steady run is refused without --include-unsteady, an
# export without the stress maps is skipped with the reason, one with them in float32 is used.
# No assertion on the physics of so short a run. Prints the text report (see the ctest log).
set -u
chute=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail=0
"$chute" dem run --quiet -o "$dir/run.h5" --set geometry.length=6 --set geometry.width=8 \
  --set geometry.holdup=3 --set geometry.angle_deg=25 --set run.duration=5 \
  --set run.average_window=3 --set run.threads=1 --set output.field_zmax=8 \
  --set output.field_dz=0.25 --set output.cg_width=0.5 || { echo "FAIL: dem run"; exit 1; }

"$chute" calibrate rheology "$dir/run.h5" --include-unsteady -o "$dir/r.toml"; rc=$?
echo "text report: exit $rc"
if [[ $rc -ne 0 && $rc -ne 1 ]]; then echo "FAIL: exit $rc (wanted 0 or 1)"; fail=1; fi
rm -f "$dir/r.toml"
out=$("$chute" calibrate rheology "$dir/run.h5" --include-unsteady -o "$dir/r.toml" --json); rc=$?
/usr/bin/python3 - "$out" "$rc" "$dir/r.toml" <<'PY' || fail=1
import json, os, sys
d = json.loads(sys.argv[1]); rc = int(sys.argv[2])
for k in ("mu_fit", "phi_fit", "selection", "regions", "writable", "written", "skipped"):
    assert k in d, k
assert d["selection"]["with_grains"] > 0, d["selection"]
assert [r["region"] for r in d["regions"]] == ["base", "walls", "core", "dilute"], d["regions"]
assert d["writable"] == (rc == 0) == os.path.exists(sys.argv[3]), (rc, d["writable"])
print("json: mu_s %s mu_2 %s i0 %s, status %s, %d cells" % (d["mu_fit"]["mu_s"], d["mu_fit"]["mu_2"],
      d["mu_fit"]["i0"], d["mu_fit"]["status"], d["selection"]["selected"]))
PY

out=$("$chute" calibrate rheology "$dir/run.h5" -o "$dir/x.toml" 2>&1); rc=$?
if [[ $rc -ne 2 || "$out" != *"not steady"* ]]; then echo "FAIL: not steady: exit $rc: $out"; fail=1; fi

"$chute" dem export "$dir/run.h5" -o "$dir/summary.h5" >/dev/null || { echo "FAIL: export"; exit 1; }
out=$("$chute" calibrate rheology "$dir/summary.h5" --include-unsteady -o "$dir/x.toml" 2>&1); rc=$?
if [[ $rc -ne 2 || "$out" != *"--all-fields"* ]]; then echo "FAIL: export without stress: exit $rc: $out"; fail=1; fi

"$chute" dem export "$dir/run.h5" -o "$dir/all32.h5" --all-fields --float32-fields >/dev/null ||
  { echo "FAIL: export --all-fields"; exit 1; }
"$chute" calibrate rheology "$dir/all32.h5" --include-unsteady -o "$dir/y.toml" >/dev/null; rc=$?
if [[ $rc -ne 0 && $rc -ne 1 ]]; then echo "FAIL: float32 export: exit $rc"; fail=1; fi
exit $fail
