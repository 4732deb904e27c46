"""Reading and plotting helpers shared by the paper notebooks (notebooks/paper_*.ipynb).

No physics here. The helpers read a sweep index (`index.csv`, written by `chute sweep`), the run
files it names (HDF5, layout in docs/runs.md, "Run file layout") and an optional calibration file
(TOML, written by `chute calibrate closures -o`), pick runs, and keep the figures' look the same
across the notebooks. Units are the paper's: D = m = g = 1, so lengths are in D, velocities in
sqrt(gD), times in sqrt(D/g).

Environment:
  CHUTE_INDEX        the sweep index (default: data/dem/index.csv in the repository)
  CHUTE_FIGURES      where the PNGs go (default: figures/ in the working directory)
  CHUTE_CALIBRATION  a calibration file (optional; without it the paper's constants are drawn)
  CHUTE_HOLDUP       the holdup whose runs the per-run figures show (default: the holdup with
                     the most runs, ties broken towards the paper's H = 6 D)
"""

import csv
import math
import os
import pathlib
import tomllib

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# Text columns of the index; every other cell is read as a number (empty: NaN).
TEXT_COLUMNS = ("run", "file", "status", "state", "regime")
# Columns every index has after the varied scene keys (docs/sweeps.md, "The index").
FIXED_COLUMNS = ("state", "steady", "steady_since", "regime", "duration", "holdup", "angle_deg",
                 "length", "width", "grain_friction", "wall_friction", "stiffness")

# One marker per regime (docs/diagnostics.md, "Regime"); the paper's labels.
REGIME_STYLE = {
    "U": ("o", "U (unidirectional, layered)"),
    "SR": ("v", "SR (side rolls)"),
    "R-": ("s", r"R$^-$ (rolls, down at the centre)"),
    "R+": ("^", r"R$^+$ (rolls, up at the centre; not in the paper)"),
    "C": ("D", "C (supported, symmetric core)"),
    "AC": ("P", "AC (supported, asymmetric core)"),
    "not steady": ("x", "not steady"),
    "unclassified": ("*", "unclassified (no order diagnostics)"),
}
OTHER_REGIME = ("h", "other")


def repo_root():
    """The repository (the folder above the working directory holding CMakeLists.txt)."""
    here = pathlib.Path.cwd().resolve()
    for p in [here, *here.parents]:
        if (p / "CMakeLists.txt").exists() and (p / "notebooks").is_dir():
            return p
    return here


def inputs(name, calibration=False):
    """Paths from the environment; makes the figure folder. `name` is the notebook's short name;
    `calibration`: whether the notebook draws laws (and so reads CHUTE_CALIBRATION)."""
    root = repo_root()
    index = pathlib.Path(os.environ.get("CHUTE_INDEX", root / "data" / "dem" / "index.csv"))
    figures = pathlib.Path(os.environ.get("CHUTE_FIGURES", pathlib.Path.cwd() / "figures"))
    calib = os.environ.get("CHUTE_CALIBRATION", "") if calibration else ""
    if index.suffix == ".h5" and index.with_suffix(".csv").exists():
        print(f"[{name}] reading {index.with_suffix('.csv').name}, the CSV form of {index.name}")
        index = index.with_suffix(".csv")
    if not index.exists():
        raise FileNotFoundError(f"no sweep index at {index}: set CHUTE_INDEX to the index.csv that "
                                "`chute sweep` wrote (data/dem/index.csv is the committed one)")
    figures.mkdir(parents=True, exist_ok=True)
    print(f"[{name}] index:       {index}")
    print(f"[{name}] figures:     {figures}")
    if calibration:
        print(f"[{name}] calibration: {calib or '(none: the paper constants are drawn, labelled as such)'}")
    return index, figures, (pathlib.Path(calib) if calib else None)


def _cell(key, text):
    if key in TEXT_COLUMNS:
        return text
    if text is None or text.strip() == "":
        return math.nan
    try:
        return float(text)
    except ValueError:
        return text


class Index:
    """The rows of a sweep index, with column access that tolerates missing columns and cells."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        self.base = self.path.parent
        with open(self.path, newline="") as f:
            reader = csv.DictReader(f)
            self.columns = list(reader.fieldnames or [])
            self.rows = [{k: _cell(k, v) for k, v in r.items() if k is not None} for r in reader]
        # Varied scene keys: the dotted columns between `status` and `state`.
        self.varied = [c for c in self.columns if "." in c]
        print(f"{len(self.rows)} runs in {self.path.name}; varied keys: {self.varied or 'none'}")

    def __len__(self):
        return len(self.rows)

    def has(self, key):
        """True when the column exists and holds at least one finite number."""
        return key in self.columns and bool(np.isfinite(self.col(key)).any())

    def col(self, key, sel=None):
        """A float column (NaN where the column or the cell is missing)."""
        v = np.array([r.get(key, math.nan) for r in self.rows], dtype=object)
        out = np.array([x if isinstance(x, float) else math.nan for x in v], dtype=float)
        return out if sel is None else out[sel]

    def text(self, key, sel=None):
        v = np.array([str(r.get(key, "") or "") for r in self.rows], dtype=object)
        return v if sel is None else v[sel]

    def missing(self, keys):
        """The keys with no finite value in the index (printed by the notebooks)."""
        return [k for k in keys if not self.has(k)]

    def steady(self):
        return self.col("steady") == 1

    def run_file(self, i):
        f = self.rows[i].get("file", "") or ""
        return (self.base / f) if f else None

    def label(self, i):
        r = self.rows[i]
        return f"H = {r.get('holdup', math.nan):g} D, $\\theta$ = {r.get('angle_deg', math.nan):g}$^\\circ$"


def report_missing(idx, keys, what):
    miss = idx.missing(keys)
    if miss:
        print(f"missing in the index (not drawn in {what}): {', '.join(miss)}")
    return miss


def choose_holdup(idx):
    """The holdup of the per-run figures: CHUTE_HOLDUP, else the one with most runs (ties -> 6 D)."""
    h = idx.col("holdup")
    hs = np.unique(h[np.isfinite(h)])
    if len(hs) == 0:
        print("no run in the index has a holdup: no per-run figure can be drawn")
        return math.nan
    env = os.environ.get("CHUTE_HOLDUP", "")
    if env:
        want = float(env)
        got = hs[np.argmin(np.abs(hs - want))]
        if abs(got - want) > 1e-9:
            print(f"CHUTE_HOLDUP = {want:g} is not in the index; using the nearest, H = {got:g} D")
        return float(got)
    counts = np.array([np.sum(h == x) for x in hs])
    best = hs[counts == counts.max()]
    return float(best[np.argmin(np.abs(best - 6.0))])


def pick_runs(idx, holdup, targets=None, n_all=6):
    """Row numbers at `holdup` sorted by angle: all of them when there are at most `n_all`, else the
    run nearest to each target angle (the paper's examples)."""
    h, th = idx.col("holdup"), idx.col("angle_deg")
    rows = [i for i in np.argsort(th) if h[i] == holdup and np.isfinite(th[i])]
    if targets is None or len(rows) <= n_all:
        return rows
    chosen = []
    for t in targets:
        i = min((r for r in rows if r not in chosen), key=lambda r: abs(th[r] - t), default=None)
        if i is not None:
            chosen.append(i)
    return sorted(chosen, key=lambda r: th[r])


def _text(v):
    return v.decode() if isinstance(v, bytes) else v


def restore_grid(data):
    """Undoes the z crop of `chute dem export` on /fields as `read_group` returns it.

    A summary export drops the rows of the (y, z) grid above the flow (docs/runs.md, "chute dem
    export");
    /fields records the run's grid (n_z_original, dz, z_min) and, in crop_lossless = 1, that every
    dropped row repeated the top kept row. Then the maps (2-D arrays with one row per /fields/z
    entry) get those rows back and z its cell centres up to the run's grid, so the figures are those
    of the run file. Anything else (or a crop that was not lossless) is left as read.
    """
    a = data.get("_attrs", {})
    z = data.get("z")
    try:
        n0, lossless, dz = int(a.get("n_z_original", 0)), int(a.get("crop_lossless", 0)), float(a["dz"])
    except (KeyError, TypeError, ValueError):
        return data
    if z is None or len(z) == 0 or not lossless or n0 <= len(z):
        return data
    n = len(z)
    for k, v in list(data.items()):
        if k not in ("y", "z") and isinstance(v, np.ndarray) and v.ndim == 2 and v.shape[0] == n:
            data[k] = np.concatenate([v, np.repeat(v[-1:], n0 - n, axis=0)])
    z0 = float(a.get("z_min", z[0] - 0.5 * dz))
    data["z"] = np.concatenate([z, z0 + (np.arange(n, n0) + 0.5) * dz])
    return data


def read_group(path, group, keys=None):
    """Datasets of one group of a run file as a dict of arrays; (None, reason) when absent.

    /fields of a summary export comes back on the run's whole grid (`restore_grid`)."""
    if path is None or not pathlib.Path(path).exists():
        return None, f"no file {path}"
    try:
        with h5py.File(path, "r") as f:
            if _text(f.attrs.get("chute_format", "")) != "chute-run":
                return None, f"{path} is not a chute run file"
            if group not in f:
                return None, f"{path} has no /{group}"
            g = f[group]
            names = [k for k in g if isinstance(g[k], h5py.Dataset)] if keys is None else [k for k in keys if k in g]
            data = {k: g[k][()] for k in names}
            data["_attrs"] = {k: _text(v) for k, v in g.attrs.items()}
            return (restore_grid(data) if group == "fields" else data), ""
    except OSError as e:
        return None, f"{path}: {e}"


def holdup_colours(idx):
    h = idx.col("holdup")
    hs = np.unique(h[np.isfinite(h)])
    cmap = plt.get_cmap("viridis")
    return {x: cmap(0.85 * k / max(1, len(hs) - 1)) for k, x in enumerate(hs)}


def angle_colours(angles):
    cmap = plt.get_cmap("plasma")
    a = sorted(set(angles))
    return {x: cmap(0.85 * k / max(1, len(a) - 1)) for k, x in enumerate(a)}


def regime_marker(regime):
    return REGIME_STYLE.get(regime, OTHER_REGIME)[0]


def no_data(ax, message):
    """An empty panel that says what is missing, instead of a crash or a silent gap. The figure
    remembers it: Figures.save lists its placeholder panels, and Figures.check fails on them when
    CHUTE_REQUIRE_DATA is set (the tests), so a figure of placeholders never passes for one of
    data."""
    ax.text(0.5, 0.5, message, ha="center", va="center", transform=ax.transAxes, fontsize=9,
            color="0.4", wrap=True)
    fig = ax.figure
    fig._chute_no_data = getattr(fig, "_chute_no_data", []) + [message]


def points(ax, idx, x, y, xerr=None, yerr=None, sel=None, marker=None, size=5, colours=None):
    """Scatter with error bars: colour per holdup, marker per regime (or `marker`), hollow markers
    for runs that are not steady. NaN points are left out; NaN error bars are drawn as none.
    Returns the number of points drawn."""
    n = len(idx)
    sel = np.ones(n, bool) if sel is None else np.asarray(sel, bool)
    xerr = np.full(n, np.nan) if xerr is None else xerr
    yerr = np.full(n, np.nan) if yerr is None else yerr
    colours = colours or holdup_colours(idx)
    h, reg, steady = idx.col("holdup"), idx.text("regime"), idx.steady()
    drawn = 0
    for i in range(n):
        if not (sel[i] and np.isfinite(x[i]) and np.isfinite(y[i])):
            continue
        c = colours.get(h[i], "0.5")
        m = marker or regime_marker(reg[i])
        filled = bool(steady[i])
        ax.errorbar(x[i], y[i], xerr=np.nan_to_num(xerr[i]) or None, yerr=np.nan_to_num(yerr[i]) or None,
                    fmt=m, ms=size, color=c, mfc=c if filled else "none", mec=c, capsize=2, lw=0.8)
        drawn += 1
    return drawn


def legend_holdup_regime(target, idx, sel=None, regimes=True, loc="best", extra=()):
    """One legend: a colour per holdup, a marker per regime seen (in the paper's order), hollow = not
    steady. `target` is an axis (legend inside) or a figure (legend outside, on the right)."""
    from matplotlib.lines import Line2D

    n = len(idx)
    sel = np.ones(n, bool) if sel is None else np.asarray(sel, bool)
    handles = []
    colours = holdup_colours(idx)
    hs = idx.col("holdup")
    for x, c in colours.items():
        if np.any(sel & (hs == x)):
            handles.append(Line2D([], [], color=c, marker="o", ls="", label=f"H = {x:g} D"))
    if regimes:
        seen = set(idx.text("regime", sel))
        order = [r for r in REGIME_STYLE if r in seen] + sorted(seen - set(REGIME_STYLE))
        for r in order:
            m, lab = REGIME_STYLE.get(r, (OTHER_REGIME[0], r or "no regime"))
            handles.append(Line2D([], [], color="0.3", marker=m, ls="", label=lab))
    if np.any(sel & ~idx.steady()):
        handles.append(Line2D([], [], color="0.3", marker="o", mfc="none", ls="", label="hollow: not steady"))
    handles += list(extra)
    if not handles:
        return
    if isinstance(target, plt.Figure):
        target.legend(handles=handles, fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    else:
        target.legend(handles=handles, fontsize=7, loc=loc)


def read_calibration(path):
    """The calibration file as a dict ({} when none is given); a bad file is reported, not fatal."""
    if path is None:
        return {}
    try:
        with open(path, "rb") as f:
            calib = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        print(f"cannot read the calibration file {path}: {e}; drawing the paper constants")
        return {}
    if calib.get("format") != "chute-calibration":
        print(f"{path}: format is {calib.get('format')!r}, not 'chute-calibration'; drawing the paper constants")
        return {}
    print("calibration tables:", [k for k, v in calib.items() if isinstance(v, dict)])
    return calib


class Figures:
    """Saves the PNGs under the figure folder and checks at the end that they were written."""

    def __init__(self, folder, prefix):
        self.folder = pathlib.Path(folder)
        self.prefix = prefix
        self.written = []
        self.placeholders = {}  # png -> the messages of its no_data panels

    def save(self, fig, name, dpi=120):
        p = self.folder / f"{self.prefix}_{name}.png"
        fig.savefig(p, dpi=dpi, bbox_inches="tight")
        placeholders = getattr(fig, "_chute_no_data", [])
        plt.close(fig)
        self.written.append(p)
        self.placeholders[p] = placeholders
        print("wrote", p, f"({len(placeholders)} placeholder panels: {'; '.join(placeholders)})"
              if placeholders else "")
        return p

    def check(self):
        for p in self.written:
            assert p.exists() and p.stat().st_size > 0, f"{p} was not written"
        empty = {p.name: m for p, m in self.placeholders.items() if m}
        print(f"{len(self.written)} figures:", ", ".join(p.name for p in self.written))
        print(f"placeholder panels: {sum(len(m) for m in empty.values())}"
              + "".join(f"\n  {n}: {'; '.join(m)}" for n, m in empty.items()))
        if os.environ.get("CHUTE_REQUIRE_DATA"):
            assert not empty, f"figures drawn without their data (CHUTE_REQUIRE_DATA is set): {empty}"
