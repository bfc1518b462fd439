"""Figures of a ``ballbeam track`` run. Imports matplotlib lazily; every function takes ``ax=``."""
from __future__ import annotations

import csv
import math
from pathlib import Path


def read_track_csv(path: str | Path) -> dict[str, list]:
    """Columns of a track CSV as lists (numbers as floats, NaN for empty cells)."""
    cols: dict[str, list] = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            for k, v in row.items():
                if k in ("status", "source", "note"):
                    cols.setdefault(k, []).append(v)
                else:
                    cols.setdefault(k, []).append(float(v) if v not in ("", None) else math.nan)
    return cols


def plot_position(cols: dict, ax=None):
    """Position (mm) against time, ok frames as a line, others as red marks; truth if present."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(8, 3))
    t = cols["t_s"]
    p = [v * 1e3 for v in cols["position_m"]]
    ok = [s == "ok" for s in cols["status"]]
    ax.plot([ti for ti, o in zip(t, ok) if o], [pi for pi, o in zip(p, ok) if o], ".-", ms=2, lw=0.8,
            label="measured")
    if "true_position_m" in cols:
        ax.plot(t, [v * 1e3 for v in cols["true_position_m"]], "k-", lw=0.6, alpha=0.6, label="truth")
    bad = [ti for ti, o in zip(t, ok) if not o]
    if bad:
        ax.plot(bad, [0.0] * len(bad), "rx", ms=4, label="not ok")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("position from left end (mm)")
    ax.legend(loc="best", fontsize=8)
    return ax


def plot_error(cols: dict, ax=None):
    """Error against truth (mm) with the sensor's +/- sigma band."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(8, 2.5))
    t, e, s = cols["t_s"], cols["error_m"], cols["sigma_m"]
    ax.plot(t, [v * 1e3 for v in e], ".", ms=2, label="error")
    ax.plot(t, [v * 1e3 for v in s], "g-", lw=0.6, label="+/- sigma")
    ax.plot(t, [-v * 1e3 for v in s], "g-", lw=0.6)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("error (mm)")
    ax.legend(loc="best", fontsize=8)
    return ax


def plot_track(csv_path: str | Path, out_png: str | Path) -> Path:
    """Write the figure of a track CSV (position; error too when the CSV has truth)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = read_track_csv(csv_path)
    has_truth = "error_m" in cols
    fig, axes = plt.subplots(2 if has_truth else 1, 1, figsize=(8, 5 if has_truth else 3), squeeze=False)
    plot_position(cols, ax=axes[0, 0])
    if has_truth:
        plot_error(cols, ax=axes[1, 0])
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return Path(out_png)
