#!/usr/bin/env bash
# A short run with snapshots, stopped half-way and resumed (the views are made again from the
# copied snapshots), then its RUN.xmf read by ParaView's three XDMF readers and compared, value
# for value, with /particles/all of the HDF5 file as h5py reads it (xdmf_paraview.py).
# Exit 77 (ctest: skipped) without pvbatch.
set -u
chute=$(realpath "$1")
here=$(dirname "$(realpath "$0")")
command -v pvbatch > /dev/null || { echo "pvbatch not found (apt-get install paraview python3-paraview): skipped"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
sets=(--set geometry.length=6 --set geometry.width=6 --set geometry.holdup=1 --set run.threads=1
      --set run.duration=2 --set output.snapshot_interval=0.5 --set run.checkpoint_interval=0.25)
"$chute" dem run -o run.h5 --quiet --stop-after 1.1 "${sets[@]}" > run1.log 2>&1 ||
  { echo "FAIL: first part: $(cat run1.log)"; exit 1; }
"$chute" dem run --resume run.h5 --quiet > run2.log 2>&1 || { echo "FAIL: resume: $(cat run2.log)"; exit 1; }
[[ -s run.xmf ]] || { echo "FAIL: no run.xmf"; exit 1; }
# The expected values, read with h5py from the H5MD datasets (not from the views).
/usr/bin/python3 - <<'PY' || exit 1
import h5py, json
with h5py.File("run.h5", "r") as f:
    a = f["particles/all"]
    out = {name: a[name + "/value"][()].tolist() for name in ("position", "velocity", "omega", "id")}
    out["time"] = a["position/time"][()].tolist()
    out["box"] = [float(f["scene"].attrs["length"]), float(f["scene"].attrs["width"])]
    out["grains"] = int(f["scene"].attrs["grains"])
    out["skin"] = 0.2
json.dump(out, open("expected.json", "w"))
print("snapshots:", len(out["time"]), "grains:", out["grains"])
PY
# An absolute path: the Xdmf3 readers resolve the HDF5 file wrongly for a bare file name.
timeout 240 pvbatch "$here/xdmf_paraview.py" "$tmp/run.xmf" "$tmp/expected.json"
