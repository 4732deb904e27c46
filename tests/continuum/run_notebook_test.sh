#!/usr/bin/env bash
# Runs notebooks/model_vs_dem.ipynb on synthetic inputs and checks its PNGs.
# usage: run_notebook_test.sh CHUTE_BINARY SOURCE_DIR WORK_DIR
set -euo pipefail
chute="$1"; src="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work/runs"
"$chute" predict --calib paper --holdup-grid 4:12:3 --angle-grid-deg 15:40:26 --json \
  > "$work/model_grid.json"
"$chute" predict --calib paper --holdup 8 --angle-deg 25 --model transverse --json \
  > "$work/profile_H8_25.json"
/usr/bin/python3 "$src/tests/continuum/make_synthetic_runs.py" "$work/model_grid.json" \
  "$work/profile_H8_25.json" "$work/runs"
cd "$work"
MODEL_GRID="$work/model_grid.json" MODEL_PROFILES="$work/profile_H8_25.json" \
RUN_FILES="$work/runs" OUT_DIR="$work" \
  /usr/bin/python3 -m nbconvert --to notebook --execute "$src/notebooks/model_vs_dem.ipynb" \
  --output-dir "$work" --output model_vs_dem.executed.ipynb \
  --ExecutePreprocessor.timeout=300
for f in VL_theta.png VL_scaled.png profiles.png; do
  test -s "$work/$f" || { echo "missing $f"; exit 1; }
done
grep -q "DEM points plotted: 9" "$work/model_vs_dem.executed.ipynb" || {
  echo "the notebook did not plot the 9 synthetic DEM points"; exit 1; }
echo "notebook ok: $work/VL_theta.png $work/VL_scaled.png $work/profiles.png"
