#!/usr/bin/env bash
# CLI contract of `chute dem`: exit codes (0 ok, 2 bad input), messages, JSON keys.
set -u
chute=$1
fail=0
check() { # check NAME EXPECTED_RC CMD... ; stderr+stdout in $out
  local name=$1 want=$2; shift 2
  out=$("$@" 2>&1); local rc=$?
  if [[ $rc -ne $want ]]; then echo "FAIL $name: exit $rc, wanted $want: $out"; fail=1; else echo "ok   $name"; fi
}
contains() { if [[ "$out" != *"$1"* ]]; then echo "FAIL: output lacks '$1': $out"; fail=1; fi; }

check "help" 0 "$chute" --help
check "dem help" 0 "$chute" dem --help
check "dem run help" 0 "$chute" dem run --help
check "collide help" 0 "$chute" dem collide --help
check "no subcommand" 2 "$chute"
check "bad option" 2 "$chute" dem run --no-such-option
check "collide json" 0 "$chute" dem collide --pair grain-wall --speed 2 --angle-deg 30 --json
contains '"restitution"'; contains '"tangential_restitution"'; contains '"walton_tangential_restitution"'
/usr/bin/python3 -c "import json,sys; d=json.loads(sys.argv[1]); assert abs(d['restitution']-0.8)<0.004, d" "$out" || fail=1
check "collide text" 0 "$chute" dem collide
contains "Walton"
check "restitution out of range" 2 "$chute" dem run --set grain.restitution=1.5
contains "grain.restitution = 1.5"; contains "(0, 1]"
check "unknown key" 2 "$chute" dem run --set grain.colour=3
contains "unknown key 'grain.colour'"
check "missing scene" 2 "$chute" dem run /nonexistent/scene.toml
contains "cannot open scene file"
check "angle range" 2 "$chute" dem collide --angle-deg 95
check "keys" 0 "$chute" dem keys
contains "geometry.angle_deg"

# A damaged shape never becomes an allocation: a field and a string attribute declared far
# larger than the file are refused by export with the file and the object named.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
src=$(dirname "$(readlink -f "$0")")/../../data/dem/campaign/H6_theta22.h5
cp "$src" "$tmp/huge.h5" || { echo "FAIL: no committed run file $src"; fail=1; }
/usr/bin/python3 - "$tmp/huge.h5" <<'PY' || fail=1
import sys, h5py
with h5py.File(sys.argv[1], "r+") as f:
    f["fields"].create_dataset("huge", shape=(100000, 1000000), dtype="f8", chunks=(1, 1000))
PY
check "export of a damaged shape" 2 "$chute" dem export "$tmp/huge.h5" -o "$tmp/out.h5" --all-fields
contains "huge.h5': dataset 'huge' would take 800000000000 bytes"
[[ ! -e $tmp/out.h5 ]] || { echo "FAIL: a refused export left $tmp/out.h5"; fail=1; }
exit $fail
