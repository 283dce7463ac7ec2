#!/usr/bin/python3
"""Figures and the Table 1 comparison of the founding paper's flume case (docs/seed-case.md).

Usage:
  /usr/bin/python3 tools/plot_table1.py --slip DIR --noslip DIR --beta DIR [--beta-value 0.8]
      [--extra LABEL=DIR]... [--case examples/nakao2011/flume_2d.toml] [--out docs/figures]
      [--prefix flume2d_] [--beta-label TEXT]

Each DIR is an `isph run` output folder (summary.json, series.csv, gauges.csv, forces.csv).
Writes, under --out (PNG, dpi 100):
  <prefix>force_fx.png, <prefix>force_fz.png, <prefix>force_my.png  raw and 15 Hz, 3 conditions
  <prefix>gauge_level.png      water level at the first gauge
  <prefix>front_position.png   front x over time, with the Ritter (frictionless) front
  <prefix>table1.png           bar plot: paper vs isph front speed
  <prefix>table1.md            the same as a markdown table (also printed)
  <prefix>setup.png            the set-up drawn from --case (if given)
  <prefix>force_peaks.md       signed peak (largest |value|) and its time, raw and low-pass,
                               per component and condition (also printed)
Needs Debian's python3-matplotlib (system interpreter).
"""
import argparse
import csv
import json
import math
import os

import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from isph_csv import read_csv  # noqa: E402

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PAPER = {"experiment": 2.20, "slip": 3.06, "beta": 2.24, "noslip": 1.71}
COLORS = {"slip": "tab:blue", "beta": "tab:green", "noslip": "tab:red"}




def load(d):
    run = {"dir": d, "summary": json.load(open(os.path.join(d, "summary.json")))}
    for name in ("series", "gauges", "forces"):
        p = os.path.join(d, name + ".csv")
        run[name] = read_csv(p) if os.path.exists(p) else None
    return run


def gauge_speed(run):
    g = run["summary"].get("gauges", {})
    if not g:
        return None, None
    first = next(iter(g.values()))
    return first.get("mean_front_speed_m_s"), first.get("arrival_time_s")


def plot_forces(runs, labels, out, prefix):
    any_run = next(r for r in runs.values() if r["forces"])
    cols = any_run["forces"].keys()
    files = []
    for comp in ("fx", "fz", "my"):
        raw = [c for c in cols if c.endswith(f"_{comp}_N_per_m") or c.endswith(f"_{comp}_N")
               or c.endswith(f"_{comp}_Nm_per_m") or c.endswith(f"_{comp}_Nm")]
        if not raw:
            continue
        raw = raw[0]
        body, unit = raw.split(f"_{comp}_")[0], raw.split(f"_{comp}_")[1]
        lp = [c for c in cols if c.startswith(f"{body}_{comp}_lp")][0]
        cutoff = lp.split("_lp")[1].split("_")[0]
        fig, ax = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
        for key, run in runs.items():
            f = run["forces"]
            ax[0].plot(f["time_s"], f[raw], lw=0.6, color=COLORS.get(key), label=labels[key])
            ax[1].plot(f["time_s"], f[lp], lw=1.4, color=COLORS.get(key), label=labels[key])
        nice = unit.replace("_per_", "/").replace("Nm", "N m")
        name = {"fx": "horizontal force F_x", "fz": "vertical force F_z (up +)",
                "my": "moment M_y"}[comp]
        ax[0].set_title(f"{body}: {name}, raw (top) and {cutoff} Hz low-pass (bottom)")
        for a in ax:
            a.set_ylabel(f"[{nice}]")
            a.grid(alpha=0.3)
            a.axhline(0, color="k", lw=0.5)
        ax[1].set_xlabel("time after the gate opens [s]")
        ax[0].legend(loc="upper left", fontsize=8)
        fig.tight_layout()
        p = os.path.join(out, f"{prefix}force_{comp}.png")
        fig.savefig(p, dpi=100)
        plt.close(fig)
        files.append(p)
    return files


def force_peaks(runs, labels, out, prefix):
    """Markdown table of the signed largest-magnitude value and its time per force column."""
    any_run = next(r for r in runs.values() if r["forces"])
    cols = [c for c in any_run["forces"] if any(f"_{k}_" in c for k in ("fx", "fz", "my"))
            and "pressure" not in c and "viscous" not in c]
    lines = ["| condition | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    for key, run in runs.items():
        f, cells = run["forces"], []
        for c in cols:
            k = max((i for i, v in enumerate(f[c]) if v == v), key=lambda i: abs(f[c][i]))
            cells.append(f"{f[c][k]:.4g} ({f['time_s'][k]:.2f} s)")
        lines.append(f"| {labels[key]} | " + " | ".join(cells) + " |")
    md = "\n".join(lines) + "\n"
    with open(os.path.join(out, f"{prefix}force_peaks.md"), "w") as fh:
        fh.write(md)
    print(md)
    return os.path.join(out, f"{prefix}force_peaks.md")


def plot_gauge(runs, labels, out, prefix):
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for key, run in runs.items():
        g = run["gauges"]
        name = [c for c in g if c != "time_s"][0]
        ax.plot(g["time_s"], g[name], lw=1, color=COLORS.get(key), label=labels[key])
        _, t_arr = gauge_speed(run)
        if t_arr:
            ax.axvline(t_arr, color=COLORS.get(key), lw=0.6, ls="--")
    ax.set_xlabel("time after the gate opens [s]")
    ax.set_ylabel("water level at the gauge [m]")
    ax.set_title("gauge G1 (x = 2.91 m): level; dashed: front arrival")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = os.path.join(out, f"{prefix}gauge_level.png")
    fig.savefig(p, dpi=100)
    plt.close(fig)
    return p


def plot_front(runs, labels, out, prefix, depth=0.30, g=9.81, gauge_x=2.91):
    fig, ax = plt.subplots(figsize=(8, 4))
    tmax = 0
    for key, run in runs.items():
        s = run["series"]
        ax.plot(s["time_s"], s["front_x_m"], lw=1, color=COLORS.get(key), label=labels[key])
        tmax = max(tmax, s["time_s"][-1])
    t = [0, min(tmax, 2.0)]
    c = 2 * math.sqrt(g * depth)
    ax.plot(t, [c * x for x in t], "k:", lw=1, label=f"Ritter front 2 sqrt(g H) = {c:.2f} m/s")
    ax.plot(t, [PAPER["experiment"] * x for x in t], color="0.5", lw=1, ls="--",
            label="mean speed of the experiment, 2.20 m/s")
    ax.axhline(gauge_x, color="k", lw=0.5)
    ax.set_ylim(0, 6.2)
    ax.set_xlabel("time after the gate opens [s]")
    ax.set_ylabel("front x [m]")
    ax.set_title("bore front position (gate at x = 0, gauge at 2.91 m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = os.path.join(out, f"{prefix}front_position.png")
    fig.savefig(p, dpi=100)
    plt.close(fig)
    return p


def table(runs, beta_value, extra, out, prefix):
    rows = [("experiment (Nakao et al. 2011)", PAPER["experiment"], None, None)]
    for key, label in (("slip", "slip walls, beta = 1"),
                       ("beta", f"beta = {beta_value}"),
                       ("noslip", "no-slip walls, beta = 0")):
        v, t = gauge_speed(runs[key]) if key in runs else (None, None)
        rows.append((label, PAPER[key] if key != "beta" or beta_value == 0.8 else None, v, t))
    for label, run in extra:
        v, t = gauge_speed(run)
        rows.append((label, None, v, t))
    lines = ["| condition | paper, m/s | isph, m/s | isph arrival at gauge, s |",
             "|---|---|---|---|"]
    for label, p, v, t in rows:
        lines.append("| {} | {} | {} | {} |".format(
            label, f"{p:.2f}" if p is not None else "–",
            f"{v:.3f}" if v is not None else "–", f"{t:.3f}" if t is not None else "–"))
    md = "\n".join(lines) + "\n"
    with open(os.path.join(out, f"{prefix}table1.md"), "w") as f:
        f.write(md)
    print(md)
    fig, ax = plt.subplots(figsize=(8, 3.8))
    x = range(len(rows))
    w = 0.38
    ax.bar([i - w / 2 for i in x], [r[1] if r[1] is not None else 0 for r in rows], w,
           label="paper (3D ISPH, dp 5 mm)", color="0.6")
    ax.bar([i + w / 2 for i in x], [r[2] if r[2] is not None else 0 for r in rows], w,
           label="isph (this run)", color="tab:green")
    ax.axhline(PAPER["experiment"], color="k", lw=0.8, ls="--")
    ax.set_xticks(list(x))
    ax.set_xticklabels([r[0].replace(" (", "\n(").replace(", ", "\n", 1) for r in rows],
                       fontsize=7)
    ax.set_ylabel("mean front speed [m/s]")
    ax.set_title("Table 1: wave-front speed, gate to gauge (2.91 m)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = os.path.join(out, f"{prefix}table1.png")
    fig.savefig(p, dpi=100)
    plt.close(fig)
    return p


def plot_setup(case, out, prefix):
    import tomllib
    with open(case, "rb") as f:
        c = tomllib.load(f)
    dim = c["case"]["dimensions"]
    xz = (lambda v: (v[0], v[1])) if dim == 2 else (lambda v: (v[0], v[2]))
    fig, (ax, az) = plt.subplots(2, 1, figsize=(9, 5.2), gridspec_kw={"height_ratios": [1, 1.2]})
    for a in (ax, az):
        for w in c.get("wall", []):
            if "box" in w:
                (x0, z0), (x1, z1) = xz(w["box"]["min"]), xz(w["box"]["max"])
                a.plot([x0, x0, x1, x1], [z1, z0, z0, z1], "k-", lw=2)
            else:
                p = w["polygon"] + [w["polygon"][0]]
                a.fill([q[0] for q in p], [q[1] for q in p], color="0.3")
        for r in c.get("fluid_region", []):
            (x0, z0), (x1, z1) = xz(r["box"]["min"]), xz(r["box"]["max"])
            a.fill([x0, x1, x1, x0], [z0, z0, z1, z1], color="tab:blue", alpha=0.5)
        for g in c.get("gauge", []):
            a.axvline(g["x"], color="tab:red", lw=1, ls="--")
        a.axvline(0, color="tab:orange", lw=1.5)
        a.set_aspect("equal")
        a.set_xlabel("x [m]")
        a.set_ylabel("z [m]")
    ax.set_title("flume: reservoir (blue) behind the gate (orange, x = 0), gauge G1 (red, "
                 "x = 2.91 m), girder (grey)", fontsize=9)
    az.set_xlim(2.8, 3.3)
    az.set_ylim(-0.01, 0.16)
    az.set_title("girder (inverted trapezoid, assumed size): deck 0.20 m, bottom 0.12 m, "
                 "height 0.06 m, 0.05 m above the bed", fontsize=9)
    fig.tight_layout()
    p = os.path.join(out, f"{prefix}setup.png")
    fig.savefig(p, dpi=100)
    plt.close(fig)
    return p


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--slip", required=True)
    ap.add_argument("--noslip", required=True)
    ap.add_argument("--beta", required=True)
    ap.add_argument("--beta-value", type=float, default=0.8)
    ap.add_argument("--beta-label", help="legend/table label of the --beta run")
    ap.add_argument("--extra", action="append", default=[],
                    help="LABEL=DIR (split at the last =), table row only")
    ap.add_argument("--case")
    ap.add_argument("--out", default="docs/figures")
    ap.add_argument("--prefix", default="flume2d_")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    runs = {"slip": load(a.slip), "beta": load(a.beta), "noslip": load(a.noslip)}
    labels = {"slip": "slip, beta = 1", "beta": a.beta_label or f"beta = {a.beta_value}",
              "noslip": "no-slip, beta = 0"}
    extra = [(e.rsplit("=", 1)[0], load(e.rsplit("=", 1)[1])) for e in a.extra]
    files = plot_forces(runs, labels, a.out, a.prefix)
    files.append(force_peaks(runs, labels, a.out, a.prefix))
    files.append(plot_gauge(runs, labels, a.out, a.prefix))
    files.append(plot_front(runs, labels, a.out, a.prefix))
    files.append(table(runs, a.beta_value, extra, a.out, a.prefix))
    if a.case:
        files.append(plot_setup(a.case, a.out, a.prefix))
    for f in files:
        print("wrote", f)


if __name__ == "__main__":
    main()
