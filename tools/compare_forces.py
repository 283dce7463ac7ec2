#!/usr/bin/python3
"""Compare the force histories of two or more isph runs of the same body (docs/seed-case.md).

Usage:
  /usr/bin/python3 tools/compare_forces.py LABEL=DIR LABEL=DIR [...] [--body girder]
      [--window T0,T1] [--out figure.png]

Plots the low-pass columns (<body>_fx/_fz/_my_lp<cut>_...) of each run's forces.csv on one
figure (one panel per component) and prints, for each run after the first, the RMS difference
of each low-pass component from the first run over --window (default: the whole run), in the
unit of the columns and relative to the first run's RMS there. Needs Debian's
python3-matplotlib (system interpreter).
"""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from isph_csv import read_csv  # noqa: E402


def lowpass_columns(cols, body):
    """The body's low-pass fx, fz, my columns (name order), by the forces.csv naming contract."""
    found = {}
    for name in cols:
        for comp in ("fx", "fz", "my"):
            if name.startswith(f"{body}_{comp}_lp") and comp not in found:
                found[comp] = name
    if len(found) != 3:
        raise SystemExit(f"compare_forces: no {body}_fx/_fz/_my low-pass columns in forces.csv "
                         f"(columns: {', '.join(cols)})")
    return [found[c] for c in ("fx", "fz", "my")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", help="LABEL=DIR (split at the last =)")
    ap.add_argument("--body", default="girder")
    ap.add_argument("--window", help="T0,T1 in s for the RMS differences")
    ap.add_argument("--out", default="forces_compared.png")
    a = ap.parse_args()
    if len(a.runs) < 2:
        raise SystemExit("compare_forces: give at least two LABEL=DIR")
    runs = []
    for spec in a.runs:
        if "=" not in spec:
            raise SystemExit(f"compare_forces: '{spec}' is not LABEL=DIR")
        label, d = spec.rsplit("=", 1)
        path = os.path.join(d, "forces.csv")
        if not os.path.isfile(path):
            raise SystemExit(f"compare_forces: {path} not found")
        runs.append((label, read_csv(path)))
    t0, t1 = -math.inf, math.inf
    if a.window:
        t0, t1 = (float(v) for v in a.window.split(","))
    names = lowpass_columns(runs[0][1], a.body)
    ref_t = runs[0][1]["time_s"]
    for label, cols in runs[1:]:
        if len(cols["time_s"]) != len(ref_t) or any(
                abs(x - y) > 1e-9 for x, y in zip(cols["time_s"], ref_t)):
            raise SystemExit(f"compare_forces: '{label}' is sampled at other times than "
                             f"'{runs[0][0]}' (compare runs with the same series_interval)")
        for name in names:
            pairs = [(x, y) for t, x, y in zip(ref_t, runs[0][1][name], cols[name])
                     if t0 <= t <= t1 and not (math.isnan(x) or math.isnan(y))]
            rms_d = math.sqrt(sum((y - x) ** 2 for x, y in pairs) / len(pairs))
            rms_r = math.sqrt(sum(x * x for x, _ in pairs) / len(pairs))
            print(f"{label} vs {runs[0][0]}: {name}: RMS difference {rms_d:.3g} "
                  f"({100 * rms_d / rms_r:.1f} % of the reference's RMS {rms_r:.3g})")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for ax, name in zip(axes, names):
        for label, cols in runs:
            ax.plot(cols["time_s"], cols[name], lw=1.0, label=label)
        ax.set_ylabel(name)
        ax.axhline(0, color="k", lw=0.5)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
