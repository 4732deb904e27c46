#!/usr/bin/env bash
# A run that fails (a tripwire) never stops the sweep: the others finish, the sweep exits 1 and
# lists it; a rerun keeps it failed unless --retry-failed. `sweep index` over plain run files.
set -u
chute=$(realpath "$1")
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
bad() { echo "FAIL: $*"; fail=1; }
cat > grid.toml <<'TOML'
[base.geometry]
length = 6.0
width = 6.0
holdup = 1.0
[base.run]
duration = 0.1
threads = 1
[vary]
"limits.max_speed" = [0.01, 500]   # the first trips before its first step
TOML
out=$("$chute" sweep run grid.toml --workers 2 --threads 1 2>&1); rc=$?
[[ $rc -eq 1 ]] || bad "a tripped run: exit $rc, wanted 1: $out"
[[ "$out" == *"1 run failed"* && "$out" == *"r0000_max_speed-0.01"* ]] || bad "no failed list: $out"
[[ "$out" == *"finish r0001_max_speed-500"*"done"* ]] || bad "the other run did not finish: $out"
[[ "$out" == *"tripwire"* ]] || bad "the failure's reason is not reported: $out"
echo "ok   tripped run reported, exit 1"
out=$("$chute" sweep run grid.toml 2>&1); rc=$?
[[ $rc -eq 1 && "$out" == *"1 failed (kept"* && "$out" != *"start  r0000"* ]] || bad "rerun: exit $rc: $out"
echo "ok   rerun keeps the failed run"
out=$("$chute" sweep run grid.toml --retry-failed 2>&1); rc=$?
[[ $rc -eq 1 && "$out" == *"start  r0000_max_speed-0.01 (restart"* ]] || bad "--retry-failed: exit $rc: $out"
grep -q "attempt 2" grid.sweep/runs/r0000_max_speed-0.01.log || bad "no second attempt in the log"
grep -q "attempts = 2" grid.sweep/runs/r0000_max_speed-0.01.state || bad "the record does not count attempts"
echo "ok   --retry-failed retries"
json=$("$chute" sweep status grid.sweep --json) || bad "status --json failed"
/usr/bin/python3 -c "
import json,sys; d=json.loads(sys.argv[1])
assert d['counts'] == {'done': 1, 'running': 0, 'failed': 1, 'interrupted': 0, 'pending': 0}, d['counts']
r = {x['run']: x for x in d['runs']}
assert r['r0000_max_speed-0.01']['status'] == 'failed' and r['r0000_max_speed-0.01']['state'] == 'tripped'
assert r['r0001_max_speed-500']['vary'] == {'limits.max_speed': 500}
print('ok   status --json')" "$json" || fail=1
# An index of plain run files: no varied columns, paths relative to the output directory.
"$chute" sweep index grid.sweep/runs -o idx > /dev/null || bad "sweep index failed"
/usr/bin/python3 - <<'PY' || fail=1
import csv
rows = list(csv.DictReader(open("idx/index.csv", newline="")))
assert [r["run"] for r in rows] == ["r0000_max_speed-0.01", "r0001_max_speed-500"], rows
assert list(rows[0].keys())[:4] == ["run", "file", "status", "state"]
assert rows[0]["file"] == "../grid.sweep/runs/r0000_max_speed-0.01.h5", rows[0]["file"]
assert [r["status"] for r in rows] == ["failed", "done"]
print("ok   sweep index over run files")
PY
exit $fail
