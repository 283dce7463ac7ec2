#!/usr/bin/python3
"""Plot an isph output folder: front position, gauge levels, probe pressures, forces.

Usage: /usr/bin/python3 tools/plot_run.py OUT_DIR   (writes OUT_DIR/figures/*.png)
Needs Debian's python3-matplotlib and python3-numpy (system interpreter).
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from isph_csv import read_csv  # noqa: E402

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402




def main(out):
    fig_dir = os.path.join(out, "figures")
    os.makedirs(fig_dir, exist_ok=True)
    summary = json.load(open(os.path.join(out, "summary.json")))
    s = read_csv(os.path.join(out, "series.csv"))
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(s["time_s"], s["front_x_m"])
    ax[0].set_ylabel("front x [m]")
    ax[0].set_title(f"{summary['case']}: bore front and PPE iterations")
    ax[1].plot(s["time_s"], s["ppe_iterations"])
    ax[1].set_ylabel("PPE iterations")
    ax[1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(os.path.join(fig_dir, "front.png"), dpi=120)
    for name, unit in (("gauges", "level [m]"), ("probes", "gauge pressure [Pa]")):
        path = os.path.join(out, name + ".csv")
        d = read_csv(path)
        if len(d) <= 1:
            continue
        fig, ax = plt.subplots(figsize=(7, 4))
        for col, values in d.items():
            if col != "time_s":
                ax.plot(d["time_s"], values, label=col)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(unit)
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(fig_dir, name + ".png"), dpi=120)
    path = os.path.join(out, "forces.csv")
    if os.path.exists(path):
        d = read_csv(path)
        parts = ("pressure", "viscous", "collision", "guard")
        # The totals: <wall>_<c>_N..., neither a part nor a filtered column.
        comps = [c for c in d if c != "time_s" and "_lp" not in c and "_my_" not in c
                 and not any(f"_{p}_" in c for p in parts)]
        fig, ax = plt.subplots(len(comps), 1, figsize=(8, 3.2 * len(comps)), sharex=True,
                               squeeze=False)
        for k, c in enumerate(comps):
            stem, unit = c.rsplit("_N", 1)
            a = ax[k][0]
            a.plot(d["time_s"], d[c], lw=0.5, color="0.6", label="raw (all parts)")
            for x in [x for x in d if x.startswith(stem + "_lp")]:
                hz = x[len(stem) + 3:].split("_")[0]
                a.plot(d["time_s"], d[x], lw=1.6, color="C0", label=f"raw low-passed at {hz} Hz")
            guard = f"{stem}_guard_N{unit}"
            if guard in d and max(abs(v) for v in d[guard]) > 0:
                a.plot(d["time_s"], d[guard], lw=0.5, color="C3", label="wall-guard part (raw)")
            a.set_ylabel(c)
            a.legend(fontsize=7)
        ax[-1][0].set_xlabel("time [s]")
        fig.tight_layout()
        fig.savefig(os.path.join(fig_dir, "forces.png"), dpi=120)
    print("figures in", fig_dir)


if __name__ == "__main__":
    main(sys.argv[1])
