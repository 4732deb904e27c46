#!/usr/bin/env bash
# A 2-rank MPI sweep of a tiny grid: both ranks run runs (dynamic scheduling), the index holds
# every run with its numbers, and only rank 0 wrote it.
set -u
chute=$(realpath "$1")
mpirun=${2:-mpirun}
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
bad() { echo "FAIL: $*"; fail=1; }
cat > grid.toml <<'TOML'
name = "mpi_tiny"
[base.geometry]
length = 6.0
width = 6.0
holdup = 2.0
[base.run]
duration = 0.2
threads = 1
[vary]
"geometry.angle_deg" = [20, 25, 30]
"run.seed" = [1, 2]
TOML
# Containers often lack the shared-memory single-copy mechanism; vader works without it.
export OMPI_MCA_btl_vader_single_copy_mechanism=none
"$mpirun" --allow-run-as-root --oversubscribe -n 2 "$chute" sweep run grid.toml --threads 1 \
  > mpi.log 2>&1; rc=$?
cat mpi.log
[[ $rc -eq 0 ]] || bad "mpirun sweep: exit $rc"
grep -q "MPI, 2 ranks" mpi.log || bad "the sweep did not see 2 ranks"
grep -q "on rank 1" mpi.log || bad "rank 1 ran nothing"
grep -q "on rank 0" mpi.log || bad "rank 0 ran nothing"
ranks=$(grep -h '^rank = ' grid.sweep/runs/*.state | sort -u | tr '\n' ' ')
[[ "$ranks" == "rank = 0 rank = 1 " ]] || bad "the run records name ranks: $ranks"
grep -q "# rank 1 on" grid.sweep/runs/*.log || bad "no log names rank 1"
/usr/bin/python3 - <<'PY' || fail=1
import csv, math
rows = list(csv.DictReader(open("grid.sweep/index.csv", newline="")))
assert len(rows) == 6, len(rows)
assert list(rows[0].keys())[:5] == ["run", "file", "status", "geometry.angle_deg", "run.seed"]
for r in rows:
    assert r["status"] == "done", r
    assert r["state"] in ("finished", "steady"), r
    assert math.isfinite(float(r["V_L"])), r
    assert abs(float(r["angle_deg"]) - float(r["geometry.angle_deg"])) < 1e-9, r
    assert abs(float(r["holdup"]) - 2.0) < 1e-9, r
print("ok   index:", [(r["run"], r["V_L"]) for r in rows])
PY
/usr/bin/python3 - <<'PY' || fail=1
import h5py
f = h5py.File("grid.sweep/index.h5", "r")
assert f.attrs["chute_format"] in ("chute-sweep-index", b"chute-sweep-index")
cols = [c.decode() if isinstance(c, bytes) else c for c in f["runs"].attrs["columns"]]
assert cols[:3] == ["run", "file", "status"], cols
assert f["runs/V_L"].shape == (6,)
print("ok   index.h5:", len(cols), "columns")
PY
exit $fail
