#!/usr/bin/python3
"""Figure of a bench/loads_study.py ensemble: the girder's filtered F_x and F_z against time per
spacing (the members' mean, and their range as a band), and one member's raw F_x.

    /usr/bin/python3 tools/plot_loads_study.py RESULTS.json [RESULTS.json ...] --out FIG.png
        [--cfl 0.2] [--window 2.0,4.0]

The run folders are those the JSON files name (relative to the repository).
"""
import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from isph_csv import read_csv  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("results", nargs="+")
    ap.add_argument("--out", required=True)
    ap.add_argument("--cfl", type=float, default=0.2)
    ap.add_argument("--window", default="2.0,4.0")
    a = ap.parse_args()
    lo, hi = (float(x) for x in a.window.split(","))
    runs = {}
    for path in a.results:
        for r in json.load(open(path))["runs"]:
            if "error" not in r and abs(r["cfl"] - a.cfl) < 1e-12:
                runs[r["folder"]] = r
    spacings = sorted({r["spacing_m"] for r in runs.values()}, reverse=True)
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for k, dp in enumerate(spacings):
        members = [f for f, r in runs.items() if r["spacing_m"] == dp]
        series = []
        for folder in members:
            full = folder if os.path.isabs(folder) else os.path.join(ROOT, folder)
            d = read_csv(os.path.join(full, "forces.csv"))
            t = np.asarray(d["time_s"])
            keep = (t >= lo) & (t <= hi)
            fx = [c for c in d if c.endswith("_N_per_m") and "_fx_lp" in c][0]
            fz = fx.replace("_fx_lp", "_fz_lp")
            raw = fx.split("_fx_lp")[0] + "_fx_N_per_m"
            series.append((t[keep], np.asarray(d[fx])[keep], np.asarray(d[fz])[keep],
                           np.asarray(d[raw])[keep]))
        grid = series[0][0]
        for c, label in ((1, "F_x"), (2, "F_z")):
            values = np.array([np.interp(grid, s[0], s[c]) for s in series])
            colour = f"C{k}"
            ax[c - 1].fill_between(grid, values.min(axis=0), values.max(axis=0), color=colour,
                                   alpha=0.25, lw=0)
            ax[c - 1].plot(grid, values.mean(axis=0), color=colour, lw=1.4,
                           label=f"dp {dp:g} m: mean of {len(series)}, band = their range")
            ax[c - 1].set_ylabel(f"girder {label}, 15 Hz low-pass [N/m]")
        ax[2].plot(series[0][0], series[0][3], lw=0.4, color=f"C{k}", label=f"dp {dp:g} m, one member")
    ax[2].set_ylabel("girder F_x, raw [N/m]")
    ax[2].set_xlabel("time [s]")
    for x in ax:
        x.legend(fontsize=7)
        x.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print("figure", a.out)


if __name__ == "__main__":
    main()
