#!/usr/bin/env bash
# chute vs LAMMPS from a campaign run's steady state (issue 24): the same grains, the same
# contact law, the same steps, production `chute dem run` (whole process, default diagnostics
# and output.diagnostics = []) against `lmp` / `mpirun -np 2 lmp`.
#
#   bench/lammps_dilated.sh prepare NAME RUN.h5 SCENE.toml   # data file, export, LAMMPS input
#   bench/lammps_dilated.sh skin NAME                        # LAMMPS serial loop time vs skin
#   bench/lammps_dilated.sh time NAME...                     # the timed, interleaved runs
#   bench/lammps_dilated.sh noise NAME                       # chute runs from perturbed starts
#   bench/lammps_dilated.sh table NAME...                    # markdown tables from the outputs
#
# prepare: RUN.h5's /checkpoint as a LAMMPS data file (scenes/dataset/checkpoint_to_lammps.py:
# positions, image flags, velocities, spins; the tangential springs start at zero in both
# codes), and `chute dem export-lammps SCENE` with initial.lammps_data = that file,
# contact.limit_damping = false (this LAMMPS's fix wall/gran has no limit_damping: the
# identical law for pairs and walls), run.mode = "duration", STEPS steps: the exact contact
# constants, one fix per wall. The timing input is the export's in.chute.lmp without its dumps
# and info (and the walls' per-grain contact arrays), with a thermo line at the start and the end (V_L, pair contacts x 2, wall contacts).
# Run `time` inside `campaign-paused` (it measures nothing on a busy machine); the rest anywhere.
# Knobs: CHUTE [build/chute] WORK [/tmp/lammps_dilated] STEPS [5000] REPS [3]
#   LMP_SKIN [from `skin`, else 0.2] SKINS ["0.1 0.2 0.3 0.4"] SKIN_STEPS [1500]
#   NOISE [3] PERTURB [1e-3] (rms velocity noise per component, sqrt(gD)) NICE [""]
#   LMP_PROCS ["* * 1"]: LAMMPS's processors grid, never split in z: a dilated bed's z range
#   can exceed W, and LAMMPS's default then cuts the bed in z, one rank holding almost all the
#   grains (the 30 deg state on 2 ranks: 8.3 s, no faster than 1 rank)
#   MAX_OVERLAP [0.25]: chute's tripwire limits.max_overlap (LAMMPS has none; the campaign's 0.1
#   stopped a 30 deg run with limit_damping = false at an overlap of 0.11 D)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
CHUTE=${CHUTE:-$ROOT/build/chute}
WORK=${WORK:-/tmp/lammps_dilated}
STEPS=${STEPS:-5000} REPS=${REPS:-3} SKINS=${SKINS:-0.1 0.2 0.3 0.4} SKIN_STEPS=${SKIN_STEPS:-1500}
NOISE=${NOISE:-3} PERTURB=${PERTURB:-1e-3} NICE=${NICE:-} MAX_OVERLAP=${MAX_OVERLAP:-0.25}
LMP_PROCS=${LMP_PROCS:-* * 1}
PY=/usr/bin/python3
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
MPIRUN=(mpirun --bind-to none)
[ "$(id -u)" = 0 ] && MPIRUN+=(--allow-run-as-root)
mkdir -p "$WORK"
cmd=${1:?usage: see the header}; shift

# the chute run of state $1 into CMD: threads $2, diagnostics $3 (default|none), output $4,
# data [$5]
chute_cmd() {
  local d=$WORK/$1 extra=()
  [ "$3" = none ] && extra=(--set 'output.diagnostics=[]')
  CMD=("$CHUTE" dem run "$d/scene.toml" -o "$4" --overwrite --quiet \
    --set "initial.lammps_data=\"${5:-$d/state.data}\"" --set contact.limit_damping=false \
    --set 'run.mode="duration"' --set "run.duration=$(cat "$d/duration")" \
    --set "run.threads=$2" --set "limits.max_overlap=$MAX_OVERLAP" "${extra[@]}")
}
timed() { # out-prefix cpu(-1: unpinned) command...
  local o=$1 cpu=$2; shift 2
  local pin=()
  [ "$cpu" -ge 0 ] && pin=(taskset -c "$cpu")
  $NICE "${pin[@]}" /usr/bin/time -f '%e %U %S' -o "$o.time" "$@" >"$o.out" 2>&1
}
lmp_run() { # state ranks skin out cpu
  local d=$WORK/$1 l=(lmp)
  [ "$2" -gt 1 ] && l=("${MPIRUN[@]}" -np "$2" lmp)
  (cd "$d/export" && timed "$4" "$5" "${l[@]}" -in in.time.lmp -var skin "$3" -log none -screen "$4.screen")
}

case $cmd in
prepare)
  name=$1 run=$2 scene=$3 d=$WORK/$1
  mkdir -p "$d"
  cp "$scene" "$d/scene.toml"
  $PY "$ROOT/scenes/dataset/checkpoint_to_lammps.py" "$run" "$d/state.data"
  dt=$($PY -c "import h5py,sys; print(repr(float(h5py.File(sys.argv[1],'r')['parameters'].attrs['dt'])))" "$run")
  # the export derives the constants (and dt) for limit_damping = false; a first pass gives dt
  export_it() {
    "$CHUTE" dem export-lammps "$d/scene.toml" --set "initial.lammps_data=\"$d/state.data\"" \
      --set contact.limit_damping=false --set 'run.mode="duration"' --set "run.duration=$1" \
      --set run.checkpoint_interval=0 \
      -o "$d/export" --overwrite >"$d/export.txt"
  }
  export_it "$($PY -c "print(repr($STEPS * $dt))")"
  dt=$(awk '/^timestep/{print $2; exit}' "$d/export/in.chute.lmp")
  $PY -c "print(repr(($STEPS + 0.25) * $dt))" >"$d/duration" # llround(duration/dt) = STEPS
  export_it "$(cat "$d/duration")"
  steps=$(awk '/^run /{print $2; exit}' "$d/export/in.chute.lmp")
  [ "$steps" = "$STEPS" ] || { echo "export runs $steps steps, not $STEPS" >&2; exit 1; }
  W=$(awk '/^fix +wall_hi/{print $NF == "contacts" ? $(NF-1) : $NF; exit}' "$d/export/in.chute.lmp")
  # The timing input: the export without dumps, info and the dumps' step variables; LAMMPS's
  # skin from -var skin; contacts counted as in bench/lammps_in.lmp at the first and last step.
  awk -v W="$W" -v P="$LMP_PROCS" '
    /^(dump|dump_modify|info|thermo_style|thermo |compute +contact_)/ {next}
    /^variable +next_/ {next}
    /^read_data/ {print "processors      " P}
    /^neighbor/ {print "neighbor        ${skin} bin"; next}
    /^fix .*wall\/gran/ {sub(/ contacts$/, "")}
    /^run / {
      print "compute         cc all contact/atom"
      print "compute         csum all reduce sum c_cc"
      print "variable        wb atom \"(z<0.5)+(y<0.5)+(y>(" W "-0.5))\""
      print "compute         wsum all reduce sum v_wb"
      print "variable        vl equal vcm(all,x)"
      print "thermo_style    custom step atoms ke v_vl c_csum c_wsum"
      print "thermo_modify   lost error format float %.10g norm no"
      print "thermo          " $2
    }
    {print}' "$d/export/in.chute.lmp" >"$d/export/in.time.lmp"
  echo "$d: $(awk '/atoms/{print $1; exit}' "$d/state.data") grains, dt $dt, $steps steps, W $W"
  grep -E '^#   grain|^pair_style|^fix' "$d/export/in.time.lmp"
  ;;
skin) # serial LAMMPS loop time at each skin, 2 rounds, pinned to CPU 0
  d=$WORK/$1
  for round in 1 2; do
    for s in $SKINS; do
      sed "s/^run .*/run             $SKIN_STEPS/; s/^thermo  .*/thermo          $SKIN_STEPS/" \
        "$d/export/in.time.lmp" >"$d/export/in.skin.lmp"
      o=$d/skin_${s}_$round
      (cd "$d/export" && timed "$o" 0 lmp -in in.skin.lmp -var skin "$s" -log none -screen "$o.screen")
      echo "skin $s round $round: $(awk '/^Loop time/{print $4; exit}' "$o.screen") s, $(awk '/^Neighbor list builds/{print $NF; exit}' "$o.screen") builds"
    done
  done | tee "$d/skin.txt"
  # the skin with the smallest median loop time
  awk '{t[$2]=t[$2] " " $5} END{for (s in t) print s, t[s]}' "$d/skin.txt" |
    $PY -c 'import sys,statistics as st; r=[(st.median(map(float,l.split()[1:])), l.split()[0]) for l in sys.stdin]; print(min(r)[1])' \
    >"$d/best_skin"
  echo "best skin: $(cat "$d/best_skin")"
  ;;
time) # REPS rounds; each: per state LAMMPS 1, chute 1 default, chute 1 none, LAMMPS 2, chute 2 x2
  date -u +%FT%TZ >"$WORK/time_start"
  cut -d' ' -f1-3 /proc/loadavg >"$WORK/time_load"
  for rep in $(seq "$REPS"); do
    cpu=$(((rep - 1) % 2))
    for name in "$@"; do
      d=$WORK/$name
      skin=${LMP_SKIN:-$(cat "$d/best_skin" 2>/dev/null || echo 0.2)}
      echo "$skin" >"$d/lmp_skin_used"
      lmp_run "$name" 1 "$skin" "$d/lmp1_$rep" "$cpu"
      for dg in default none; do
        chute_cmd "$name" 1 "$dg" "$d/chute1_${dg}_$rep.h5"
        timed "$d/chute1_${dg}_$rep" "$cpu" "${CMD[@]}"
      done
      lmp_run "$name" 2 "$skin" "$d/lmp2_$rep" -1
      for dg in default none; do
        chute_cmd "$name" 2 "$dg" "$d/chute2_${dg}_$rep.h5"
        timed "$d/chute2_${dg}_$rep" -1 "${CMD[@]}"
      done
      echo "rep $rep $name: lmp1 $(cat "$d/lmp1_$rep.time") chute1 $(cat "$d/chute1_default_${rep}.time") / $(cat "$d/chute1_none_${rep}.time") lmp2 $(cat "$d/lmp2_$rep.time") chute2 $(cat "$d/chute2_default_${rep}.time") / $(cat "$d/chute2_none_${rep}.time")"
    done
  done
  cut -d' ' -f1-3 /proc/loadavg >"$WORK/time_load_end"
  ;;
noise) # NOISE chute runs (1 thread, no diagnostics) from the state with velocity noise
  d=$WORK/$1
  for k in $(seq "$NOISE"); do
    $PY - "$d/state.data" "$d/noise_$k.data" "$PERTURB" "$k" <<'EOF'
import sys, numpy as np
src, out, eps, seed = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
rng = np.random.default_rng(seed)
lines = open(src).read().split("\n")
i = lines.index("Velocities") + 2
while i < len(lines) and lines[i].strip():
    f = lines[i].split()
    v = [float(x) + eps * rng.standard_normal() for x in f[1:4]]
    lines[i] = " ".join([f[0]] + [repr(x) for x in v] + f[4:])
    i += 1
open(out, "w").write("\n".join(lines))
EOF
    chute_cmd "$1" 1 none "$d/noise_$k.h5" "$d/noise_$k.data"
    $NICE "${CMD[@]}" >"$d/noise_$k.out" 2>&1
    echo "noise $k done"
  done
  ;;
table)
  $PY - "$WORK" "$STEPS" "$@" <<'EOF'
import sys, statistics as st, h5py, glob, re, os
import numpy as np
work, steps, names = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def tm(p):  # wall user sys
    return [float(x) for x in open(p).read().split()[:3]]
def lmp(p):
    t = open(p).read()
    loop = float(re.search(r"Loop time of ([0-9.e+-]+)", t).group(1))
    cpu = float(re.search(r"([0-9.]+)% CPU use", t).group(1)) / 100
    rows = [l.split() for l in t.split("\n") if re.match(r"^\s*\d+\s+\d+\s", l)]
    last = rows[-1]
    builds = int(re.search(r"Neighbor list builds = (\d+)", t).group(1))
    return loop, cpu, float(last[3]), float(last[4]) / 2, float(last[5]), builds, rows[0]
def contacts(x, r, L, W):  # pairs with |x_i - x_j| < r_i + r_j (periodic in x), grains at walls
    n, pairs = len(r), 0
    for a in range(0, n, 512):
        d = x[a:a + 512, None, :] - x[None, :, :]
        d[..., 0] -= L * np.round(d[..., 0] / L)
        close = (d ** 2).sum(-1) < (r[a:a + 512, None] + r[None, :]) ** 2
        j = np.arange(n)[None, :]; i = np.arange(a, min(a + 512, n))[:, None]
        pairs += int((close & (j > i)).sum())
    walls = int((x[:, 2] < r).sum() + (x[:, 1] < r).sum() + (x[:, 1] > W - r).sum())
    return pairs, walls
def chute(p):  # the final /checkpoint: V_L = mean v_x, contacts counted as LAMMPS's thermo does
    with h5py.File(p, "r") as f:
        c = f["checkpoint"]
        x, v, r = c["x"][()], c["v"][()], c["r"][()]
        step = int(c.attrs["step"])
        L, W = float(f["summary"].attrs["length"]), float(f["summary"].attrs["width"])
        loop = float(f["provenance"].attrs["wall_seconds"])
    pc, wc = contacts(x, r, L, W)
    return loop, float(v[:, 0].mean()), pc, wc, step, float("nan")
def med(v): return st.median(v)
for n in names:
    d = f"{work}/{n}"
    reps = sorted(int(re.search(r"_(\d+)\.time$", p).group(1)) for p in glob.glob(f"{d}/lmp1_*.time"))
    N = int(open(f"{d}/state.data").read().split("\n")[2].split()[0])
    skin = open(f"{d}/lmp_skin_used").read().strip()
    print(f"\n### {n} (N = {N}, {steps} steps, LAMMPS skin {skin}, chute skin of the scene)\n")
    print("| code | threads / ranks | diagnostics | whole process s (runs) | stepping loop s | particle-steps/s (loop) | CPU use | LAMMPS / this, whole process (per-rep pairs) | loop |")
    print("|---|---|---|---|---|---|---|---|---|")
    res = {}
    for t in (1, 2):
        L = [lmp(f"{d}/lmp{t}_{r}.screen") for r in reps]
        Lt = [tm(f"{d}/lmp{t}_{r}.time") for r in reps]
        res[("lmp", t)] = (Lt, L)
        wall = [x[0] for x in Lt]; loop = [x[0] for x in L]
        cpu = med([(x[1] + x[2]) / x[0] / t for x in Lt])
        print(f"| LAMMPS | {t} | thermo at 0 and end | **{med(wall):.2f}** ({', '.join('%.2f' % w for w in wall)}) | {med(loop):.2f} | {N*steps/med(loop):.3g} | {cpu:.2f} (LAMMPS: {med([x[1] for x in L]):.3f}) | 1 | 1 |")
        for dg in ("default", "none"):
            C = [chute(f"{d}/chute{t}_{dg}_{r}.h5") for r in reps]
            Ct = [tm(f"{d}/chute{t}_{dg}_{r}.time") for r in reps]
            res[("chute", t, dg)] = (Ct, C)
            wall = [x[0] for x in Ct]; loop = [x[0] for x in C]
            cpu = med([(x[1] + x[2]) / x[0] / t for x in Ct])
            rw = [a[0] / b[0] for a, b in zip(Lt, Ct)]; rl = [a[0] / b[0] for a, b in zip(L, C)]
            print(f"| chute | {t} | {dg} | **{med(wall):.2f}** ({', '.join('%.2f' % w for w in wall)}) | {med(loop):.2f} | {N*steps/med(loop):.3g} | {cpu:.2f} | **{med(rw):.2f}** ({', '.join('%.2f' % x for x in rw)}) | {med(rl):.2f} |")
    print(f"\nSpeed-up 1 -> 2 (whole process): LAMMPS {med([x[0] for x in res[('lmp',1)][0]])/med([x[0] for x in res[('lmp',2)][0]]):.2f}, "
          f"chute default {med([x[0] for x in res[('chute',1,'default')][0]])/med([x[0] for x in res[('chute',2,'default')][0]]):.2f}, "
          f"chute none {med([x[0] for x in res[('chute',1,'none')][0]])/med([x[0] for x in res[('chute',2,'none')][0]]):.2f}. "
          f"LAMMPS neighbour-list builds (serial, rep 1): {res[('lmp',1)][1][0][5]}.")
    # physics
    print(f"\nPhysics after {steps} steps (rep 1 of each; noise: chute runs with velocity noise, if any):\n")
    print("| run | step | V_L | pair contacts | wall contacts |")
    print("|---|---|---|---|---|")
    l0 = res[("lmp", 1)][1][0][6]
    with h5py.File(glob.glob(f"{d}/chute1_none_1.h5")[0], "r") as f:
        L_, W_ = float(f["summary"].attrs["length"]), float(f["summary"].attrs["width"])
    x0 = np.array([[float(t) for t in l.split()[4:7]] for l in open(f"{d}/state.data").read().split("Atoms # sphere")[1].split("Velocities")[0].strip().split("\n")])
    v0 = np.array([[float(t) for t in l.split()[1:4]] for l in open(f"{d}/state.data").read().split("Velocities")[1].strip().split("\n")])
    pc0, wc0 = contacts(x0, np.full(len(x0), 0.5), L_, W_)
    print(f"| start (the data file; LAMMPS's thermo at step 0) | 0 | {v0[:, 0].mean():.10g} / {float(l0[3]):.10g} | {pc0} / {float(l0[4])/2:.0f} | {wc0} / {float(l0[5]):.0f} |")
    allc = []
    for t in (1, 2):
        l = res[("lmp", t)][1][0]
        print(f"| LAMMPS {t} | {steps} | {l[2]:.10g} | {l[3]:.0f} | {l[4]:.0f} |")
        for dg in ("default", "none"):
            c = res[("chute", t, dg)][1][0]
            print(f"| chute {t} {dg} | {c[4]} | {c[1]:.10g} | {c[2]} | {c[3]} |")
    ens = [res[("chute", 1, "none")][1][0]]
    for p in sorted(glob.glob(f"{d}/noise_*.h5")):
        try:
            c = chute(p)
        except Exception:
            continue
        ens.append(c)
        print(f"| chute 1, {os.path.basename(p)} | {c[4]} | {c[1]:.10g} | {c[2]} | {c[3]} |")
    if len(ens) > 1:
        l = res[("lmp", 1)][1][0]
        for q, nm, lv in ((1, "V_L", l[2]), (2, "pair contacts", l[3]), (3, "wall contacts", l[4])):
            v = [e[q] for e in ens]; s = st.stdev(v); m = st.mean(v)
            print(f"\n{nm}: chute ensemble mean {m:.6g}, sigma {s:.3g}; LAMMPS 1 - chute mean = {lv - m:+.4g} ({(lv - m)/m*100:+.3f} %), {abs(lv - m)/s if s else float('inf'):.2f} sigma", end="")
        print()
EOF
  ;;
*) echo "unknown command $cmd" >&2; exit 2 ;;
esac
