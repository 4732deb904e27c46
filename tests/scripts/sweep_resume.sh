#!/usr/bin/env bash
# A local sweep stopped with SIGTERM (exit 143), then killed with SIGKILL, then rerun: finished
# runs are never redone (their files are untouched), interrupted ones resume from their
# checkpoints, and the rerun completes every run with exit 0 and a full index.
set -u
chute=$(realpath "$1")
fail=0
tmp=$(mktemp -d)
sweep_pid=
cleanup() { [[ -n "$sweep_pid" ]] && kill -9 "$sweep_pid" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
cd "$tmp"
say() { echo "$*"; }
bad() { echo "FAIL: $*"; fail=1; }
# wait_for SECONDS CMD...: polls CMD every 0.1 s
wait_for() {
  local t=$1; shift
  local n=$((t * 10))
  for ((i = 0; i < n; i++)); do "$@" && return 0; sleep 0.1; done
  return 1
}
state_of() { # state_of ID: the run's status in sweep status --json
  "$chute" sweep status grid.sweep --json | /usr/bin/python3 -c "
import json,sys; d=json.load(sys.stdin); print([r['status'] for r in d['runs'] if r['run'].startswith('$1')][0])"
}
is_state() { [[ "$(state_of "$1")" == "$2" ]]; }
has_file() { [[ -e "grid.sweep/runs/$1"* ]] || compgen -G "grid.sweep/runs/$1*.h5" > /dev/null; }
# running ID: the run's file exists and says "running" (it is past its first checkpoint write)
running() { local f="grid.sweep/runs/$1.h5"; [[ -e "$f" ]] && [[ "$(info "$f" 2>/dev/null)" == running* ]]; }
info() { "$chute" dem info --json "$1" | /usr/bin/python3 -c "
import json,sys; d=json.load(sys.stdin); print(d['state'], d['series_samples'], d['checkpoint_time'])"; }

cat > grid.toml <<'TOML'
# 4 runs of a 69..103-grain channel, a few seconds each (more on a loaded machine)
[base.geometry]
length = 6.0
width = 6.0
holdup = 1.0
[base.run]
duration = 10.0
threads = 1
checkpoint_interval = 0.25
progress_interval = 0.5
[vary]
"geometry.holdup" = [1, 1.5]
"run.seed" = [1, 2]
TOML
ids=(r0000_holdup-1_seed-1 r0001_holdup-1_seed-2 r0002_holdup-1.5_seed-1 r0003_holdup-1.5_seed-2)

# --- 1. SIGTERM while the second run is running: exit 143, that run interrupted --------------
"$chute" sweep run grid.toml --threads 1 > sweep1.log 2>&1 &
sweep_pid=$!
wait_for 240 is_state r0000 done || bad "the first run did not finish: $(cat sweep1.log)"
wait_for 120 running "${ids[1]}" || bad "the second run has no file"
kill -TERM "$sweep_pid"
wait "$sweep_pid"; rc=$?; sweep_pid=
[[ $rc -eq 143 ]] || bad "SIGTERM: exit $rc, wanted 143: $(cat sweep1.log)"
st=$(state_of r0001)
[[ "$st" == interrupted ]] || bad "after SIGTERM r0001 is $st"
grep -q "SIGTERM: stopping" sweep1.log || bad "no stop message: $(cat sweep1.log)"
[[ -s grid.sweep/index.csv ]] || bad "no index after SIGTERM"
say "ok   SIGTERM: exit 143, r0001 $st"

# --- 2. SIGKILL the sweep while a run is running: its child checkpoints (parent-death signal) -
"$chute" sweep run grid.toml --threads 1 > sweep2.log 2>&1 &
sweep_pid=$!
wait_for 240 is_state r0001 done || bad "r0001 did not complete on the rerun: $(cat sweep2.log)"
wait_for 120 running "${ids[2]}" || bad "r0002 has no file"
declare -A before
for id in "${ids[0]}" "${ids[1]}"; do
  before[$id]="$(stat -c %y "grid.sweep/runs/$id.h5") $(info "grid.sweep/runs/$id.h5")"
done
kill -KILL "$sweep_pid"
wait "$sweep_pid" 2>/dev/null; sweep_pid=
# The orphaned child gets SIGTERM from the kernel, writes its checkpoint and releases its lock.
lock_free() { ! "$chute" sweep status grid.sweep --json | grep -q '"status": "running"'; }
wait_for 60 lock_free || bad "a child kept running after its sweep was SIGKILLed"
grep -q "interrupted by SIGTERM" "grid.sweep/runs/${ids[2]}.log" || bad "r0002's child did not stop on the parent-death signal: $(cat grid.sweep/runs/${ids[2]}.log)"
say "ok   SIGKILL: orphan stopped, state $(state_of r0002)"

# --- 3. Rerun: completes, finished runs untouched ------------------------------------------
"$chute" sweep run grid.toml --threads 1 > sweep3.log 2>&1; rc=$?
[[ $rc -eq 0 ]] || bad "final rerun: exit $rc: $(cat sweep3.log)"
for id in "${ids[0]}" "${ids[1]}"; do
  now="$(stat -c %y "grid.sweep/runs/$id.h5") $(info "grid.sweep/runs/$id.h5")"
  [[ "$now" == "${before[$id]}" ]] || bad "$id was redone: ${before[$id]} -> $now"
done
grep -q "start  ${ids[0]}" sweep3.log && bad "r0000 was started again: $(cat sweep3.log)"
for id in "${ids[@]}"; do
  s=$(info "grid.sweep/runs/$id.h5")
  [[ "$s" == finished* || "$s" == steady* ]] || bad "$id is not finished: $s"
done
grep -q "resume" "grid.sweep/runs/${ids[2]}.log" || bad "r0002 was not resumed: $(cat grid.sweep/runs/${ids[2]}.log)"
/usr/bin/python3 - <<'PY' || fail=1
import csv
rows = list(csv.DictReader(open("grid.sweep/index.csv", newline="")))
assert len(rows) == 4, rows
head = list(rows[0].keys())
assert head[:6] == ["run", "file", "status", "geometry.holdup", "run.seed", "state"], head
for r in rows:
    assert r["status"] == "done", r
    assert r["file"] == "runs/" + r["run"] + ".h5", r
    assert r["V_L"] != "" and r["duration"] != "", r
    assert abs(float(r["duration"]) - 10.0) < 1e-3, r
print("ok   index:", [(r["run"], r["V_L"]) for r in rows])
PY
"$chute" sweep status grid.sweep | head -3
# A fourth start has nothing to do.
"$chute" sweep run grid.toml > sweep4.log 2>&1 || bad "an idle rerun failed: $(cat sweep4.log)"
grep -q "0 to start, 0 to resume, 0 to restart, 4 done;" sweep4.log || bad "idle rerun: $(cat sweep4.log)"
# A changed grid is refused (exit 2) unless --force; with --force a list that grew renumbers
# runs, and the runs with the same values keep their files (renamed, not redone).
for id in "${ids[@]}"; do before[$id]="$(stat -c %y "grid.sweep/runs/$id.h5") $(info "grid.sweep/runs/$id.h5")"; done
sed -i 's/"run.seed" = \[1, 2\]/"run.seed" = [1, 2, 3]/' grid.toml
"$chute" sweep run grid.toml --dry-run > /dev/null 2>&1 || bad "dry run of a changed grid failed"
out=$("$chute" sweep run grid.toml 2>&1); rc=$?
[[ $rc -eq 2 && "$out" == *"changed since"* && "$out" == *"--force"* ]] || bad "changed grid: exit $rc: $out"
"$chute" sweep run grid.toml --force --threads 1 > sweep5.log 2>&1 || bad "--force: $(cat sweep5.log)"
grep -q "2 to start, 0 to resume, 0 to restart, 4 done;" sweep5.log || bad "--force plan: $(cat sweep5.log)"
declare -A renamed=([r0000_holdup-1_seed-1]=r0000_holdup-1_seed-1 [r0001_holdup-1_seed-2]=r0001_holdup-1_seed-2
                    [r0002_holdup-1.5_seed-1]=r0003_holdup-1.5_seed-1 [r0003_holdup-1.5_seed-2]=r0004_holdup-1.5_seed-2)
for id in "${ids[@]}"; do
  new=${renamed[$id]}
  now="$(stat -c %y "grid.sweep/runs/$new.h5") $(info "grid.sweep/runs/$new.h5")"
  [[ "$now" == "${before[$id]}" ]] || bad "$id ($new) was redone: ${before[$id]} -> $now"
done
n=$(/usr/bin/python3 -c "import csv; print(sum(r['status'] == 'done' for r in csv.DictReader(open('grid.sweep/index.csv', newline=''))))")
[[ "$n" == 6 ]] || bad "after --force: $n runs done, wanted 6"
echo "ok   --force: renumbered runs kept, new ones run"
exit $fail
