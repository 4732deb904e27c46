#!/usr/bin/env bash
# chute vs LAMMPS on the same chute scene (issue 5): L = 20, W = 68, H = 4, theta = 30 deg, the
# default coefficients, the same settled packing (settled in chute, written as a LAMMPS data
# file, read by both codes: scene key initial.lammps_data / LAMMPS read_data), the same steps.
# Prints (and writes to bench/results/<date>-lammps_compare.md) markdown tables:
#   1. throughput (particle-steps/s), serial and 2 threads / 2 MPI ranks, ratio in the same run,
#      peak memory (/usr/bin/time -v max RSS)
#   2. physics check: V_L, pair and wall contacts along the same steps, against the spread of a
#      chute ensemble with perturbed initial velocities (the noise of one trajectory)
#   3. profile: the force loop timed alone (ns per contact), list rebuilds, the rest; LAMMPS's own
#      timing breakdown (ns per pair contact); perf's hottest symbols when perf works
#   4. only what a scene calls for: frictionless, no side walls, no / fewer field diagnostics;
#      and the near list's worth (whole_list: contact.near_skin = 0)
#   5. throughput and memory vs N, 1e3 .. 1e6 (a settled 20 x 6.8 cell replicated along x)
#
# One command (on an idle machine; ~17 core-minutes, ~13 min elapsed, measured 2026-12-18):
#   bench/lammps_compare.sh [BUILD_DIR]
# Knobs (environment; defaults in brackets):
#   BUILD [build-bench] CHUTE [$BUILD/chute] NOBUILD [0: build chute, chute_dem, chute_bench]
#   NICE [""; e.g. "nice -n 10"] SMOKE [0; 1: tiny settings, results under $WORK, for testing]
#   L [20] W [68] H [4] THETA [30] STEPS [5000] REPS [3] THREADS ["1 2"]
#   SETTLE_MAX [200000] SETTLE_KE [1e-5] FRESH [0; 1: settle again]
#   PHYS_STEPS [20000] PHYS_EVERY [2000] ENS [3] PERTURB [1e-3]
#   PROFILE [1] PROFILE_REPS [50] PERF [auto; 0: off]
#   VARIANTS [1] DIAG_DURATION [2.0]
#   SCALE ["1e3 1e4 1e5 1e6"; "" skips the sweep] SCALE_W [6.8] SCALE_STEPS [500] SCALE_LAMMPS [1]
#   SCALE_ROUNDS [3] rounds through all N (the sweep's ratios: medians of same-round ratios)
#   RESULTS [bench/results] WORK [$BUILD/bench-out]
#   PIN [auto; 0: off] serial timing runs pinned (taskset): both codes of a pair on one CPU, the
#       CPU alternating with the repetition. On a VM the vCPUs may run at different speeds for
#       minutes (measured 2026-12-18 here: 1.3x apart), which unpinned would land in the ratio.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${1:-${BUILD:-$ROOT/build-bench}}
BUILD=$(mkdir -p "$BUILD" && cd "$BUILD" && pwd)
CHUTE=${CHUTE:-$BUILD/chute}
NICE=${NICE:-}
SMOKE=${SMOKE:-0}
if [ "$SMOKE" = 1 ]; then # every stage once, in seconds: checks the script, measures nothing
  : "${W:=6.8}" "${STEPS:=200}" "${REPS:=1}" "${SETTLE_MAX:=4000}" "${PHYS_STEPS:=400}"
  : "${PHYS_EVERY:=200}" "${ENS:=2}" "${PROFILE_REPS:=5}" "${DIAG_DURATION:=0.05}"
  : "${SCALE=1e3 1e4}" "${SCALE_STEPS:=50}" "${SCALE_ROUNDS:=2}"
fi
L=${L:-20} W=${W:-68} H=${H:-4} THETA=${THETA:-30}
STEPS=${STEPS:-5000} REPS=${REPS:-3} THREADS=${THREADS:-1 2}
SETTLE_MAX=${SETTLE_MAX:-200000} SETTLE_KE=${SETTLE_KE:-1e-5} FRESH=${FRESH:-0}
PHYS_STEPS=${PHYS_STEPS:-20000} PHYS_EVERY=${PHYS_EVERY:-2000} ENS=${ENS:-3} PERTURB=${PERTURB:-1e-3}
PROFILE=${PROFILE:-1} PROFILE_REPS=${PROFILE_REPS:-50} PERF=${PERF:-auto}
VARIANTS=${VARIANTS:-1} DIAG_DURATION=${DIAG_DURATION:-2.0}
SCALE=${SCALE-1e3 1e4 1e5 1e6} SCALE_W=${SCALE_W:-6.8} SCALE_STEPS=${SCALE_STEPS:-500}
SCALE_LAMMPS=${SCALE_LAMMPS:-1} SCALE_ROUNDS=${SCALE_ROUNDS:-3}
PIN=${PIN:-auto}
WORK=${WORK:-$BUILD/bench-out$([ "$SMOKE" = 1 ] && echo -smoke || true)}
if [ "$SMOKE" = 1 ]; then RESULTS=${RESULTS:-$WORK/results}; else RESULTS=${RESULTS:-$ROOT/bench/results}; fi
mkdir -p "$WORK" "$RESULTS"
STAMP=$(date -u +%F)
MD=$RESULTS/$STAMP-lammps_compare$([ "$SMOKE" = 1 ] && echo -smoke || true).md
: >"$MD"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
PY=/usr/bin/python3
say() { printf '%s\n' "$*" | tee -a "$MD"; }
val() { awk -v k="$1" '$1==k{print $2; exit}' "$2"; }
calc() { $PY -c "import math,statistics as st; print($1)"; }
med() { $PY -c 'import sys,statistics as s; print("%.4g" % s.median(float(x) for x in sys.argv[1:]))' "$@"; }
rss_kb() { awk '/Maximum resident set size/{print $6}' "$1"; }
medratio() { $PY -c 'import sys,statistics as s; a,b=(list(map(float,x.split())) for x in sys.argv[1:3]); print("%.3g" % (s.median(a)/s.median(b)))' "$1" "$2"; }
fmt() { $PY -c "import sys; print('%.3g' % float(sys.argv[1]))" "$1"; }

# --- what it needs (idempotent) ---
need=()
command -v lmp >/dev/null || need+=(lammps)
command -v mpirun >/dev/null || need+=(openmpi-bin)
[ -x /usr/bin/time ] || need+=(time)
if [ ${#need[@]} -gt 0 ]; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"
fi
PINCMD="" # taskset prefix of the next timed serial run (pin_to)
pin_to() { # CPU index (taken modulo the CPUs); PIN=0 or no taskset: no pinning
  PINCMD=""
  if [ "$PIN" != 0 ] && command -v taskset >/dev/null && [ "$(nproc --all)" -gt 1 ]; then
    PINCMD="taskset -c $(($1 % $(nproc --all)))"
  fi
}
MPIRUN=(mpirun --bind-to none)
[ "$(id -u)" = 0 ] && MPIRUN+=(--allow-run-as-root)
BENCH=$BUILD/chute_bench
[ -x "$BUILD/bench/chute_bench" ] && BENCH=$BUILD/bench/chute_bench
if [ "${NOBUILD:-0}" != 1 ]; then
  [ -f "$BUILD/CMakeCache.txt" ] || cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
  $NICE cmake --build "$BUILD" -j2 --target chute chute_dem >/dev/null
  # The CMake target when bench/CMakeLists.txt is enabled, else the same compile by hand.
  if grep -q '^ *add_subdirectory(bench)' "$ROOT/CMakeLists.txt"; then
    $NICE cmake --build "$BUILD" -j2 --target chute_bench >/dev/null
    BENCH=$BUILD/bench/chute_bench
  else
    $NICE g++ -std=c++20 -O3 -DNDEBUG -fopenmp -I"$ROOT/dem/include" -I"$ROOT/dem/common/include" \
      -I"$ROOT/dem/runfile/include" -I"$ROOT/dem/src" \
      -I"$BUILD/generated" -I/usr/include/hdf5/serial "$ROOT/bench/chute_bench.cpp" -o "$BENCH" \
      "$BUILD/dem/libchute_dem.a" "$BUILD/dem/libchute_runfile.a" \
      -L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5 -ltomlplusplus
  fi
fi
[ -x "$BENCH" ] || { echo "no chute_bench at $BENCH" >&2; exit 2; }
[ -x "$CHUTE" ] || { echo "no chute binary at $CHUTE (CHUTE=...)" >&2; exit 2; }

# LAMMPS 20220106's fix wall/gran has no limit_damping keyword, so both codes run with
# contact.limit_damping = false: the identical law for pairs and walls.
SCENE=(geometry.length=$L geometry.width=$W geometry.holdup=$H geometry.angle_deg=$THETA
       contact.limit_damping=false)
# Settling: flat base, stronger damping and a larger step, to rest in ~30 time units; the
# packing is what both codes start from, tilted to THETA with the default coefficients.
SETTLE_SET=(geometry.angle_deg=0 grain.restitution=0.5 wall.restitution=0.5
            contact.steps_per_collision=20 run.threads=2)
settle() { # out L W
  local out=$1
  if [ "$FRESH" = 1 ] || [ ! -s "$out" ]; then
    $NICE "$BENCH" settle "$out" "$SETTLE_MAX" --ke "$SETTLE_KE" "${SCENE[@]}" geometry.length=$2 \
      geometry.width=$3 "${SETTLE_SET[@]}" >"$out.txt"
  fi
}
DATA=$WORK/settled_L${L}_W${W}_H${H}_s${SETTLE_MAX}_ke${SETTLE_KE}.data
CELL=$WORK/settled_L20_W${SCALE_W}_H${H}_s${SETTLE_MAX}_ke${SETTLE_KE}.data
settle "$DATA" "$L" "$W"
"$BENCH" coeffs "${SCENE[@]}" >"$WORK/coeffs.txt"
C=$WORK/coeffs.txt
N=$(awk '/^[0-9]+ atoms/{print $1; exit}' "$DATA")
gx=$(calc "repr(math.sin(math.radians($THETA)))")
gz=$(calc "repr(-math.cos(math.radians($THETA)))")

lammps_run() { # ranks screen-file data steps every rep W [extra lmp args]
  local np=$1 out=$2 data=$3 steps=$4 every=$5 rep=$6 w=$7 cmd=(lmp)
  [ "$np" -gt 1 ] && cmd=("${MPIRUN[@]}" -np "$np" lmp)
  $NICE $PINCMD /usr/bin/time -v -o "$out.time" "${cmd[@]}" -in "$ROOT/bench/lammps_in.lmp" -log none \
    -screen "$out" -var data "$data" -var steps "$steps" -var every "$every" -var rep "$rep" \
    -var dt "$(val dt $C)" -var skin 0.2 -var W "$w" -var yb f \
    -var kn "$(val grain_kn $C)" -var kt "$(val grain_kt $C)" -var gn "$(val grain_gamma_n $C)" \
    -var gt "$(val grain_gamma_t $C)" -var mu "$(val grain_mu $C)" -var ld "" \
    -var wkn "$(val wall_kn $C)" -var wkt "$(val wall_kt $C)" -var wgn "$(val wall_gamma_n $C)" \
    -var wgt "$(val wall_gamma_t $C)" -var wmu "$(val wall_mu $C)" \
    -var sidewall "fix side all wall/gran hooke/history $(val wall_kn $C) $(val wall_kt $C) $(val wall_gamma_n $C) $(val wall_gamma_t $C) $(val wall_mu $C) 1 yplane 0.0 $w" \
    -var gx "$gx" -var gz "$gz" >/dev/null
}
# "Loop time of T on P procs for S steps with N atoms"
lmp_pss() { awk '/^Loop time of/{print $12*$9/$4; exit}' "$1"; }
lmp_cpu() { awk '/% CPU use/{sub("%","",$1); print $1/100; exit}' "$1"; }
lmp_pair_s() { awk '/^Pair +\|/{print $5; exit}' "$1"; } # avg over ranks
chute_run() { # out [args...]  (chute_bench run, timed by /usr/bin/time)
  local out=$1; shift
  $NICE $PINCMD /usr/bin/time -v -o "$out.time" "$BENCH" run "$@" >"$out"
}

# --- header: machine, date, command, commit ---
LOAD0=$(cut -d' ' -f1-3 /proc/loadavg)
say "# chute vs LAMMPS ($STAMP)"
say ""
say "- date: $(date -u +%FT%TZ); machine: $(uname -n), $(nproc --all) cores, $(lscpu | awk -F: '/Model name/{gsub(/^ +/,"",$2);print $2; exit}'), $(uname -sr); load average at start: $LOAD0"
say "- commit: $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo unknown) ($(git -C "$ROOT" describe --always --dirty 2>/dev/null || echo unknown)); chute: $("$CHUTE" --version 2>/dev/null | head -1); $(g++ --version | head -1)"
say "- LAMMPS: $(lmp -h 2>/dev/null | awk 'NF{print; exit}' | sed 's/^ *//'), Debian $(dpkg-query -W -f='${Version}' lammps 2>/dev/null || echo '?'); $(mpirun --version 2>/dev/null | head -1)"
say "- command: \`SMOKE=$SMOKE L=$L W=$W H=$H THETA=$THETA STEPS=$STEPS REPS=$REPS THREADS=\"$THREADS\" PHYS_STEPS=$PHYS_STEPS ENS=$ENS PERTURB=$PERTURB SCALE=\"$SCALE\" SCALE_STEPS=$SCALE_STEPS SCALE_ROUNDS=$SCALE_ROUNDS DIAG_DURATION=$DIAG_DURATION bench/lammps_compare.sh\`"
say "- scene: L = $L, W = $W, H = $H (N = $N), theta = $THETA deg, default coefficients, contact.limit_damping = false (both codes), dt = $(val dt $C); packing settled in chute (theta = 0, e = 0.5, $(val settle_steps "$DATA.txt") steps, KE/N = $(val KE_per_grain "$DATA.txt"), settled: $(val settled "$DATA.txt"), $(val contacts_per_grain "$DATA.txt") contacts per grain), written as a LAMMPS data file that both codes read"
say "- constants given to LAMMPS (chute's derived ones): grain kn $(val grain_kn $C), gamma_n $(val grain_gamma_n $C), kt $(val grain_kt $C), gamma_t $(val grain_gamma_t $C), mu $(val grain_mu $C); wall kn $(val wall_kn $C), gamma_n $(val wall_gamma_n $C), kt $(val wall_kt $C), gamma_t $(val wall_gamma_t $C), mu $(val wall_mu $C)"
if awk -v l="${LOAD0%% *}" 'BEGIN{exit !(l > 0.5)}'; then
  say "- **WARNING: the machine was not idle (load $LOAD0): timings are contended; see the CPU-use columns.**"
fi

# --- 1. throughput, serial and parallel, interleaved so slow phases hit both codes alike ---
declare -A PS CPU RSS
for rep in $(seq "$REPS"); do
  for t in $THREADS; do
    if [ "$t" = 1 ]; then pin_to $((rep - 1)); else PINCMD=""; fi
    lammps_run "$t" "$WORK/lmp_${t}_$rep.txt" "$DATA" "$STEPS" "$STEPS" 1 "$W"
    PS[lmp_$t]+=" $(lmp_pss "$WORK/lmp_${t}_$rep.txt")"
    CPU[lmp_$t]+=" $(lmp_cpu "$WORK/lmp_${t}_$rep.txt")"
    chute_run "$WORK/chute_${t}_$rep.txt" "$DATA" "$STEPS" "${SCENE[@]}" run.threads=$t
    PS[chute_$t]+=" $(val particle_steps_per_s "$WORK/chute_${t}_$rep.txt")"
    CPU[chute_$t]+=" $(val cpu_use "$WORK/chute_${t}_$rep.txt")"
    PS[ratio_$t]+=" $(calc "$(val particle_steps_per_s "$WORK/chute_${t}_$rep.txt") / $(lmp_pss "$WORK/lmp_${t}_$rep.txt")")"
  done
done
PINCMD=""
say ""
say "## 1. Throughput (N = $N, $STEPS steps from the settled packing; median of $REPS interleaved runs)"
say ""
say "Serial pairs: $([ -n "$(pin_to 0; echo "$PINCMD")" ] && echo "chute and LAMMPS of one repetition pinned to the same CPU (taskset), the CPU alternating between repetitions" || echo "not pinned")."
say ""
say "| threads / ranks | chute particle-steps/s | LAMMPS particle-steps/s | chute / LAMMPS (per-run pairs) | CPU use chute, LAMMPS | peak RSS chute | peak RSS LAMMPS |"
say "|---|---|---|---|---|---|---|"
for t in $THREADS; do
  rc=$(rss_kb "$WORK/chute_${t}_1.txt.time"); rl=$(rss_kb "$WORK/lmp_${t}_1.txt.time")
  ratios=$(for r in ${PS[ratio_$t]}; do fmt "$r"; done | paste -sd, -)
  say "| $t | $(med ${PS[chute_$t]}) | $(med ${PS[lmp_$t]}) | **$(med ${PS[ratio_$t]})** ($ratios) | $(med ${CPU[chute_$t]}), $(med ${CPU[lmp_$t]}) | $((rc / 1024)) MiB ($((rc * 1024 / N)) B/grain) | $((rl / 1024)) MiB ($((rl * 1024 / N)) B/grain)$([ "$t" -gt 1 ] && echo ', largest rank') |"
done
set -- $THREADS
if [ $# -ge 2 ]; then
  say ""
  say "Speed-up $1 -> $2: chute $(medratio "${PS[chute_$2]}" "${PS[chute_$1]}"), LAMMPS $(medratio "${PS[lmp_$2]}" "${PS[lmp_$1]}") (targets: chute >= 3x LAMMPS serial; >= 1.8x from 1 to 2 threads)."
fi

# --- 2. physics check ---
chute_run "$WORK/phys_chute.txt" "$DATA" "$PHYS_STEPS" --every "$PHYS_EVERY" "${SCENE[@]}" run.threads=1
for k in $(seq "$ENS"); do
  chute_run "$WORK/phys_ens_$k.txt" "$DATA" "$PHYS_STEPS" --every "$PHYS_EVERY" --perturb "$PERTURB" \
    --seed "$k" "${SCENE[@]}" run.threads=1
done
lammps_run 1 "$WORK/phys_lmp.txt" "$DATA" "$PHYS_STEPS" "$PHYS_EVERY" 1 "$W"
say ""
say "## 2. Physics check (same packing, same steps; chute 1 thread vs LAMMPS 1 rank)"
say ""
say "sigma: standard deviation over the chute run and $ENS runs whose initial velocities got Gaussian noise of rms $PERTURB sqrt(gD) per component (how much one trajectory's value depends on the microstate at that time). Verdict at the last step: |chute - LAMMPS| <= 3 sigma (within noise), else the relative difference."
say ""
$PY - "$WORK" "$ENS" "$PHYS_EVERY" <<'PYEOF' | tee -a "$MD"
import sys, statistics as st
work, ens, every = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
def chute(path):
    return {int(l.split()[1]): [float(x) for x in l.split()[3:6]] for l in open(path) if l.startswith("series ")}
c = chute(f"{work}/phys_chute.txt")
e = [c] + [chute(f"{work}/phys_ens_{k}.txt") for k in range(1, ens + 1)]
lm = {}
for l in open(f"{work}/phys_lmp.txt"):
    f = l.split()
    if len(f) == 6 and f[0].isdigit() and int(f[0]) > 0:
        lm[int(f[0])] = [float(f[3]), float(f[4]) / 2, float(f[5])]  # V_L, pairs, walls
print("| step | V_L chute | V_L LAMMPS | sigma | pair contacts chute | LAMMPS | sigma | wall contacts chute | LAMMPS | sigma |")
print("|---|---|---|---|---|---|---|---|---|---|")
steps = sorted(s for s in c if s in lm)
sig = {}
for s in steps:
    row = [str(s)]
    for q in range(3):
        vals = [m[s][q] for m in e if s in m]
        sig[s, q] = st.stdev(vals) if len(vals) > 1 else float("nan")
        fmt = "%.6g" if q == 0 else "%d"
        row += [fmt % c[s][q], fmt % lm[s][q], "%.3g" % sig[s, q]]
    print("| " + " | ".join(row) + " |")
if steps:
    s = steps[-1]
    out = []
    for q, name in enumerate(["V_L", "pair contacts", "wall contacts"]):
        d = c[s][q] - lm[s][q]
        rel = d / lm[s][q] if lm[s][q] else float("nan")
        ok = abs(d) <= 3 * sig[s, q]
        out.append(f"{name}: {'within noise' if ok else 'DIFFERS'} (chute - LAMMPS = {d:.4g}, {100*rel:+.3g} %, 3 sigma = {3*sig[s, q]:.3g})")
    print()
    print(f"Verdict at step {s}: " + "; ".join(out) + ".")
PYEOF
say ""
say "Last step of the throughput runs (rep 1): $(for t in $THREADS; do printf 'chute %s thr: pairs %s, walls %s, V_L %s; LAMMPS %s ranks: %s. ' "$t" "$(val pair_contacts "$WORK/chute_${t}_1.txt")" "$(val wall_contacts "$WORK/chute_${t}_1.txt")" "$(val V_L "$WORK/chute_${t}_1.txt")" "$t" "$(awk -v s="$STEPS" '$1==s && NF==6{printf "pairs %d, walls %d, V_L %s", $5/2, $6, $4}' "$WORK/lmp_${t}_1.txt")"; done)"

# --- 3. profile ---
if [ "$PROFILE" = 1 ]; then
  pin_to 0
  chute_run "$WORK/profile.txt" "$DATA" "$STEPS" --profile "$PROFILE_REPS" "${SCENE[@]}" run.threads=1
  PINCMD=""
  P=$WORK/profile.txt; LP=$WORK/lmp_1_1.txt
  lpair=$(awk '$1==s && NF==6{print $5/2}' s="$STEPS" "$LP"); lneigh=$(awk '/^Total # of neighbors/{print $NF; exit}' "$LP")
  lps=$(lmp_pair_s "$LP")
  say ""
  say "## 3. Profile (1 thread, the settled packing after $STEPS steps)"
  say ""
  say "chute: the force loop timed alone on the final state ($PROFILE_REPS calls, CPU time), list rebuilds likewise, the rest (integration, rebuild checks) by difference. LAMMPS: its own timing breakdown of the serial run; Pair = gran/hooke/history only (walls, gravity and integration are in Modify)."
  say ""
  say "| code | contacts (pairs + walls) | list entries | force loop ns/contact | ns/list entry | force loop share | rebuild share | rest |"
  say "|---|---|---|---|---|---|---|---|"
  say "| chute | $(val profile_pair_contacts $P) + $(val profile_wall_contacts $P) | $(val profile_list_entries $P) | **$(fmt "$(val ns_per_contact $P)")** | $(fmt "$(val ns_per_list_entry $P)") | $(fmt "$(val share_force_loop $P)") | $(fmt "$(val share_rebuild $P)") ($(val rebuilds $P) rebuilds, $(fmt "$(val ns_per_grain_rebuild $P)") ns/grain each) | $(fmt "$(val share_rest $P)") |"
  say "| LAMMPS (Pair only) | $lpair + - | $lneigh | $(fmt "$(calc "1e9 * $lps / ($STEPS * $lpair)")") per pair contact | $(fmt "$(calc "1e9 * $lps / ($STEPS * $lneigh)")") | Pair $(awk '/^Pair +\|/{print $NF; exit}' "$LP") %, Modify $(awk '/^Modify +\|/{print $NF; exit}' "$LP") %, Neigh $(awk '/^Neigh +\|/{print $NF; exit}' "$LP") %, Comm $(awk '/^Comm +\|/{print $NF; exit}' "$LP") % | | |"
  if [ "$PERF" != 0 ] && command -v perf >/dev/null && perf record -q -o /dev/null -e cpu-clock:u true >/dev/null 2>&1; then
    $NICE perf record -q -e cpu-clock:u -F 999 -o "$WORK/perf.data" -- "$BENCH" run "$DATA" "$STEPS" \
      "${SCENE[@]}" run.threads=1 >/dev/null 2>&1 || true
    say ""
    say "perf (cpu-clock sampling, chute serial run), hottest symbols:"
    say ""
    say '```'
    perf report -i "$WORK/perf.data" --stdio --no-children -F overhead,sym --percent-limit 1 2>/dev/null |
      grep -v '^#' | grep -v '^$' | cut -c1-140 | head -12 | tee -a "$MD"
    say '```'
  else
    say ""
    say "(perf not usable here: set PERF=0 to silence; the manual timers above stand in.)"
  fi
fi

# --- 4. only what a scene calls for ---
if [ "$VARIANTS" = 1 ]; then
  declare -A SP
  VLIST=(full frictionless periodic_y sized_grains whole_list)
  for rep in $(seq "$REPS"); do
    pin_to $((rep - 1))
    for v in "${VLIST[@]}"; do
      extra=()
      [ $v = frictionless ] && extra=(grain.friction=0 wall.friction=0)
      [ $v = periodic_y ] && extra=('geometry.width="periodic"' geometry.y_period=$W)
      [ $v = sized_grains ] && extra=('contact.force_loop="general"') # reads r, m per grain
      [ $v = whole_list ] && extra=(contact.near_skin=0) # scans every Verlet entry, every step
      chute_run "$WORK/var_${v}_$rep.txt" "$DATA" "$STEPS" "${SCENE[@]}" "${extra[@]}" run.threads=1
      SP[$v]+=" $(val particle_steps_per_s "$WORK/var_${v}_$rep.txt")"
    done
  done
  PINCMD=""
  say ""
  say "## 4. Simulate only what a scene calls for (chute, 1 thread, same packing)"
  say ""
  say "Engine (chute_bench, $STEPS steps, median of $REPS):"
  say ""
  say "| variant | force loop | particle-steps/s | vs full | pair, wall contacts at the end |"
  say "|---|---|---|---|---|"
  full=$(med ${SP[full]})
  for v in "${VLIST[@]}"; do
    m=$(med ${SP[$v]})
    say "| $v | $(val force_loop "$WORK/var_${v}_1.txt") | $m | **$(fmt "$(calc "$m / $full")")** | $(val pair_contacts "$WORK/var_${v}_1.txt"), $(val wall_contacts "$WORK/var_${v}_1.txt") |"
  done
  # Diagnostics: whole production runs (chute dem run), averaging over the whole duration.
  DSET=(--set initial.lammps_data="\"$DATA\"" --set run.duration=$DIAG_DURATION
        --set run.average_window=$DIAG_DURATION --set run.threads=1 --set run.checkpoint_interval=0
        --set run.checkpoint_wall_seconds=0)
  for s in "${SCENE[@]}"; do DSET+=(--set "$s"); done
  declare -A DW
  for rep in $(seq "$REPS"); do
    for v in all boundaries none; do
      case $v in all) d='["fields", "profiles", "order", "boundaries"]' ;; boundaries) d='["boundaries"]' ;; none) d='[]' ;; esac
      rm -f "$WORK/diag_$v.h5"
      $NICE "$CHUTE" dem run -o "$WORK/diag_$v.h5" --quiet --overwrite "${DSET[@]}" \
        --set "output.diagnostics=$d" >"$WORK/diag_${v}_$rep.txt"
      DW[$v]+=" $($PY -c 'import h5py,sys; print(h5py.File(sys.argv[1],"r")["provenance"].attrs["wall_seconds"])' "$WORK/diag_$v.h5")"
    done
  done
  nsteps=$(calc "round($DIAG_DURATION / $(val dt $C))")
  say ""
  say "Production runs (\`chute dem run\`, initial.lammps_data = the packing, run.duration = $DIAG_DURATION = $nsteps steps, diagnostics sampled every output.sample_interval = 0.05 over the whole run; stepping-loop wall time from /provenance@wall_seconds, median of $REPS):"
  say ""
  say "| output.diagnostics | wall s | particle-steps/s | vs all four |"
  say "|---|---|---|---|"
  dfull=$(med ${DW[all]})
  for v in all boundaries none; do
    m=$(med ${DW[$v]})
    say "| $v | $m | $(fmt "$(calc "$N * $nsteps / $m")") | **$(fmt "$(calc "$dfull / $m")")** |"
  done
fi

# --- 5. throughput and memory vs N ---
if [ -n "$SCALE" ]; then
  settle "$CELL" 20 "$SCALE_W"
  N0=$(awk '/^[0-9]+ atoms/{print $1; exit}' "$CELL")
  say ""
  say "## 5. Throughput and memory vs N (1 thread / 1 rank, $SCALE_STEPS steps)"
  say ""
  say "How: one 20 x $SCALE_W cell (N0 = $N0, H = $H) settled once, replicated K times along x (L = 20 K; chute_bench --replicate-x K, LAMMPS \`replicate K 1 1\`). The replicas stay identical (periodic in x), so the work per grain is the same by construction and only N changes. chute: median of R in-process repeats from the same start (R x N x steps ~ 1e7); peak RSS of the whole process (/usr/bin/time -v; with R > 1 it holds a second copy of the engine state, so read memory from the R = 1 rows)."
  say ""
  say "Rounds: $SCALE_ROUNDS, each through every N in turn (chute; LAMMPS in the first only), so a slow phase of the VM lands on all N alike: particle-steps/s is the median over rounds, \"vs smallest\" the median over rounds of the ratio to the smallest N in the same round (each round's ratios in brackets), peak RSS from the first round."
  say ""
  say "| target N | K | N | R | chute particle-steps/s | vs smallest | chute peak RSS | B/grain | LAMMPS particle-steps/s | LAMMPS peak RSS | B/grain |"
  say "|---|---|---|---|---|---|---|---|---|---|---|"
  declare -A SPS SRSS SLCOL SK SR
  for s in $SCALE; do
    SK[$s]=$(calc "max(1, round($s / $N0))")
    SR[$s]=$(calc "max(1, min(20, round(1e7 / (${SK[$s]} * $N0 * $SCALE_STEPS))))")
  done
  for round in $(seq "$SCALE_ROUNDS"); do
    for s in $SCALE; do
      K=${SK[$s]}; n=$((K * N0)); R=${SR[$s]}
      o=$WORK/scale_${s}_$round.txt
      pin_to 0 # one CPU for the whole sweep: its ratios compare sequential runs
      chute_run "$o" "$CELL" "$SCALE_STEPS" --replicate-x "$K" --repeat "$R" "${SCENE[@]}" \
        geometry.length=$((20 * K)) geometry.width=$SCALE_W run.threads=1
      PINCMD=""
      SPS[$s]+=" $(val particle_steps_per_s "$o")"
      if [ "$round" = 1 ]; then
        SRSS[$s]=$(rss_kb "$o.time")
        SLCOL[$s]="- | - | -"
        if [ "$SCALE_LAMMPS" = 1 ]; then
          lammps_run 1 "$WORK/scale_lmp_$s.txt" "$CELL" "$SCALE_STEPS" "$SCALE_STEPS" "$K" "$SCALE_W"
          lr=$(rss_kb "$WORK/scale_lmp_$s.txt.time")
          SLCOL[$s]="$(fmt "$(lmp_pss "$WORK/scale_lmp_$s.txt")") | $((lr / 1024)) MiB | $((lr * 1024 / n))"
        fi
      fi
    done
  done
  first_s=${SCALE%% *}
  first=$(med ${SPS[$first_s]})
  prev_n=""; prev_r=""; sizes=""
  for s in $SCALE; do
    K=${SK[$s]}; n=$((K * N0)); R=${SR[$s]}
    ps=$(med ${SPS[$s]}); r=${SRSS[$s]}
    last=$ps; sizes="$sizes $n"
    # shellcheck disable=SC2086 # the rates are words
    rel=$($PY -c 'import sys,statistics as st; a=list(map(float,sys.argv[1].split())); b=list(map(float,sys.argv[2].split())); q=[x/y for x,y in zip(a,b)]; print("%.3g [%s]" % (st.median(q), " ".join("%.3g" % x for x in q)))' "${SPS[$s]}" "${SPS[$first_s]}")
    say "| $s | $K | $n | $R | $(fmt "$ps") | $rel | $((r / 1024)) MiB | $((r * 1024 / n)) | ${SLCOL[$s]} |"
    [ -n "$prev_n" ] && marg="$(calc "round(1024 * ($r - $prev_r) / ($n - $prev_n))")"
    prev_n=$n; prev_r=$r
  done
  [ -n "${marg:-}" ] && { say ""; say "Marginal memory between the two largest N (chute): $marg B per grain (target: <= 500 B/grain at 1e6; LAMMPS ~1.1 kB quoted in the issue)."; }
  # These short runs from rest never rebuild the Verlet list, and a rebuild holds the old list
  # and the new one at once: the peak of a flowing run. So the largest N again, rebuilt every
  # 50 steps (same physics; the list is only rebuilt more often).
  o=$WORK/scale_rebuild.txt
  pin_to 0
  chute_run "$o" "$CELL" 120 --replicate-x "$K" --rebuild-every 50 "${SCENE[@]}" \
    geometry.length=$((20 * K)) geometry.width=$SCALE_W run.threads=1
  PINCMD=""
  r=$(rss_kb "$o.time")
  say ""
  say "With list rebuilds (N = $n, 120 steps, the Verlet list rebuilt every 50: \`--rebuild-every 50\`): chute peak RSS $((r / 1024)) MiB, **$((r * 1024 / n)) B/grain**: the figure to hold against the target, since a flowing run rebuilds."
  # The floor under a flat curve: the same arrays streamed with next to no arithmetic.
  MS=$WORK/chute_memory_stream
  $NICE g++ -std=c++17 -O3 -DNDEBUG "$ROOT/bench/memory_stream.cpp" -o "$MS"
  say ""
  say "What streaming the state costs (bench/memory_stream.cpp, 1 CPU, best of 5): a model step that touches the arrays a serial step touches, in the engine's layout and order, with next to no arithmetic. chute's step: $(calc "'%.1f' % (1e9 / $first)") ns per grain-step at the smallest N, $(calc "'%.1f' % (1e9 / $last)") at the largest ($(calc "'%+.1f' % (1e9 / $last - 1e9 / $first)")); compare the model's rise between the same N:"
  say ""
  pin_to 0
  # shellcheck disable=SC2086 # the sizes are words
  $PINCMD "$MS" $sizes | tee -a "$MD"
  PINCMD=""
fi
say ""
say "Load average at the end: $(cut -d' ' -f1-3 /proc/loadavg). Raw outputs: $WORK. This table: $MD"
