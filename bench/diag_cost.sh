#!/bin/sh
# Rows of the diagnostics' cost: each diagnostic alone against none, on the flowing state of a
# run file's checkpoint, at 1 and 2 threads (bench/diag_cost.cpp says how it is timed).
#   bench/diag_cost.sh RUN.h5 [BUILD_DIR] [extra chute_diag_cost options...]
# Prints the load average next to the table: on a shared machine the ratios, taken within one
# process from interleaved runs, are what holds; the absolute times are the load's.
set -e
run=${1:?usage: bench/diag_cost.sh RUN.h5 [BUILD_DIR] [options]}
build=${2:-build}
[ $# -ge 2 ] && shift 2 || shift 1
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
for t in 1 2; do
  "$build/bench/chute_diag_cost" "$run" --threads "$t" "$@"
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
