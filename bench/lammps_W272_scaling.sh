#!/usr/bin/env bash
# LAMMPS's cost per step on 1 and 2 ranks for the W = 272 demonstration (issue 27):
# the same STEPS-step segment, REPS interleaved repetitions (1, 2, 1, 2, ...), medians.
#   bench/lammps_W272_scaling.sh CHUTE WORK [RESTART]
# Without RESTART the segment starts from the scene's initial packing (a loose lattice at rest);
# with RESTART (a LAMMPS restart file of the same export, e.g. the long run's last state) it
# starts from that state: the springs (pair and wall history) come from the file.
# Prints one line per run (ranks, loop seconds, CPU %, breakdown) and the medians, as TSV on
# stdout. Knobs: STEPS [2000] REPS [3] SCENE [scenes/lammps/W272_H4_theta25.toml]
# Run on a quiet machine: campaign-paused bench/lammps_W272_scaling.sh ...
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
CHUTE=$1 WORK=$2 RESTART=${3:-}
STEPS=${STEPS:-2000} REPS=${REPS:-3} SCENE=${SCENE:-$ROOT/scenes/lammps/W272_H4_theta25.toml}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
mkdir -p "$WORK"
EXP=$WORK/export
if [ ! -e "$EXP/in.chute.lmp" ]; then
  # The run's own export with dumps only at the segment's ends (no pair dump): what is timed is
  # stepping. The duration is STEPS time steps.
  dt=$("$CHUTE" dem export-lammps "$SCENE" --accept wall_limit_damping -o "$EXP.probe" --overwrite |
    sed -n 's/.* steps of dt = \([0-9.e+-]*\),.*/\1/p')
  rm -rf "$EXP.probe"
  dur=$(/usr/bin/python3 -c "print(repr($STEPS * $dt))")
  "$CHUTE" dem export-lammps "$SCENE" --accept wall_limit_damping --set run.duration="$dur" \
    --set 'output.diagnostics=[]' --set output.series_interval=1e6 -o "$EXP" >/dev/null
fi
input=in.chute.lmp
if [ -n "$RESTART" ]; then
  # From the restart: what read_restart restores (box, atoms, pair style and its history) is
  # not given again; the wall fixes are given again under their ids (their history is restored).
  RESTART=$(cd "$(dirname "$RESTART")" && pwd)/$(basename "$RESTART")
  sed -e '/^units\|^atom_style\|^atom_modify\|^boundary\|^pair_style\|^pair_coeff/d' \
      -e "s|^read_data .*|read_restart $RESTART|" \
      -e "s|^run .*|run $STEPS|" "$EXP/in.chute.lmp" |
    sed -e '/^dump\|^variable\|^compute/d' >"$EXP/in.segment.lmp"
  input=in.segment.lmp
fi
printf "rep\tranks\tsteps\tloop_s\ts_per_step\tcpu_pct\tpair_pct\tmodify_pct\tcomm_pct\toutput_pct\tneigh_pct\n"
for rep in $(seq 1 "$REPS"); do
  for np in 1 2; do
    d=$WORK/r${rep}_np$np
    rm -rf "$d" && cp -r "$EXP" "$d"
    if [ "$np" = 1 ]; then
      (cd "$d" && lmp -in "$input" -log log.lammps -screen none)
    else
      (cd "$d" && mpirun --allow-run-as-root -np 2 lmp -in "$input" -log log.lammps -screen none)
    fi
    /usr/bin/python3 - "$d/log.lammps" "$rep" "$np" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
m = re.search(r"Loop time of ([0-9.e+-]+) on \d+ procs for (\d+) steps", t)
cpu = re.search(r"([0-9.]+)% CPU use", t)
part = lambda n: (re.search(n + r"\s*\|[^|]*\|[^|]*\|[^|]*\|[^|]*\|\s*([0-9.]+)", t) or [None, "nan"])[1]
loop, steps = float(m[1]), int(m[2])
print("\t".join([sys.argv[2], sys.argv[3], str(steps), f"{loop:.3f}", f"{loop/steps:.3e}", cpu[1],
                 part("Pair"), part("Modify"), part("Comm"), part("Output"), part("Neigh")]))
PY
  done
done
