#!/usr/bin/env bash
# Same chute scene (L=20, W=68, H=4, theta=30 deg, default coefficients), same settled packing,
# same number of steps, in chute and in LAMMPS (Debian `lammps`). Prints throughput
# (particle-steps/s), the chute/LAMMPS ratio measured in the same run, peak memory, the physics
# check, the specialised force loops and throughput vs N. One command:
#   bench/lammps_compare.sh            (env: STEPS=2000 SETTLE=5000 REPS=3 SCALE="1e3 1e4 1e5")
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build-bench}
STEPS=${STEPS:-2000}
SETTLE=${SETTLE:-5000}
REPS=${REPS:-3}
SCALE=${SCALE:-"1e3 1e4 1e5"}
WORK=${WORK:-$BUILD/bench-out}
mkdir -p "$WORK"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1

# --- what it needs (idempotent) ---
need=()
command -v lmp >/dev/null || need+=(lammps)
command -v mpirun >/dev/null || need+=(openmpi-bin)
[ -x /usr/bin/time ] || need+=(time)
if [ ${#need[@]} -gt 0 ]; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"
fi
[ -f "$BUILD/CMakeCache.txt" ] || cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD" -j2 --target chute_dem >/dev/null
BENCH=$BUILD/chute_bench
g++ -std=c++20 -O3 -DNDEBUG -fopenmp -I"$ROOT/dem/include" -I"$BUILD/generated" \
  -I/usr/include/hdf5/serial "$ROOT/bench/chute_bench.cpp" -o "$BENCH" \
  "$BUILD/dem/libchute_dem.a" "$BUILD/dem/libchute_runfile.a" \
  -L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5 -ltomlplusplus

# LAMMPS's fix wall/gran (this version) has no limit_damping keyword, so the comparison runs
# both codes with contact.limit_damping = false: identical laws for pairs and walls.
SCENE=(geometry.length=20 geometry.width=68 geometry.holdup=4 geometry.angle_deg=30
       contact.limit_damping=false)
val() { awk -v k="$1" '$1==k{print $2}' "$2"; }
med() { python3 -c 'import sys,statistics as s; v=[float(x) for x in sys.argv[1:]]; print("%.4g"%s.median(v))' "$@"; }
rss() { awk '/Maximum resident set size/{print $6}' "$1"; }

# --- settled packing, written as the LAMMPS data file both codes start from ---
DATA=$WORK/settled.data
if [ ! -f "$DATA" ]; then
  "$BENCH" settle "$DATA" "$SETTLE" "${SCENE[@]}" geometry.angle_deg=0 run.threads=2 > "$WORK/settle.txt"
fi
"$BENCH" coeffs "${SCENE[@]}" > "$WORK/coeffs.txt"
C=$WORK/coeffs.txt
N=$(awk '/^[0-9]+ atoms/{print $1}' "$DATA")
gx=$(python3 -c 'import math;print(repr(math.sin(math.radians(30))))')
gz=$(python3 -c 'import math;print(repr(-math.cos(math.radians(30))))')

lammps_run() { # ranks out
  local np=$1 out=$2 cmd=(lmp)
  [ "$np" -gt 1 ] && cmd=(mpirun -np "$np" --bind-to none lmp)
  /usr/bin/time -v -o "$out.time" "${cmd[@]}" -in "$ROOT/bench/lammps_in.lmp" -log none -screen "$out" \
    -var data "$DATA" -var steps "$STEPS" -var dt "$(val dt $C)" -var skin 0.2 -var W 68.0 -var yb f \
    -var kn "$(val grain_kn $C)" -var kt "$(val grain_kt $C)" -var gn "$(val grain_gamma_n $C)" \
    -var gt "$(val grain_gamma_t $C)" -var mu "$(val grain_mu $C)" -var ld "" \
    -var wkn "$(val wall_kn $C)" -var wkt "$(val wall_kt $C)" -var wgn "$(val wall_gamma_n $C)" \
    -var wgt "$(val wall_gamma_t $C)" -var wmu "$(val wall_mu $C)" \
    -var sidewall "fix side all wall/gran hooke/history $(val wall_kn $C) $(val wall_kt $C) $(val wall_gamma_n $C) $(val wall_gamma_t $C) $(val wall_mu $C) 1 yplane 0.0 68.0" \
    -var gx "$gx" -var gz "$gz" >/dev/null
}
lmp_pss() { awk '/^Loop time of/{t=$4; s=$9; n=$12; exit} END{printf "%.6g\n", n*s/t}' "$1"; }

echo "# chute vs LAMMPS: N=$N, $STEPS steps, dt=$(val dt $C), $(date -u +%F), $(nproc --all) cores, $(lscpu | awk -F: '/Model name/{gsub(/^ +/,"",$2);print $2}')"
declare -A PS
for rep in $(seq "$REPS"); do
  for t in 1 2; do # interleaved, so slow phases of the shared machine hit both codes alike
    lammps_run "$t" "$WORK/lmp_${t}_$rep.txt"
    PS[lmp_$t]+=" $(lmp_pss "$WORK/lmp_${t}_$rep.txt")"
    /usr/bin/time -v -o "$WORK/chute_${t}_$rep.time" "$BENCH" run "$DATA" "$STEPS" "${SCENE[@]}" \
      run.threads=$t > "$WORK/chute_${t}_$rep.txt"
    PS[chute_$t]+=" $(val particle_steps_per_s "$WORK/chute_${t}_$rep.txt")"
    PS[ratio_$t]+=" $(python3 -c "print($(val particle_steps_per_s "$WORK/chute_${t}_$rep.txt")/$(lmp_pss "$WORK/lmp_${t}_$rep.txt"))")"
  done
done
echo
echo "| threads/ranks | chute particle-steps/s | LAMMPS particle-steps/s | ratio chute/LAMMPS (per-run pairs) | chute peak RSS | LAMMPS peak RSS |"
echo "|---|---|---|---|---|---|"
for t in 1 2; do
  echo "| $t | $(med ${PS[chute_$t]}) | $(med ${PS[lmp_$t]}) | $(med ${PS[ratio_$t]}) (${PS[ratio_$t]# }) | $(( $(rss "$WORK/chute_${t}_1.time") / 1024 )) MiB ($(( $(rss "$WORK/chute_${t}_1.time") * 1024 / N )) B/particle) | $(( $(rss "$WORK/lmp_${t}_1.txt.time") / 1024 )) MiB$([ $t -gt 1 ] && echo ' (largest rank)') |"
done
echo
echo "chute speed-up 1->2 threads: $(python3 -c "import statistics as s;print('%.3g'%(s.median([$(echo ${PS[chute_2]} | tr ' ' ',')])/s.median([$(echo ${PS[chute_1]} | tr ' ' ',')])))"); LAMMPS 1->2 ranks: $(python3 -c "import statistics as s;print('%.3g'%(s.median([$(echo ${PS[lmp_2]} | tr ' ' ',')])/s.median([$(echo ${PS[lmp_1]} | tr ' ' ',')])))")"
echo
echo "Physics after $STEPS steps (t = $(val time "$WORK/chute_1_1.txt")), same packing:"
echo "| code | pair contacts | wall contacts | V_L |"
echo "|---|---|---|---|"
for t in 1 2; do
  echo "| chute, $t thread(s) | $(val pair_contacts "$WORK/chute_${t}_1.txt") | $(val wall_contacts "$WORK/chute_${t}_1.txt") | $(val V_L "$WORK/chute_${t}_1.txt") |"
  awk -v t=$t -v s=$STEPS '$1==s && NF==6{printf "| LAMMPS, %s rank(s) | %d | %d | %s |\n", t, $5/2, $6, $4}' "$WORK/lmp_${t}_1.txt"
done

# --- specialised force loops, same packing, 1 thread ---
echo
echo "Specialised force loops (chute, 1 thread, same packing, $STEPS steps; median of $REPS):"
echo "| variant | force_loop | particle-steps/s | vs full |"
echo "|---|---|---|---|"
declare -A SP
for rep in $(seq "$REPS"); do
  for v in full frictionless periodic_y; do
    extra=()
    [ $v = frictionless ] && extra=(grain.friction=0 wall.friction=0)
    [ $v = periodic_y ] && extra=('geometry.width="periodic"')
    "$BENCH" run "$DATA" "$STEPS" "${SCENE[@]}" geometry.width=68 "${extra[@]}" run.threads=1 > "$WORK/var_${v}_$rep.txt"
    SP[$v]+=" $(val particle_steps_per_s "$WORK/var_${v}_$rep.txt")"
  done
done
full=$(med ${SP[full]})
for v in full frictionless periodic_y; do
  m=$(med ${SP[$v]})
  echo "| $v | $(val force_loop "$WORK/var_${v}_1.txt") | $m | $(python3 -c "print('%.3g'%($m/$full))") |"
done

# --- throughput vs N (unsettled lattice packing from make_initial_packing, 1 thread) ---
echo
echo "Throughput vs N (chute, 1 thread, make_initial_packing, theta=30; peak RSS from /usr/bin/time):"
echo "| N | L x W | steps | particle-steps/s | peak RSS | bytes/particle |"
echo "|---|---|---|---|---|---|"
for s in $SCALE; do
  case $s in
    1e3) L=20; W=6.8; st=$((STEPS)) ;;
    1e4) L=20; W=68; st=$((STEPS / 2)) ;;
    1e5) L=200; W=68; st=$((STEPS / 10)) ;;
    1e6) L=2000; W=68; st=$((STEPS / 40)) ;;
  esac
  /usr/bin/time -v -o "$WORK/scale_$s.time" "$BENCH" run - "$st" "${SCENE[@]}" geometry.length=$L \
    geometry.width=$W run.threads=1 > "$WORK/scale_$s.txt"
  n=$(val N "$WORK/scale_$s.txt"); r=$(rss "$WORK/scale_$s.time")
  echo "| $n | $L x $W | $st | $(val particle_steps_per_s "$WORK/scale_$s.txt") | $((r / 1024)) MiB | $((r * 1024 / n)) |"
done
