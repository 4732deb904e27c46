#!/usr/bin/env bash
# chute dem export-lammps / import-lammps against chute's own run of the same scene: a small
# chute (L = W = 10, H = 2, 382 grains, theta = 30 deg, 0.6 time units) exported, run by LAMMPS on
# 1 and 2 ranks, imported; V_L(t), the wall forces and the fields must agree with chute's run
# within TOL (0.5 %) while the runs are still deterministic, the imported runs must pass through
# dem info, calibrate, compare and sweep index, a sweep may name LAMMPS as a point's engine
# (chute dem run-lammps, 2 ranks), and bad input must be refused clearly.
# Deterministic: this packing starts loose (a falling granular gas) and the two codes' roundoff
# differences grow ~e^(25 t): the contact stress, the most sensitive, differs by 6e-4 up to
# t = 0.6 (LAMMPS's pair/local re-evaluates the dashpot at the end of the step), 1.3e-3 at 0.8
# and up to 7e-2 at 1.0; the run is 0.6 time units. A peer with k_n off by 1 % must fail the
# same comparison (the check can fail).
# usage: lammps_bridge.sh CHUTE [MPIEXEC]      exit 77 (skipped) without lmp
set -euo pipefail
CHUTE=$1
MPIEXEC=${2:-mpirun}
TOL=${TOL:-0.005}
HERE=$(cd "$(dirname "$0")" && pwd)
PY=/usr/bin/python3
command -v lmp >/dev/null || { echo "SKIP: no lmp (.ci/setup-deps.sh installs Debian's lammps)"; exit 77; }
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
export OMP_NUM_THREADS=1 OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fail() { echo "FAIL: $*"; exit 1; }
# expect_refusal EXIT-CODE TEXT CMD...: the command exits with EXIT-CODE and says TEXT
expect_refusal() {
  local want=$1 text=$2 rc=0
  shift 2
  "$@" >"$W/out.txt" 2>&1 || rc=$?
  [ "$rc" = "$want" ] || { cat "$W/out.txt"; fail "exit $rc (wanted $want): $*"; }
  grep -qF -- "$text" "$W/out.txt" || { cat "$W/out.txt"; fail "no '$text' in the message of: $*"; }
}

SETS=(--set geometry.length=10 --set geometry.width=10 --set geometry.holdup=2
      --set geometry.angle_deg=30 --set contact.limit_damping=false --set run.duration=0.6
      --set output.series_interval=0.1 --set output.sample_interval=0.05
      --set output.snapshot_interval=0.2
      --set run.checkpoint_interval=0 --set run.checkpoint_wall_seconds=0)

# --- what LAMMPS cannot run is refused, naming the key and the difference ---
expect_refusal 2 "contact.limit_damping" "$CHUTE" dem export-lammps -o "$W/refused"
expect_refusal 2 "--accept wall_limit_damping" "$CHUTE" dem export-lammps -o "$W/refused"
expect_refusal 2 "run.mode" "$CHUTE" dem export-lammps "${SETS[@]}" --set run.mode=until_steady \
  -o "$W/refused"
expect_refusal 2 "energy_ledger" "$CHUTE" dem export-lammps "${SETS[@]}" \
  --set 'output.diagnostics=["energy_ledger"]' -o "$W/refused"
expect_refusal 2 "--accept nonsense" "$CHUTE" dem export-lammps "${SETS[@]}" --accept nonsense \
  -o "$W/refused"
[ ! -e "$W/refused/in.chute.lmp" ] || fail "a refused export wrote files"

# --- export, chute's own run, LAMMPS on 1 and 2 ranks, import ---
"$CHUTE" dem export-lammps "${SETS[@]}" -o "$W/export" >"$W/export.txt"
cat "$W/export.txt"
expect_refusal 2 "--overwrite" "$CHUTE" dem export-lammps "${SETS[@]}" -o "$W/export"
# An acceptable difference is exported only when named, and then said in the input
"$CHUTE" dem export-lammps "${SETS[@]}" --set contact.limit_damping=true --accept wall_limit_damping \
  -o "$W/damped" >"$W/damped.txt"
grep -q "ACCEPTED DIFFERENCE wall_limit_damping" "$W/damped.txt" || fail "the accepted difference is not reported"
grep -q "^# ACCEPTED DIFFERENCE" "$W/damped/in.chute.lmp" || fail "the accepted difference is not in the input"
grep -q "gran/hooke/history .* 1 limit_damping$" "$W/damped/in.chute.lmp" || fail "pairs lost limit_damping"
"$CHUTE" dem run "${SETS[@]}" --threads 1 --quiet -o "$W/chute.h5" >/dev/null
cp -r "$W/export" "$W/np1"
cp -r "$W/export" "$W/np2"
(cd "$W/np1" && lmp -in in.chute.lmp -screen none) || fail "LAMMPS (1 rank) failed: $(tail -3 "$W/np1/log.lammps")"
(cd "$W/np2" && "$MPIEXEC" -np 2 lmp -in in.chute.lmp -screen none) ||
  fail "LAMMPS (2 ranks) failed: $(tail -3 "$W/np2/log.lammps")"
grep -q "Nprocs = 2" "$W/np2/lammps.info" || fail "the 2-rank run did not run on 2 ranks"
grep -q "^processors  *\* \* 1$" "$W/export/in.chute.lmp" || fail "the input lets LAMMPS split the height"
grep -q "by 1 MPI processor grid" "$W/np2/log.lammps" || fail "the 2 ranks split the height"
for n in 1 2; do
  "$CHUTE" dem import-lammps "$W/np$n" -o "$W/np$n.h5" --quiet >/dev/null
done

# --- agreement with chute's run ---
"$PY" "$HERE/lammps_agree.py" "$W/chute.h5" "$W/np1.h5" "$TOL" --label "LAMMPS 1 rank"
"$PY" "$HERE/lammps_agree.py" "$W/chute.h5" "$W/np2.h5" "$TOL" --label "LAMMPS 2 ranks"
# The snapshots: the same steps, the same grains (ids and positions; L = 10)
"$PY" - "$W/chute.h5" "$W/np2.h5" <<'PYEOF'
import sys, h5py, numpy as np
a, b = (h5py.File(p, "r")["particles/all"] for p in sys.argv[1:3])
assert np.array_equal(a["position/step"][:], b["position/step"][:]), "snapshot steps differ"
assert np.array_equal(a["id/value"][:], b["id/value"][:]), "grain ids differ"
# unwrapped along the periodic x (chute wraps at list rebuilds, LAMMPS at re-neighbouring)
unwrap = lambda g: g["position/value"][:][..., 0] + 10.0 * g["image/value"][:][..., 0]
d = max(np.max(np.abs(unwrap(a) - unwrap(b))),
        np.max(np.abs(a["position/value"][:][..., 1:] - b["position/value"][:][..., 1:])))
assert d < 1e-6, f"snapshot positions differ by {d}"
print(f"snapshots: {len(a['position/step'])} at the same steps, positions within {d:.1e}")
PYEOF
# The negative control: the same export with k_n 1 % stiffer in LAMMPS must not pass.
cp -r "$W/export" "$W/stiffer"
sed -i 's|hooke/history 200000 |hooke/history 202000 |' "$W/stiffer/in.chute.lmp"
[ "$(grep -c 'hooke/history 202000 ' "$W/stiffer/in.chute.lmp")" = 4 ] || fail "the control's k_n was not changed"
(cd "$W/stiffer" && lmp -in in.chute.lmp -screen none) || fail "LAMMPS (control) failed"
"$CHUTE" dem import-lammps "$W/stiffer" -o "$W/stiffer.h5" --quiet >/dev/null
if "$PY" "$HERE/lammps_agree.py" "$W/chute.h5" "$W/stiffer.h5" "$TOL" --label control >"$W/control.txt"; then
  cat "$W/control.txt"
  fail "a LAMMPS run with k_n 1 % off agrees within $TOL: the comparison cannot tell"
fi
echo "control (k_n + 1 % in LAMMPS): fails as it must: $(grep -c EXCEEDS "$W/control.txt") quantities beyond $TOL"

# --- the imported runs are runs like any other ---
"$CHUTE" dem info "$W/np2.h5" >"$W/info.txt"
grep -q "engine  *LAMMPS" "$W/info.txt" || { cat "$W/info.txt"; fail "dem info does not name LAMMPS"; }
"$CHUTE" dem info --json "$W/np2.h5" | "$PY" -c 'import json,sys; d=json.load(sys.stdin); assert d["engine"].startswith("LAMMPS"), d["engine"]'
rc=0
"$CHUTE" calibrate friction "$W/np1.h5" "$W/np2.h5" "$W/chute.h5" --include-unsteady --json >"$W/cal.json" 2>"$W/cal.err" || rc=$?
[ "$rc" -le 1 ] || { cat "$W/cal.err"; fail "calibrate refused the imported runs (exit $rc)"; }
"$PY" - "$W/cal.json" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
assert not d["skipped"], d["skipped"]
assert d["n_points"] == 6, d["n_points"]  # 3 runs, basal and wall
EOF
rc=0
"$CHUTE" compare --calib paper "$W/np2.h5" --include-unsteady --json >"$W/cmp.json" 2>"$W/cmp.err" || rc=$?
[ "$rc" -le 1 ] || { cat "$W/cmp.err"; fail "compare refused the imported run (exit $rc)"; }
grep -q "np2.h5" "$W/cmp.json" || fail "compare did not compare the imported run"
"$CHUTE" sweep index "$W/np1.h5" "$W/np2.h5" "$W/chute.h5" -o "$W/index" >/dev/null
[ "$(wc -l <"$W/index/index.csv")" -ge 4 ] || fail "sweep index has not indexed the three runs"

# --- bad input: named file, line, what ---
expect_refusal 2 "import-lammps" "$CHUTE" dem import-lammps "$W/export" -o "$W/none.h5"
mkdir "$W/cut"
cp "$W/np1"/{export.toml,scene.toml,in.chute.lmp,lammps.info,pairs.dump} "$W/cut/"
head -n 1000 "$W/np1/grains.dump" >"$W/cut/grains.dump"
expect_refusal 2 "line 1000" "$CHUTE" dem import-lammps "$W/cut" -o "$W/cut.h5"
# --- a sweep whose points name their engine: chute and LAMMPS (2 ranks, chute dem run-lammps) ---
cat >"$W/grid.toml" <<'EOF'
name = "engines"
[base.geometry]
length = 10.0
width = 10.0
holdup = 2.0
angle_deg = 30.0
[base.contact]
limit_damping = false
[base.run]
duration = 0.3
checkpoint_interval = 0.0
[base.output]
series_interval = 0.1
sample_interval = 0.05
[lammps]
ranks = 2
[vary]
engine = ["chute", "lammps"]
EOF
"$CHUTE" sweep run "$W/grid.toml" --out "$W/sweep" --threads 1 >"$W/sweep.txt" 2>&1 ||
  { cat "$W/sweep.txt"; fail "the sweep with a LAMMPS point failed"; }
grep -q "lmp -in in.chute.lmp" "$W/sweep/runs/r0001_engine-lammps.log" || fail "the LAMMPS point did not run LAMMPS"
"$PY" "$HERE/lammps_agree.py" "$W/sweep/runs/r0000_engine-chute.h5" "$W/sweep/runs/r0001_engine-lammps.h5" \
  "$TOL" --label "sweep point" >"$W/sweep_agree.txt" || { cat "$W/sweep_agree.txt"; fail "the sweep's two engines disagree"; }
grep -q "engine" "$W/sweep/index.csv" || fail "the index has no engine column"
expect_refusal 2 "not found on PATH" "$CHUTE" dem run-lammps "${SETS[@]}" --lmp no-such-lmp -o "$W/x.h5"
echo "lammps bridge: ok"
