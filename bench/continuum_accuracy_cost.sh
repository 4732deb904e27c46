#!/usr/bin/env bash
# Accuracy vs cost of the reduced model (issue 7): CVODE tolerance and transverse resolution
# against error and CPU time, and the speed of one lumped prediction, a 9 x 36 (H, theta) grid
# and one transverse prediction. Prints markdown tables (docs/performance.md, "Continuum models").
#
# usage: bench/continuum_accuracy_cost.sh [path/to/chute] [--calib FILE|paper]
# Build first: cmake --build build -j2 --target chute
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
chute="${1:-$here/build/chute}"
shift || true
calib="paper"
if [[ "${1:-}" == "--calib" ]]; then calib="$2"; fi
[[ -x "$chute" ]] || { echo "no chute binary at $chute (build it, or pass its path)" >&2; exit 2; }
echo "# $(date -u +%Y-%m-%dT%H:%M:%SZ) $(uname -n) $(nproc) cores; $("$chute" --version)"
"$chute" predict --bench --calib "$calib"
echo
echo "## End-to-end wall time of the CLI (process start included)"
t0=$(date +%s.%N)
"$chute" predict --calib "$calib" --holdup 6 --angle-deg 25 --json > /dev/null
t1=$(date +%s.%N)
"$chute" predict --calib "$calib" --holdup-grid 4:12:9 --angle-grid-deg 15:50:36 --json > /dev/null
t2=$(date +%s.%N)
"$chute" predict --calib "$calib" --holdup 6 --angle-deg 25 --model transverse --json > /dev/null
t3=$(date +%s.%N)
printf '| one lumped | %.3f s |\n| 9 x 36 grid | %.3f s |\n| one transverse | %.3f s |\n' \
  "$(echo "$t1 - $t0" | bc)" "$(echo "$t2 - $t1" | bc)" "$(echo "$t3 - $t2" | bc)"
