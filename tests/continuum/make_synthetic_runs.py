"""Synthetic run files (chute-run format, /summary) for the model_vs_dem notebook test.

Nine steady runs at model-predicted V_L times a known factor (0.9..1.1), one with a transverse
profile, and one non-steady run the notebook must leave out.
usage: make_synthetic_runs.py MODEL_GRID_JSON PROFILE_JSON OUT_DIR
"""
import json
import os
import sys

import h5py
import numpy as np

grid = json.load(open(sys.argv[1]))
prof = json.load(open(sys.argv[2]))
out = sys.argv[3]
os.makedirs(out, exist_ok=True)


def write(path, attrs, scalars, profiles):
    with h5py.File(path, "w") as f:
        f.attrs["chute_format"] = np.bytes_("chute-run")
        f.attrs["chute_format_version"] = np.int64(1)
        g = f.create_group("summary")
        for k, v in attrs.items():
            g.attrs[k] = np.bytes_(v) if isinstance(v, str) else v
        for k, (v, e) in scalars.items():
            g.attrs[k] = float(v)
            g.attrs[k + "_stderr"] = float(e)
        p = g.create_group("profiles")
        for k, v in profiles.items():
            p.create_dataset(k, data=np.asarray(v, dtype=float))


steady = [p for p in grid["points"] if p["status"] == "steady" and p["angle_deg"] in (20, 25, 30)]
assert len(steady) == 9, len(steady)
for i, p in enumerate(steady):
    factor = 0.9 + 0.025 * i
    profiles = {}
    if p["holdup"] == 8 and p["angle_deg"] == 25:
        y = np.asarray(prof["profile"]["y"])
        profiles = {"y": y, "vx_y": 0.95 * np.asarray(prof["profile"]["vx_y"])}
    write(os.path.join(out, f"run_{i}.h5"),
          {"state": "steady", "steady": np.int64(1), "regime": "SR", "holdup": p["holdup"],
           "angle_deg": p["angle_deg"], "width": 68.0, "duration": 500.0},
          {"V_L": (factor * p["V_L"], 0.02 * p["V_L"]), "V_b": (p["V_b"], 0.1),
           "mu_b": (p["mu_b"], 0.01)}, profiles)
write(os.path.join(out, "run_unsteady.h5"),
      {"state": "finished", "steady": np.int64(0), "regime": "not steady", "holdup": 6.0,
       "angle_deg": 45.0, "width": 68.0, "duration": 100.0},
      {"V_L": (300.0, 50.0)}, {})
print("wrote", len(steady) + 1, "run files to", out)
