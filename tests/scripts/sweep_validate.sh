#!/usr/bin/env bash
# `chute sweep` refuses a bad grid with exit 2 before it writes or runs anything; help and
# --dry-run work and write nothing.
set -u
chute=$(realpath "$1")
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
check() { # check NAME EXPECTED_RC CMD... ; stdout+stderr in $out
  local name=$1 want=$2; shift 2
  out=$("$@" 2>&1); local rc=$?
  if [[ $rc -ne $want ]]; then echo "FAIL $name: exit $rc, wanted $want: $out"; fail=1; else echo "ok   $name"; fi
}
contains() { if [[ "$out" != *"$1"* ]]; then echo "FAIL: output lacks '$1': $out"; fail=1; fi; }
nothing_written() {
  if [[ -e "$1" ]]; then echo "FAIL: $1 was created by a refused grid"; fail=1; fi
}

base='[base.geometry]
length = 6.0
width = 6.0
holdup = 2.0
[base.run]
duration = 0.2
threads = 1
'
printf '%s[vary]\n"geometry.holdup" = [2, 3]\n"geometry.angle_deg" = [20, 95]\n' "$base" > bad.toml
check "bad value" 2 "$chute" sweep run bad.toml
contains "geometry.angle_deg = 95"; contains "(-90, 90)"; contains "r0001_holdup-2_angle_deg-95"
contains "geometry.holdup = 2"; contains "nothing was run"
nothing_written bad.sweep
check "bad value, shorthand" 2 "$chute" sweep bad.toml --out elsewhere
nothing_written elsewhere

printf '%s[vary]\n"geometry.height" = [1, 2]\n' "$base" > key.toml
check "unknown key" 2 "$chute" sweep run key.toml
contains "'geometry.height' is not a scene key"; nothing_written key.sweep
printf 'workers = 2\n%s[vary]\n"geometry.holdup" = [2]\n' "$base" > top.toml
check "unknown grid key" 2 "$chute" sweep run top.toml
contains "unknown grid key 'workers'"; nothing_written top.sweep
printf '%s[vary]\n"geometry.holdup" = []\n' "$base" > empty.toml
check "empty list" 2 "$chute" sweep run empty.toml
contains "empty list"; nothing_written empty.sweep
printf '%s[vary]\n"geometry.holdup" = [2, 2.0]\n' "$base" > dup.toml
check "duplicate value" 2 "$chute" sweep run dup.toml
contains "twice"; nothing_written dup.sweep
check "missing grid" 2 "$chute" sweep run /nonexistent/grid.toml
contains "cannot open grid file"
check "bad workers" 2 "$chute" sweep run dup.toml --workers 0

printf '%s[vary]\n"geometry.holdup" = [2, 3]\n' "$base" > good.toml
check "dry run" 0 "$chute" sweep run good.toml --dry-run
contains "r0000_holdup-2"; contains "r0001_holdup-3"; contains "2 to start"
nothing_written good.sweep
check "dry run, shorthand" 0 "$chute" sweep good.toml --dry-run
nothing_written good.sweep

check "--only, unknown id" 2 "$chute" sweep run good.toml --only r0001,r0007
contains "--only: no run 'r0007'"; contains "r0000_holdup-2 ... r0001_holdup-3"
nothing_written good.sweep
check "--only, twice" 2 "$chute" sweep run good.toml --only r0001,r0001_holdup-3
contains "listed twice"; nothing_written good.sweep
# --only runs the listed runs, in the listed order, and leaves the others pending.
printf '%s[vary]\n"geometry.holdup" = [2, 2.5, 3]\n' "$base" > three.toml
check "--only dry run" 0 "$chute" sweep run three.toml --only r0002,r0000 --dry-run
contains "2 to start"; contains "1 left for later (not in --only)"; contains "not in --only"
check "--only run" 0 "$chute" sweep run three.toml --only r0002,r0000 --workers 1
order=$(grep -o 'start  r000[0-2]' <<< "$out" | tr '\n' ' ')
[[ $order == "start  r0002 start  r0000 " ]] || { echo "FAIL: --only order: $order"; fail=1; }
[[ -f three.sweep/runs/r0002_holdup-3.h5 && -f three.sweep/runs/r0000_holdup-2.h5 ]] ||
  { echo "FAIL: --only did not run r0002 and r0000"; fail=1; }
[[ ! -e three.sweep/runs/r0001_holdup-2.5.h5 ]] || { echo "FAIL: --only ran r0001"; fail=1; }
check "--only, later the rest" 0 "$chute" sweep status three.sweep
contains "2 done"; contains "1 pending"

check "help" 0 "$chute" sweep --help
contains "run"; contains "status"; contains "index"
check "run help" 0 "$chute" sweep run --help
contains "--workers"; contains "--retry-failed"
check "status help" 0 "$chute" sweep status --help
check "index help" 0 "$chute" sweep index --help
check "no subcommand" 2 "$chute" sweep
check "status of a non-sweep" 2 "$chute" sweep status "$tmp"
contains "not a sweep directory"
exit $fail
