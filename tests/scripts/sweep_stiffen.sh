#!/usr/bin/env bash
# A [stiffen] ladder: a run that trips the overlap guard goes on from its tripped state at the
# next k_n (twice here: 2e5 -> 8e5 -> 3.2e6, overlaps ~ k_n^-1/2), its tripped files kept as
# segments; a sweep killed after a segment was made, before the next run file, goes on from it.
set -u
chute=$(realpath "$1")
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
bad() { echo "FAIL: $*"; fail=1; }
cat > grid.toml <<'TOML'
[base.geometry]
length = 6.0
width = 6.0
holdup = 1.0
[base.contact]
stiffness = 2e5
[base.run]
duration = 1.0
threads = 1
[base.output]
diagnostics = []
series_interval = 0.05
[base.limits]
max_overlap = 6e-4     # impacts at ~0.5 sqrt(gD): 1.7e-3 D at 2e5, 8.9e-4 at 8e5, < 6e-4 at 3.2e6
[stiffen]
ladder = [2e5, 8e5, 3.2e6, 1.28e7]
[vary]
"geometry.angle_deg" = [27]
TOML
run=grid.sweep/runs/r0000_angle_deg-27
out=$("$chute" sweep run grid.toml 2>&1); rc=$?
[[ $rc -eq 0 ]] || bad "exit $rc, wanted 0: $out"
[[ "$out" == *"goes on from the tripped state at k_n = 800000"* ]] || bad "no first rung: $out"
[[ "$out" == *"goes on from the tripped state at k_n = 3.2e+06"* ]] || bad "no second rung: $out"
[[ -f $run.seg1.h5 && -f $run.seg2.h5 && ! -f $run.seg3.h5 ]] || bad "segments: $(ls grid.sweep/runs)"
echo "ok   two trips, two rungs, two segments"
check() {
/usr/bin/python3 - "$run" <<'PY'
import sys, h5py
run = sys.argv[1]
s1, s2, f = (h5py.File(p, "r") for p in (run + ".seg1.h5", run + ".seg2.h5", run + ".h5"))
assert s1["summary"].attrs["state"] in (b"tripped", "tripped"), dict(s1["summary"].attrs)
assert s1["scene"].attrs["stiffness"] == 2e5 and s2["scene"].attrs["stiffness"] == 8e5
assert f["scene"].attrs["stiffness"] == 3.2e6
i2, i = s2["initial"].attrs, f["initial"].attrs
assert i2["run_file"].decode().endswith(".seg1.h5") and i["run_file"].decode().endswith(".seg2.h5")
assert i["trip_reason"] == b"overlap" and i["stiffness"] == 8e5, dict(i)
t1, t2 = s1["tripwire"].attrs["time"], s2["tripwire"].attrs["time"]
assert abs(i["time_offset"] - (t1 + t2)) < 1e-9, (i["time_offset"], t1, t2)
print("ok   the run file records its chain: k_n, sources, time since rest", i["time_offset"])
PY
}
check || fail=1
# Killed between the rename and the next run's first write: the last segment is taken on.
rm -f $run.h5 $run.xmf
out=$("$chute" sweep run grid.toml 2>&1); rc=$?
[[ $rc -eq 0 && "$out" == *"start  r0000_angle_deg-27 (stiffen"* ]] || bad "from a segment: exit $rc: $out"
[[ -f $run.h5 && ! -f $run.seg3.h5 ]] || bad "segments after the restart: $(ls grid.sweep/runs)"
check || fail=1
out=$("$chute" sweep run grid.toml 2>&1); rc=$?
[[ $rc -eq 0 && "$out" == *"0 to start, 0 to resume, 0 to restart, 1 done"* ]] || bad "rerun: $out"
# The export carries the chain's V_L series (/history), and so does an export of the export.
"$chute" dem export $run.h5 -o summary.h5 > /dev/null || bad "export failed"
"$chute" dem export summary.h5 -o summary2.h5 > /dev/null || bad "re-export failed"
/usr/bin/python3 - "$run" <<'PY' || fail=1
import sys, h5py, numpy as np
run = sys.argv[1]
for name in ("summary.h5", "summary2.h5"):
    h = h5py.File(name, "r")["history"]
    assert h.attrs["sources"] == 2 and h.attrs["missing"] in (b"", ""), dict(h.attrs)
    s1, s2 = h["source1"], h["source2"]  # the nearest source first
    assert s1.attrs["run_file"].decode().endswith(".seg2.h5") and s1.attrs["stiffness"] == 8e5
    assert s2.attrs["run_file"].decode().endswith(".seg1.h5") and s2.attrs["time_offset"] == 0
    seg2 = h5py.File(run + ".seg2.h5", "r")
    assert np.array_equal(s1["V_L"][:], seg2["observables/V_L/value"][:])
    assert s1.attrs["time_offset"] == seg2["initial"].attrs["time_offset"]
print("ok   the export holds the chain's V_L series")
PY
echo "ok   a finished ladder is done"
exit $fail
