#!/usr/bin/env bash
# `chute validate` on the committed dataset (train on H = 4, predict the rest, and the reverse),
# then notebooks/validation.ipynb on its validate.json: the notebook checks that the curves it
# draws are those the metrics came from (CHUTE_REQUIRE_DATA=1: a missing curve fails) and writes
# four PNGs. Exit 1 from validate (a held-out run misses a target) is a result, not a failure
# here; exit 2 (bad input) is.
# usage: validation_notebook.sh CHUTE_BINARY SOURCE_DIR WORK_DIR
set -euo pipefail
chute="$1"; src="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
shopt -s nullglob
runs=("$src"/data/dem/H4_theta*.h5 "$src"/data/dem/campaign/H*_theta*.h5)
((${#runs[@]} >= 4)) || { echo "the committed dataset has ${#runs[@]} runs under $src/data/dem"; exit 1; }
rc=0
"$chute" validate "${runs[@]}" --train-holdups 4 -o "$work/val" > "$work/validate.txt" || rc=$?
((rc <= 1)) || { cat "$work/validate.txt"; echo "validate exited $rc"; exit 1; }
grep -q "Trained on H4" "$work/validate.txt" || { echo "validate reported no split"; exit 1; }
cd "$work"
VALIDATE_JSON="$work/val/validate.json" OUT_DIR="$work/figures" CHUTE_REQUIRE_DATA=1 \
MPLBACKEND=Agg PYTHONDONTWRITEBYTECODE=1 \
  /usr/bin/python3 -m nbconvert --to notebook --execute "$src/notebooks/validation.ipynb" \
  --output-dir "$work" --output validation.executed.ipynb --ExecutePreprocessor.timeout=300
for f in validation_V_L.png validation_spin_up.png validation_profiles.png validation_errors.png; do
  test -s "$work/figures/$f" || { echo "missing $f"; exit 1; }
done
grep -q "curves consistent with the metrics at" "$work/validation.executed.ipynb" ||
  { echo "the notebook checked no curve"; exit 1; }
echo "validation notebook ok: $work/figures"
