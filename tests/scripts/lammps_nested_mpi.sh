#!/usr/bin/env bash
# LAMMPS points in a sweep that itself runs under mpirun (chute's MPI sweep, docs/cluster.md):
#   [lammps] ranks = 1  each point runs lmp alone, as a job of its own (run-lammps removes the
#                       sweep job's OMPI_/PMIX_/PMI_ variables; with them lmp tries to join the
#                       sweep's job and hangs): the sweep finishes, and its LAMMPS point agrees
#                       with its chute point (tests/scripts/lammps_agree.py)
#   [lammps] ranks = 2  would nest mpirun, which OpenMPI refuses ("mpirun does not support
#                       recursive calls"): the sweep is refused before any point runs, with
#                       what to do; chute dem run-lammps --ranks 2 under mpirun likewise
# usage: lammps_nested_mpi.sh CHUTE [MPIEXEC]      exit 77 (skipped) without lmp or MPI
set -euo pipefail
CHUTE=$1
MPIEXEC=${2:-mpirun}
HERE=$(cd "$(dirname "$0")" && pwd)
PY=/usr/bin/python3
command -v lmp >/dev/null || { echo "SKIP: no lmp"; exit 77; }
command -v "$MPIEXEC" >/dev/null || { echo "SKIP: no $MPIEXEC"; exit 77; }
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
export OMP_NUM_THREADS=1 OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fail() { echo "FAIL: $*"; exit 1; }
grid() { # RANKS: a grid of one chute and one LAMMPS point
  cat <<EOF2
name = "nested"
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
ranks = $1
[vary]
engine = ["chute", "lammps"]
EOF2
}
grid 1 >"$W/one.toml"
grid 2 >"$W/two.toml"
# A hang (lmp joining the sweep's job) must fail the test, not stall it.
rc=0
timeout 240 "$MPIEXEC" -np 2 "$CHUTE" sweep run "$W/one.toml" --out "$W/one" --threads 1 \
  >"$W/one.txt" 2>&1 || rc=$?
[ "$rc" = 0 ] || { cat "$W/one.txt"; fail "the MPI sweep with a 1-rank LAMMPS point exited $rc"; }
grep -q "Nprocs = 1" "$W/one/runs/r0001_engine-lammps.h5.lammps/lammps.info" ||
  fail "the LAMMPS point did not run as a job of its own, on 1 rank"
"$PY" "$HERE/lammps_agree.py" "$W/one/runs/r0000_engine-chute.h5" \
  "$W/one/runs/r0001_engine-lammps.h5" 0.005 --label "MPI sweep, lmp alone" >"$W/agree.txt" ||
  { cat "$W/agree.txt"; fail "the MPI sweep's two engines disagree"; }
echo "MPI sweep (2 ranks), LAMMPS point on 1 rank: finished, agrees with the chute point"
rc=0
timeout 120 "$MPIEXEC" -np 2 "$CHUTE" sweep run "$W/two.toml" --out "$W/two" --threads 1 \
  >"$W/two.txt" 2>&1 || rc=$?
[ "$rc" = 2 ] || { cat "$W/two.txt"; fail "the MPI sweep with 2-rank LAMMPS points exited $rc, not 2"; }
for text in "nested mpirun" "ranks = 2" "--workers" "ranks = 1"; do
  grep -qF -- "$text" "$W/two.txt" || { cat "$W/two.txt"; fail "the refusal does not say '$text'"; }
done
[ ! -e "$W/two/runs/r0000_engine-chute.h5" ] || fail "a refused sweep ran a point"
echo "MPI sweep with [lammps] ranks = 2: refused before any point: $(grep -o 'nested mpirun[^.]*' "$W/two.txt" | head -1)"
rc=0
timeout 60 "$MPIEXEC" -np 1 "$CHUTE" dem run-lammps --set geometry.length=10 --set geometry.width=10 \
  --set geometry.holdup=2 --set contact.limit_damping=false --set run.duration=0.1 --ranks 2 \
  -o "$W/x.h5" >"$W/x.txt" 2>&1 || rc=$?
[ "$rc" = 2 ] && grep -qF "nested mpirun" "$W/x.txt" ||
  { cat "$W/x.txt"; fail "run-lammps --ranks 2 under mpirun: exit $rc, not a refusal"; }
[ ! -e "$W/x.h5.lammps" ] || fail "the refused run-lammps exported or ran LAMMPS"
echo "lammps nested mpi: ok"
