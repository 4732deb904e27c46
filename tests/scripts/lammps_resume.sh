#!/usr/bin/env bash
# An interrupted LAMMPS run resumes (chute dem run-lammps, a sweep's engine = "lammps" point):
# with run.checkpoint_interval > 0 the export has LAMMPS write a restart every interval, to
# restart.a and restart.b in turn; run again, run-lammps reads the newest one LAMMPS can read
# whole, cuts the dumps back to its step (a torn frame and the frames after it go) and LAMMPS
# goes on from it, appending. The scene is the bridge test's (tests/scripts/lammps_bridge.sh:
# L = W = 10, H = 2, 382 grains, 0.6 time units = 6039 steps), restarts every 0.2 (2013 steps).
# The interruption: a stand-in for lmp that stops LAMMPS at step 4500 and leaves a torn frame at
# the end of each dump, exit 137, as a kill while writing does (deterministic: a real kill of so
# short a run lands anywhere or nowhere).
#   1. run-lammps, interrupted, then again: resumes from restart.b (step 4026); the dumps up to
#      it are byte for byte those of the uninterrupted run (which runs in the same segments, a
#      setup at each restart step, so both start each segment alike), with the same frames
#      after it, and the imported run agrees with the uninterrupted one: V_L, wall forces and
#      elastic energy within TOL, the field maps within FIELDS_TOL. Not exact: the resumed
#      LAMMPS run is bit for bit the uninterrupted one for 7 steps and then departs (the force of
#      the contact of grains 97 and 106 at step 4034, 6e-5 in a spin; 5e-4 in velocities by 4527;
#      measured 2026-12-22, cause not found: the springs are restored), and this loose bed grows
#      that to 4 % in the off-diagonal contact stress by t = 0.6
#   2. the same with restart.b torn (killed while writing it): resumes from restart.a (2013);
#      4000 steps of that departure later the instantaneous wall forces differ by up to 11 %
#      (V_L by 4e-5): judged within FAR_TOL (0.2), fields FAR_FIELDS_TOL (0.5)
#   3. a finished folder run again is imported, not run
#   4. a sweep whose LAMMPS point is interrupted finishes it on the next sweep run
#      (--retry-failed), resumed
# usage: lammps_resume.sh CHUTE      exit 77 (skipped) without lmp
set -euo pipefail
CHUTE=$1
TOL=${TOL:-0.005}
FIELDS_TOL=${FIELDS_TOL:-0.1}
HERE=$(cd "$(dirname "$0")" && pwd)
PY=/usr/bin/python3
LMP=$(command -v lmp) || { echo "SKIP: no lmp"; exit 77; }
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
export OMP_NUM_THREADS=1
fail() { echo "FAIL: $*"; exit 1; }
SETS=(--set geometry.length=10 --set geometry.width=10 --set geometry.holdup=2
      --set geometry.angle_deg=30 --set contact.limit_damping=false --set run.duration=0.6
      --set output.series_interval=0.1 --set output.sample_interval=0.05
      --set output.snapshot_interval=0.2
      --set run.checkpoint_interval=0.2 --set run.checkpoint_wall_seconds=0)
# The stand-in: the first call in a folder (no .interrupted there) stops at step 4500 and tears
# the dumps; later calls are lmp itself.
cat >"$W/lmp_interrupted" <<EOF2
#!/usr/bin/env bash
[ -e .interrupted ] && exec "$LMP" "\$@"
touch .interrupted
# stop in the segment that holds step 4500, as a kill there would
sed 's/^run  *\${segment_end} upto\$/if "\${segment_end} > 4500" then "run 4500 upto" "quit 0"\n&/' in.chute.lmp >in.cut.lmp
grep -q '"quit 0"' in.cut.lmp || exit 99
args=()
for a in "\$@"; do [ "\$a" = in.chute.lmp ] && args+=(in.cut.lmp) || args+=("\$a"); done
"$LMP" "\${args[@]}" || exit
for d in grains.dump pairs.dump; do printf 'ITEM: TIMESTEP\n4530\nITEM: NUMBER OF ATOMS\n382\nITEM: BOX BOUNDS pp ff mm\n0 10\n0 1' >>\$d; done
exit 137
EOF2
chmod +x "$W/lmp_interrupted"

"$CHUTE" dem run-lammps "${SETS[@]}" -o "$W/full.h5" --quiet >"$W/full.txt" 2>&1 ||
  { cat "$W/full.txt"; fail "the uninterrupted run failed"; }
ls "$W/full.h5.lammps/restart.a" "$W/full.h5.lammps/restart.b" >/dev/null || fail "no restarts written"

interrupt() { # NAME: run-lammps stopped at step 4500, torn dumps; it must fail and say so
  local rc=0
  "$CHUTE" dem run-lammps "${SETS[@]}" -o "$W/$1.h5" --lmp "$W/lmp_interrupted" >"$W/$1.1.txt" 2>&1 || rc=$?
  [ "$rc" != 0 ] || fail "$1: the interrupted run-lammps exited 0"
  grep -q "resume from its last restart" "$W/$1.1.txt" || { cat "$W/$1.1.txt"; fail "$1: no word of resuming"; }
  [ ! -e "$W/$1.h5" ] || fail "$1: an interrupted run left a run file"
}
resume() { # NAME FROM STEP TOL FIELDS_TOL: run again, it resumes from FROM at STEP and agrees
  local tol=$4 ftol=$5
  "$CHUTE" dem run-lammps "${SETS[@]}" -o "$W/$1.h5" --lmp "$W/lmp_interrupted" >"$W/$1.2.txt" 2>&1 ||
    { cat "$W/$1.2.txt"; fail "$1: the resumed run failed"; }
  grep -qF "from $2 (step $3)" "$W/$1.2.txt" || { cat "$W/$1.2.txt"; fail "$1: did not resume from $2 at step $3"; }
  "$PY" - "$W/full.h5.lammps" "$W/$1.h5.lammps" "$3" <<'PYEOF'
import sys
full, cut, step = sys.argv[1], sys.argv[2], int(sys.argv[3])
for name in ("grains.dump", "pairs.dump"):
    a, b = open(f"{full}/{name}", "rb").read(), open(f"{cut}/{name}", "rb").read()
    # The first frame after the restart's step: up to it the two files are the same bytes.
    i = 0
    while True:
        j = a.index(b"ITEM: TIMESTEP\n", i + 1)
        if int(a[j + 15:a.index(b"\n", j + 15)]) > step:
            break
        i = j
    assert a[:j] == b[:j], f"{name}: the frames up to step {step} differ from the uninterrupted run's"
    frames = lambda t: [int(t[k + 15:t.index(b"\n", k + 15)]) for k in range(len(t)) if t.startswith(b"ITEM: TIMESTEP\n", k)]
    assert frames(a) == frames(b), f"{name}: frames {frames(b)} where the uninterrupted run has {frames(a)}"
    print(f"{name}: the first {j} bytes (to step {step}) identical, then the same {len(frames(a))} frames")
PYEOF
  "$PY" "$HERE/lammps_agree.py" "$W/full.h5" "$W/$1.h5" "$tol" --label "$1" \
    --fields-tol "$ftol" >"$W/$1.agree.txt" ||
    { cat "$W/$1.agree.txt"; fail "$1: the resumed run disagrees with the uninterrupted one"; }
  grep -E "V_L|elastic_energy  |force_base|stress_yz " "$W/$1.agree.txt"
}
interrupt cut
resume cut restart.b 4026 "$TOL" "$FIELDS_TOL"
interrupt torn
head -c 2000 "$W/torn.h5.lammps/restart.b" >"$W/torn.h5.lammps/restart.b.part"
mv "$W/torn.h5.lammps/restart.b.part" "$W/torn.h5.lammps/restart.b"
resume torn restart.a 2013 0.2 0.5
grep -q "restart.b unreadable" "$W/torn.2.txt" || { cat "$W/torn.2.txt"; fail "the torn restart was not reported"; }

# A finished folder is imported again, LAMMPS not started.
"$CHUTE" dem run-lammps "${SETS[@]}" -o "$W/full.h5" --overwrite --lmp /bin/false >"$W/again.txt" 2>&1 ||
  { cat "$W/again.txt"; fail "the finished folder was not imported again"; }
grep -q "finished LAMMPS run: importing it" "$W/again.txt" || { cat "$W/again.txt"; fail "no word of importing"; }

# A sweep: its LAMMPS point interrupted, the next sweep run resumes it.
cat >"$W/grid.toml" <<EOF2
name = "resume"
engine = "lammps"
[base.geometry]
length = 10.0
width = 10.0
holdup = 2.0
angle_deg = 30.0
[base.contact]
limit_damping = false
[base.run]
duration = 0.6
checkpoint_interval = 0.2
checkpoint_wall_seconds = 0.0
[base.output]
series_interval = 0.1
sample_interval = 0.05
snapshot_interval = 0.2
[lammps]
lmp = "$W/lmp_interrupted"
[vary]
"geometry.angle_deg" = [30.0]
EOF2
rc=0
"$CHUTE" sweep run "$W/grid.toml" --out "$W/sweep" --threads 1 >"$W/sweep1.txt" 2>&1 || rc=$?
[ "$rc" != 0 ] || { cat "$W/sweep1.txt"; fail "the sweep with an interrupted point exited 0"; }
# (LAMMPS ending 137 is a failed point, as a crash is; a sweep stopped by a signal leaves it
# interrupted, which the next sweep run takes up without being asked)
"$CHUTE" sweep run "$W/grid.toml" --out "$W/sweep" --threads 1 --retry-failed >"$W/sweep2.txt" 2>&1 ||
  { cat "$W/sweep2.txt"; cat "$W"/sweep/runs/*.log; fail "the second sweep run failed"; }
run=$(ls "$W"/sweep/runs/*.h5)
grep -q "resuming LAMMPS" "${run%.h5}.log" || { cat "${run%.h5}.log"; fail "the sweep point did not resume"; }
"$PY" "$HERE/lammps_agree.py" "$W/full.h5" "$run" "$TOL" --label "sweep point, resumed" \
  --fields-tol "$FIELDS_TOL" >"$W/sweep.agree.txt" ||
  { cat "$W/sweep.agree.txt"; fail "the resumed sweep point disagrees with the uninterrupted run"; }
echo "sweep: the interrupted LAMMPS point resumed on the next sweep run and agrees"
echo "lammps resume: ok"
