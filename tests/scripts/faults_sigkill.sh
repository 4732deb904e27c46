#!/usr/bin/env bash
# Faults under SIGKILL, at seeded random moments, 20 times each (faults_sigkill.sh MODE CHUTE):
#   sweep       the sweep's whole process group (sweep and children) killed while a grid of
#               short runs goes on, and the same command run again: every run file on disk
#               stays readable, a finished run is never redone, the last rerun completes it all.
#   export      `chute dem export --overwrite` killed: the destination is absent, the old file
#               (same bytes) or the complete new one (its options' content), never a part of one.
#   checkpoint  `chute dem run` with a checkpoint every 0.02 killed and resumed: the file reads
#               as a running run after every kill, its checkpoint never goes back, and the last
#               resume finishes with the series and snapshots of an uninterrupted run, bit for bit.
# "Readable" twice: chute dem info right after each kill, and h5py (an independent reader) on a
# copy of every file as the kill left it, all read by one Python at the end (kept/).
set -u
mode=$1
chute=$(realpath "$2")
kills=${KILLS:-20}
RANDOM=${SEED:-26} # bash's generator: the same kill moments on every run
fail=0
tmp=$(mktemp -d)
pid=
cleanup() { [[ -n "$pid" ]] && kill -KILL -- "-$pid" "$pid" 2> /dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
cd "$tmp"
mkdir kept
bad() { echo "FAIL: $*"; fail=1; }
# rand_ms LO HI: a whole number of milliseconds in [LO, HI]
rand_ms() { echo $(($1 + RANDOM % ($2 - $1 + 1))); }
ms_sleep() { sleep "$(printf '%d.%03d' $(($1 / 1000)) $(($1 % 1000)))"; }
now_ms() { echo $(($(date +%s%N) / 1000000)); }
# info_of FILE KEY...: top-level values of `chute dem info --json`, space-separated (fails when
# chute cannot read the file)
info_of() {
  local j k f=$1; shift
  j=$("$chute" dem info --json "$f" 2>&1) || { echo "$j"; return 1; }
  for k in "$@"; do grep -o "\"$k\": [^,]*" <<< "$j" | head -1 | sed 's/^[^:]*: //; s/"//g'; done | xargs
}
# keep FILE WANT_STATE [EXTRA]: copies FILE (and its .xmf) into kept/ for the final h5py check
nkept=0
keep() {
  nkept=$((nkept + 1))
  cp "$1" "kept/$nkept.h5"
  [[ -e "${1%.h5}.xmf" ]] && cp "${1%.h5}.xmf" "kept/$nkept.xmf"
  echo "$nkept.h5 $2 ${3:-}" >> kept/list
}
# check_kept: every kept file reads with h5py (summary, series, checkpoint if any) in the state
# noted, its .xmf is well-formed XML, and an export copy is the one its options ask for.
check_kept() {
  [[ -s kept/list ]] || return 0
  /usr/bin/python3 - <<'PY'
import os, sys, h5py
import xml.etree.ElementTree as ET
bad = 0
def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)
for line in open("kept/list"):
    name, want, extra = (line.split() + [""])[:3]
    path = "kept/" + name
    try:
        with h5py.File(path, "r") as f:
            state = text(f["summary"].attrs["state"])
            assert want == "any" or state == want, f"state {state}, wanted {want}"
            for o in f["observables"]:
                f["observables"][o]["value"][()]
            if "checkpoint" in f:
                f["checkpoint/x"][()]
            if extra:  # an export: "particles" or "summary"
                content = text(f.attrs["chute_content"])
                assert "checkpoint" not in f
                if extra == "particles":
                    assert content == "export without checkpoint" and "particles" in f, content
                    f["particles/all/position/value"][()]
                else:
                    assert content == "summary export" and "particles" not in f, content
        if os.path.exists(path[:-3] + ".xmf"):
            ET.parse(path[:-3] + ".xmf")
    except Exception as e:
        print(f"FAIL: {name} ({want} {extra}): {type(e).__name__}: {e}")
        bad = 1
sys.exit(bad)
PY
}
# inodes FILES...: "name:inode ..." (a commit renames a new file over the old: a new inode)
inodes() { local f; for f in "$@"; do [[ -e "$f" ]] && printf '%s:%s ' "$f" "$(stat -c %i "$f")"; done; }
# wait_commit PID SIGNATURE FILES...: until FILES show a new commit or PID ends (60 s at most)
wait_commit() {
  local p=$1 sig=$2 i; shift 2
  for ((i = 0; i < 6000; i++)); do
    [[ "$(inodes "$@")" != "$sig" ]] && return 0
    kill -0 "$p" 2> /dev/null || return 1
    sleep 0.01
  done
  return 1
}
tiny=(--set geometry.length=6 --set geometry.width=6 --set geometry.holdup=1 --set run.threads=1)
t0=$(now_ms)

case $mode in
sweep)
  cat > grid.toml <<'TOML'
# 3 runs of a 69-grain channel, 16 checkpoints each
[base.geometry]
length = 6.0
width = 6.0
holdup = 1.0
[base.run]
duration = 1.6
threads = 1
checkpoint_interval = 0.1
progress_interval = 60
[vary]
"run.seed" = [1, 2, 3]
TOML
  runs=(grid.sweep/runs/r0000_seed-1.h5 grid.sweep/runs/r0001_seed-2.h5 grid.sweep/runs/r0002_seed-3.h5)
  declare -A done_stamp=() # run file -> "mtime size" when first seen finished
  set -m                   # each background job in its own process group
  landed=0 redone=0 checked=0
  for ((k = 1; k <= kills; k++)); do
    sig=$(inodes "${runs[@]}")
    "$chute" sweep run grid.toml --threads 1 --lock-wait 60 >> sweep.log 2>&1 &
    pid=$!
    # After the sweep's first commit, anywhere in the next checkpoint period (or run change):
    # each restart gets on, at the same pace on a fast or a loaded machine.
    wait_commit "$pid" "$sig" "${runs[@]}"
    ms_sleep "$(rand_ms 0 100)"
    kill -0 "$pid" 2> /dev/null && landed=$((landed + 1))
    kill -KILL -- "-$pid" 2> /dev/null
    wait "$pid" 2> /dev/null
    pid=
    for f in "${runs[@]}"; do
      [[ -e "$f" ]] || continue
      checked=$((checked + 1))
      st=$(info_of "$f" state) || { bad "kill $k: $f unreadable: $st"; continue; }
      keep "$f" any
      [[ $st == finished ]] || continue
      # A finished run's file must never change again.
      stamp=$(stat -c '%Y.%y %s %i' "$f")
      if [[ -z "${done_stamp[$f]:-}" ]]; then done_stamp[$f]=$stamp
      elif [[ "${done_stamp[$f]}" != "$stamp" ]]; then bad "kill $k: $f was redone"; redone=$((redone + 1)); fi
    done
  done
  set +m
  "$chute" sweep run grid.toml --threads 1 --lock-wait 60 > final.log 2>&1 || bad "final rerun: exit $?: $(tail -5 final.log)"
  for f in "${!done_stamp[@]}"; do
    [[ "$(stat -c '%Y.%y %s %i' "$f")" == "${done_stamp[$f]}" ]] || { bad "$f was redone by the final rerun"; redone=$((redone + 1)); }
  done
  for f in "${runs[@]}"; do
    checked=$((checked + 1))
    st=$(info_of "$f" state) && [[ $st == finished ]] || bad "after the final rerun: $f: $st"
    keep "$f" finished
  done
  /usr/bin/python3 - <<'PY' || bad "index"
import csv
rows = list(csv.DictReader(open("grid.sweep/index.csv", newline="")))
assert len(rows) == 3 and all(r["status"] == "done" for r in rows), rows
assert all(abs(float(r["duration"]) - 1.6) < 1e-3 for r in rows), rows
PY
  ((landed >= kills / 2)) || bad "only $landed of $kills kills landed while the sweep ran"
  ((kills < 10 || ${#done_stamp[@]} >= 1)) || bad "no run was done before the last kill: 'never redone' went untested"
  resumes=$(cat grid.sweep/runs/*.log | grep -c '^chute dem run: resuming')
  echo "sweep: $kills kills ($landed while the sweep ran), $resumes run resumes, ${#done_stamp[@]} runs finished before the last kill and never redone ($redone redone), $checked run files read"
  ;;

export)
  "$chute" dem run -o src.h5 --quiet "${tiny[@]}" --set run.duration=1 --set output.snapshot_interval=0.01 \
    --set run.average_window=0.5 > src.log 2>&1 || { bad "source run: $(cat src.log)"; exit 1; }
  a=$(now_ms); "$chute" dem export src.h5 -o ref.h5 --keep-particles > /dev/null 2>&1 || bad "reference export failed"
  span=$(($(now_ms) - a))
  # Alternate the options, so that the old and the new destination differ: with
  # --keep-particles the export has /particles and says "export without checkpoint".
  absent=0 old=0 new=0 tmp_left=0 checked=0
  for ((k = 1; k <= kills; k++)); do
    opts=(); want=summary
    if ((k % 2 == 0)); then opts=(--keep-particles); want=particles; fi
    before=absent; [[ -e dst.h5 ]] && before=$(sha256sum < dst.h5)
    "$chute" dem export src.h5 -o dst.h5 --overwrite "${opts[@]}" > /dev/null 2>&1 &
    pid=$!
    ms_sleep "$(rand_ms 0 $((span + span / 4)))"
    kill -KILL "$pid" 2> /dev/null
    wait "$pid" 2> /dev/null
    pid=
    [[ -e dst.h5.tmp ]] && tmp_left=$((tmp_left + 1))
    if [[ ! -e dst.h5 ]]; then
      [[ $before == absent ]] && absent=$((absent + 1)) || bad "kill $k: the old destination is gone"
      continue
    fi
    checked=$((checked + 1))
    if [[ "$(sha256sum < dst.h5)" == "$before" ]]; then old=$((old + 1)); continue; fi
    st=$(info_of dst.h5 state) && [[ $st == finished ]] || { bad "kill $k: dst.h5 is neither the old file nor a readable export: $st"; continue; }
    keep dst.h5 finished "$want" # the new one, complete: checked at the end
    new=$((new + 1))
  done
  echo "export: $kills kills over an export of ~$span ms: destination absent $absent, old $old, new $new ($checked files read; $tmp_left kills left a .tmp)"
  ((old + absent > 0 && new > 0)) || bad "the kills did not land both before and after the rename (absent/old $((absent + old)), new $new)"
  ;;

checkpoint)
  # 75 checkpoints; each round gets on by one or two, so the run outlasts the 20 kills.
  sets=("${tiny[@]}" --set run.duration=1.5 --set run.checkpoint_interval=0.02 --set output.snapshot_interval=0.1)
  a=$(now_ms)
  "$chute" dem run -o ref.h5 --quiet "${sets[@]}" > ref.log 2>&1 || { bad "reference run: $(cat ref.log)"; exit 1; }
  period=$((($(now_ms) - a) / 75 + 1)) # ms from one checkpoint to the next
  last=0 resumes=0 mid_write=0 checked=0 early=0
  for ((k = 1; k <= kills; k++)); do
    sig=$(inodes k.h5)
    if [[ -e k.h5 ]]; then
      "$chute" dem run --resume k.h5 --quiet > "run$k.log" 2>&1 &
      resumes=$((resumes + 1))
    else # killed before its first write: start again
      "$chute" dem run -o k.h5 --quiet --overwrite "${sets[@]}" > "run$k.log" 2>&1 &
    fi
    pid=$!
    # After this process's first commit, anywhere in the next checkpoint period.
    wait_commit "$pid" "$sig" k.h5
    ms_sleep "$(rand_ms 0 "$period")"
    kill -0 "$pid" 2> /dev/null || early=$((early + 1))
    kill -KILL "$pid" 2> /dev/null
    wait "$pid" 2> /dev/null
    pid=
    [[ -e k.h5.tmp ]] && mid_write=$((mid_write + 1))
    [[ -e k.h5 ]] || continue
    checked=$((checked + 1))
    st=$(info_of k.h5 state checkpoint_time) && [[ $st == running\ * ]] || { bad "kill $k: k.h5: $st"; continue; }
    t=${st#running }
    /usr/bin/awk -v a="$t" -v b="$last" 'BEGIN { exit !(a >= b) }' || bad "kill $k: the checkpoint went back from t = $last to $t"
    last=$t
    keep k.h5 running
  done
  "$chute" dem run --resume k.h5 --quiet > final.log 2>&1 || bad "final resume: exit $?: $(cat final.log)"
  resumes=$((resumes + 1))
  keep k.h5 finished
  [[ -e k.h5.tmp ]] && bad "a .tmp is left after the final resume"
  /usr/bin/python3 - <<'PY' || bad "the resumed run differs from the uninterrupted one"
import h5py
with h5py.File("k.h5", "r") as a, h5py.File("ref.h5", "r") as b:
    for name in ("observables/V_L/value", "observables/kinetic_energy/value",
                 "particles/all/position/value", "particles/all/velocity/value"):
        x, y = a[name][()], b[name][()]
        assert x.shape == y.shape and (x == y).all(), name
    assert abs(a["summary"].attrs["duration"] - 1.5) < 1e-3
PY
  echo "checkpoint: $kills kills ($mid_write during a write, $early after the process had ended; checkpoint period ~$period ms), $resumes resumes, $checked files read, last checkpoint before the final resume at t = $last of 1.5"
  ((early == 0)) || bad "$early kills came after the run had ended: the run is too short for $kills kills"
  ;;
*)
  echo "usage: faults_sigkill.sh sweep|export|checkpoint CHUTE"; exit 2 ;;
esac
check_kept || bad "a file left by a kill does not read with h5py"
echo "$mode: $nkept files read again with h5py; $(($(now_ms) - t0)) ms, failures: $fail"
exit $fail
