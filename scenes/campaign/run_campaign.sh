#!/usr/bin/env bash
# The steady-state campaign (issue 22) over (H, theta) at W = 68, from an installed chute, with
# its sweep directories outside the work tree. Safe to rerun: finished runs are skipped,
# interrupted ones resumed from their checkpoints.
#
#   scenes/campaign/run_campaign.sh install      build -DCHUTE_NATIVE=ON from this work tree and
#                                                 install it to STATE/install/<version>, the
#                                                 binary the next start uses (running sweeps keep
#                                                 theirs)
#   scenes/campaign/run_campaign.sh run          run (or resume) the stages below, under nice
#   scenes/campaign/run_campaign.sh stop         SIGTERM the campaign: every run checkpoints
#   scenes/campaign/run_campaign.sh status       chute sweep status of every grid
#   scenes/campaign/run_campaign.sh export       export each finished run into data/dem/campaign
#                                                 (chute dem export), index them and write the
#                                                 checks' tables (checks.py -> checks.md) and
#                                                 the calibration report (report.py ->
#                                                 data/dem/calibration/report.md)
#   scenes/campaign/run_campaign.sh publish      export, then the indexes, the paper's figures
#                                                 and the validation from the committed files
#   scenes/campaign/run_campaign.sh paused CMD.. run CMD (a benchmark) with the campaign
#                                                 stopped, then resume it; callers are
#                                                 serialised by a lock in STATE
# SIGTERM to `run` checkpoints every running run and stops (rerun to resume).
#
# Stages, in the order issue 22 asks for. A stage is lanes side by side (" | "), a lane a list
# of grids run one after another (","), each grid as a sweep with one-thread workers (":N"
# workers; 2 cores in all). A grid whose initial.run_file sources are not steady yet is passed
# over (the next start takes it).
#   1. H6, the paper's main holdup
#   2. from H6's steady states: what accuracy costs at 27 deg, then H12 at 20, 30, 40 deg (the
#      cost grid is short, so its core goes on to the holdup spread alpha needs) | the
#      softening checks at 20 and 40 deg, the continuations to 27 and 40 deg
#   3. H4 | H6 at 50 deg and at 15 and 13 (the onset), then the rest of H12
#   4. H6_seeds (two more seeds at 20, 27, 40 deg)
#   5. H8 | H10
# Environment: CHUTE_CAMPAIGN_STATE (default /var/lib/chute/campaign), NICE (default 10).
set -euo pipefail
here=${CHUTE_CAMPAIGN_GRIDS:-$(cd "$(dirname "$(readlink -f "$0")")" && pwd)}
repo=$(cd "$here/../.." && pwd)
state=${CHUTE_CAMPAIGN_STATE:-/var/lib/chute/campaign}
# bash reads a script as it runs it: `run` goes on from a copy, so this file may be edited (or
# the work tree laid anew) while a campaign runs.
if [[ ${1:-} == run && -z ${CHUTE_CAMPAIGN_GRIDS:-} ]]; then
  mkdir -p "$state"
  cp "$here/run_campaign.sh" "$state/run_campaign.running.sh"
  CHUTE_CAMPAIGN_GRIDS=$here exec bash "$state/run_campaign.running.sh" run
fi
nice_level=${NICE:-10}
chute="$state/current/bin/chute"
# GRID=ID+ID+...:N runs only those runs of GRID, in that order (sweep run --only). H6 runs
# 27 and 40 deg (the paper's figures) and the points not yet in data/ first; its 20 and 25 deg
# runs are the sources of stage 2; 50 deg (the slowest point: k_n climbs to 2e5) waits for
# stage 3, so it does not hold stage 2 back; the rest of H6 (already in data/ from a machine
# whose state was lost) comes last, as repeats.
stages=("H6=r0007+r0008+r0009+r0010+r0011+r0000+r0002:2"
        "H6_cost_theta27:1,H12=r0000+r0001+r0002:1 | H6_soft_theta20:1,H6_soft_theta40:1,H6_cont_theta27:1,H6_cont_theta40:1"
        "H4:1 | H6=r0012+r0013+r0014:1,H12:1"
        "H6_seeds:2"
        "H8:1 | H10:1"
        "H6:2")

need_binary() {
  [[ -x $chute ]] || { echo "run_campaign: no installed chute at $chute; run '$0 install' first" >&2; exit 2; }
}

cmd_install() {
  local version build prefix
  version=$(git -C "$repo" describe --always --dirty 2>/dev/null || echo unknown)
  build="$state/build-native"
  prefix="$state/install/$version"
  mkdir -p "$state"
  cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCHUTE_NATIVE=ON -DCHUTE_BUILD_TESTS=OFF >/dev/null
  cmake --build "$build" -j"$(nproc)" --target chute
  cmake --install "$build" --prefix "$prefix" >/dev/null
  ln -sfn "$prefix" "$state/current.new" && mv -T "$state/current.new" "$state/current"
  echo "run_campaign: installed $prefix/bin/chute ($("$prefix/bin/chute" --version 2>/dev/null | head -1))"
}

pids=()
stop() {
  echo "run_campaign: stopping (the runs checkpoint; rerun to resume)" >&2
  # The sweeps of this campaign, wherever their lane is: each checkpoints its runs and exits.
  pkill -TERM -f "sweep run .* --out $state/" 2>/dev/null || true
  wait
  exit 143
}

# True when every initial.run_file the grid names (relative to the grid) is a steady run.
sources_ready() {
  local grid=$1 f
  for f in $(grep -o 'state/[^"]*\.h5' "$here/$grid.toml" | sort -u); do
    [[ -f $here/$f ]] || return 1
    "$chute" dem info "$here/$f" --json 2>/dev/null | grep -q '"state": "steady"' || return 1
  done
}

# One lane: its grids one after another. Exit status 143 when stopped.
run_lane() {
  local item grid workers rc only
  for item in ${1//,/ }; do
    grid=${item%%:*}; workers=${item##*:}
    only=()
    if [[ $grid == *=* ]]; then only=(--only "${grid#*=}"); only[1]=${only[1]//+/,}; grid=${grid%%=*}; fi
    if ! sources_ready "$grid"; then
      echo "run_campaign: $(date -u +%FT%TZ) $grid: its sources are not steady yet, passed over"
      continue
    fi
    echo "run_campaign: $(date -u +%FT%TZ) $grid with $workers worker(s)"
    rc=0
    OMP_NUM_THREADS=1 nice -n "$nice_level" "$chute" sweep run "$here/$grid.toml" \
      --out "$state/$grid.sweep" --workers "$workers" --threads 1 --force "${only[@]}" \
      >> "$state/$grid.log" 2>&1 || rc=$?
    # 1: some run failed (kept in the sweep, listed in its log); go on with the campaign.
    # 2: the grid was refused, or another sweep holds its directory: stop, say where to look.
    if (( rc == 2 )); then
      echo "run_campaign: $grid refused (exit 2; see $state/$grid.log): the campaign stops" >&2
      return 2
    fi
    if (( rc >= 128 )); then return "$rc"; fi
  done
}

cmd_run() {
  need_binary
  ln -sfn "$state" "$here/state"
  trap stop TERM INT
  local stage lane rc stop_rc=
  if pgrep -f "sweep run .* --out $state/" > /dev/null; then
    echo "run_campaign: a sweep of $state is still running (stop it first: $0 stop)" >&2
    exit 2
  fi
  for stage in "${stages[@]}"; do
    echo "run_campaign: $(date -u +%FT%TZ) stage [$stage]"
    pids=()
    IFS='|' read -ra lanes <<< "$stage"
    for lane in "${lanes[@]}"; do
      run_lane "$(echo $lane)" &
      pids+=($!)
    done
    for p in "${pids[@]}"; do
      rc=0; wait "$p" || rc=$?
      if (( rc == 2 || rc >= 128 )); then stop_rc=$rc; fi
    done
    if [[ -n ${stop_rc:-} ]]; then
      pkill -TERM -f "sweep run .* --out $state/" 2>/dev/null || true
      wait
      exit "$stop_rc"
    fi
  done
  echo "run_campaign: $(date -u +%FT%TZ) every stage done"
}

cmd_status() {
  need_binary
  local g
  for g in H6 H6_cost_theta27 H6_soft_theta20 H6_soft_theta40 H6_cont_theta27 H6_cont_theta40 \
           H4 H12 H6_seeds H8 H10; do
    [[ -d $state/$g.sweep ]] && "$chute" sweep status "$state/$g.sweep"
  done
}

# Exported name, from the run's own scene: H<holdup>_theta<angle>[_seed<seed>].h5 for the map's
# grids (H<n>, H6_seeds), <grid>_<run id>.h5 for the others (cost, softening, continuation). A
# run of another start than the file already there (a repeat) gets _repeat<k>.
# The fields the project reads, and the stress tensor (its six components) for the local
# rheology and the side-wall pressure (issue 23).
export_fields=phi,phi_smoothed,vx,vy,vz,T,vorticity,streamfunction
export_fields+=,stress_xx,stress_yy,stress_zz,stress_xy,stress_xz,stress_yz
cmd_export() {
  need_binary
  local out="$repo/data/dem/campaign" f name
  mkdir -p "$out"
  for f in "$state"/*.sweep/runs/r*.h5; do
    [[ $f == *.seg*.h5 ]] && continue
    name=$(/usr/bin/python3 - "$f" "$out" <<'PY'
import os, re, sys, h5py
def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)
src, out = sys.argv[1], sys.argv[2]
f = h5py.File(src, "r")
grid = os.path.basename(os.path.dirname(os.path.dirname(src)))[: -len(".sweep")]
map_grid = re.fullmatch(r"H\d+|H\d+_seeds", grid)
# A map run that trips goes on stiffer (its final file is exported); a check grid has no
# ladder, so its trip is the result and is exported as such.
state = text(f["summary"].attrs["state"])
if state not in ("steady", "finished") and (map_grid or state != "tripped"):
    sys.exit(0)
sc = f["scene"].attrs
seed = int(sc["seed"])
if map_grid:
    name = "H%g_theta%g%s" % (sc["holdup"], sc["angle_deg"], "" if seed == 1 else "_seed%d" % seed)
else:
    name = "%s_%s" % (grid, os.path.basename(src).split("_")[0])
start = text(f["provenance"].attrs["start_time"])
base, k = name, 0
while os.path.exists(os.path.join(out, name + ".h5")):
    with h5py.File(os.path.join(out, name + ".h5"), "r") as g:
        if text(g["provenance"].attrs["start_time"]) == start:
            break
    k += 1
    name = "%s_repeat%d" % (base, k)
print(name, "fields" if "fields" in f else "none")
PY
)
    [[ -n $name ]] || continue
    read -r name has_fields <<<"$name"
    if [[ ! -f $out/$name.h5 || $f -nt $out/$name.h5 ]]; then
      if [[ $has_fields == fields ]]; then
        "$chute" dem export "$f" -o "$out/$name.h5" --overwrite --float32-fields \
          --fields "$export_fields" >/dev/null
      else   # a tripped check run: its series and summary, no fields
        "$chute" dem export "$f" -o "$out/$name.h5" --overwrite >/dev/null
      fi
      echo "run_campaign: exported $f -> data/dem/campaign/$name.h5"
    fi
  done
  "$chute" sweep index "$out" -o "$out" --markdown "$out/runs.md"
  /usr/bin/python3 "$here/checks.py" "$out"
  (cd "$repo" && /usr/bin/python3 "$here/report.py" "$chute")
}

# Everything downstream of the exports, from the committed files only: the dataset's indexes,
# the paper's figures (data/dem/figures, the six paper notebooks at H = 6), the out-of-sample
# validation (docs/validation, both wall-load routes, and its figures). The tables of the
# READMEs that say what the figures show stay written by hand.
cmd_publish() {
  cmd_export
  local b="$repo/build/chute" nb
  [[ -x $b ]] || { echo "run_campaign: publish needs the work tree's build ($b): bash .ci/setup" >&2; exit 2; }
  cd "$repo"
  "$b" sweep index data/dem -o data/dem > /dev/null
  shopt -s nullglob
  local h4=(data/dem/H4_theta*.h5) map=(data/dem/H4_theta*.h5 data/dem/campaign/H*_theta*.h5)
  "$b" sweep index "${h4[@]}" data/dem/campaign -o data/dem/figures > /dev/null
  for nb in notebooks/paper_*.ipynb; do
    CHUTE_INDEX=$repo/data/dem/figures/index.csv CHUTE_FIGURES=$repo/data/dem/figures CHUTE_HOLDUP=6 \
    CHUTE_REQUIRE_DATA=1 MPLBACKEND=Agg PYTHONDONTWRITEBYTECODE=1 \
      /usr/bin/python3 -m nbconvert --to notebook --execute --output-dir /tmp "$nb" > /dev/null 2>&1 ||
      { echo "run_campaign: $nb failed" >&2; exit 1; }
  done
  for route in direct moment; do
    "$b" validate "${map[@]}" --train-holdups 4 -o "docs/validation/$route" --wall-load "$route" \
      > /dev/null || true # exit 1: a held-out run misses a target (a result, in validate.md)
  done
  VALIDATE_JSON=$repo/docs/validation/direct/validate.json,$repo/docs/validation/moment/validate.json \
  OUT_DIR=$repo/docs/validation/figures CHUTE_REQUIRE_DATA=1 MPLBACKEND=Agg \
    /usr/bin/python3 -m nbconvert --to markdown --execute --output-dir /tmp --output validation \
    notebooks/validation.ipynb > /dev/null 2>&1 || { echo "run_campaign: validation.ipynb failed" >&2; exit 1; }
  /usr/bin/python3 docs/validation/paper_closures.py "$b" > /dev/null
  echo "run_campaign: published; the summary table of docs/validation.md is in /tmp/validation.md"
}

# A benchmark needs the cores: stop the campaign (its runs checkpoint), run the command, start
# the campaign again (detached, from a process that never held the lock), then release it.
cmd_paused() {
  (( $# )) || { echo "usage: $0 paused CMD [ARGS...]" >&2; exit 2; }
  mkdir -p "$state"
  exec 9>"$state/pause.lock"
  flock 9
  "$0" stop >/dev/null 2>&1
  local i rc
  for i in $(seq 1 120); do
    pgrep -f "$state/.*bin/chute" >/dev/null || break
    sleep 1
  done
  echo "run_campaign: stopped at $(date -u +%FT%TZ) for: $*" >&2
  "$@" 9>&-; rc=$?
  env -C "$state" bash -c 'exec 9>&-; setsid nohup "$0" run >> campaign.log 2>&1 < /dev/null &' \
    "$here/run_campaign.sh" 9>&-
  echo "run_campaign: resumed at $(date -u +%FT%TZ)" >&2
  flock -u 9; exec 9>&-
  return "$rc"
}

case "${1:-}" in
  paused) shift; cmd_paused "$@" ;;
  stop) pkill -TERM -f "run_campaign.running.sh run" || true
        pkill -TERM -f "sweep run .* --out $state/" || true ;;
  install) cmd_install ;;
  run) cmd_run ;;
  status) cmd_status ;;
  export) cmd_export ;;
  publish) cmd_publish ;;
  *) echo "usage: $0 install|run|stop|status|export|publish|paused CMD..." >&2; exit 2 ;;
esac
