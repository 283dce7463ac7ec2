#!/usr/bin/python3
"""Wall pressure of the Buchner (2002) / Zhou et al. (1999) dam break against the measured
P1 and P2 (issue 24, item 6): validation/cases/buchner2002_2d.toml at H/dp = 60 (dp 0.01 m)
and 120 (dp 0.005 m).

Per run, in T = t sqrt(g/H) and p / (rho g H): the mean of P1 over 3 <= T <= 5 against the
measured mean there, the rise of P1 (first T at which its 5 ms moving average reaches 0.25)
against the measured rise (the same crossing of the digitised record), P2's peak, and a
figure of both sensors with the measured records (docs/figures/buchner_p1_p2.png). Writes
the figures to a JSON file (default bench/results/<date>-<commit>-buchner.json). Not a test.

    /usr/bin/python3 bench/buchner.py [--isph build/isph] [--spacings 0.01,0.005]
        [--threads 2] [--out out/buchner] [--json FILE] [--plot FILE]
"""
import argparse
import datetime
import json
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "validation", "data", "buchner_2002_zhou_1999")
CASE = os.path.join(ROOT, "validation", "cases", "buchner2002_2d.toml")
H, G, RHO = 0.6, 9.81, 1000.0


def read_csv(path):
    rows = [line for line in open(path) if not line.startswith("#")]
    return np.genfromtxt(rows, delimiter=",", names=True)


def measured(sensor):
    d = np.genfromtxt(os.path.join(DATA, f"trixiparticles_exp_pressure_sensor_{sensor}.csv"),
                      delimiter=",", names=True)
    order = np.argsort(d["time"])
    return d["time"][order], d[sensor][order]


def rise(T, p, level=0.25):
    above = np.nonzero(p >= level)[0]
    if len(above) == 0:
        return None
    k = above[0]
    if k == 0:
        return float(T[0])
    w = (level - p[k - 1]) / (p[k] - p[k - 1])
    return float(T[k - 1] + w * (T[k] - T[k - 1]))


def window_mean(T, p, lo, hi):
    """Time mean over [lo, hi] of a record sampled unevenly (trapezoid on the samples)."""
    keep = (T >= lo) & (T <= hi)
    t, v = T[keep], p[keep]
    return float(np.trapz(v, t) / (t[-1] - t[0]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--isph", default=os.path.join(ROOT, "build", "isph"))
    ap.add_argument("--spacings", default="0.01,0.005")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "buchner"))
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--json", default=None)
    ap.add_argument("--plot", default=os.path.join(ROOT, "docs", "figures", "buchner_p1_p2.png"))
    a = ap.parse_args()
    Tm1, Pm1 = measured("P1")
    Tm2, Pm2 = measured("P2")
    ref = {"P1_mean_3_5": window_mean(Tm1, Pm1, 3.0, 5.0), "P1_rise_T": rise(Tm1, Pm1),
           "P2_peak": float(Pm2.max())}
    runs = []
    for dp in [float(x) for x in a.spacings.split(",")]:
        out = os.path.join(a.out, f"dp{dp:g}")
        if not os.path.exists(os.path.join(out, "summary.json")):
            args = [a.isph, "run", CASE, "--out", out, "--threads", str(a.threads), "--quiet", "--overwrite",
                    "--set", f"particles.spacing={dp}", "--set", "output.vtk_interval=0.1"]
            for s in a.set:
                args += ["--set", s]
            r = subprocess.run(args, capture_output=True, text=True)
            if r.returncode != 0:
                runs.append({"spacing_m": dp, "error": r.stderr.strip().splitlines()[-1:]})
                continue
        p = read_csv(os.path.join(out, "probes.csv"))
        T = p["time_s"] * np.sqrt(G / H)
        w = max(1, int(round(0.005 / np.median(np.diff(p["time_s"])))))
        kernel = np.ones(w) / w
        p1 = np.convolve(np.nan_to_num(p["P1_Pa"]), kernel, mode="same") / (RHO * G * H)
        p2 = np.convolve(np.nan_to_num(p["P2_Pa"]), kernel, mode="same") / (RHO * G * H)
        s = json.load(open(os.path.join(out, "summary.json")))
        runs.append({"spacing_m": dp, "H_over_dp": H / dp,
                     "P1_mean_3_5": window_mean(T, p1, 3.0, 5.0), "P1_rise_T": rise(T, p1),
                     "P1_peak": float(p1.max()), "P2_peak": float(p2.max()),
                     "steps": s["steps"], "wall_time_s": s["wall_time_s"],
                     "folder": os.path.relpath(out, ROOT), "T": T, "p1": p1, "p2": p2})
    for r in runs:
        if "error" in r:
            print(f"dp {r['spacing_m']:g}: {r['error']}")
            continue
        print(f"H/dp {r['H_over_dp']:.0f}: P1 mean(3-5) {r['P1_mean_3_5']:.3f} (measured "
              f"{ref['P1_mean_3_5']:.3f}, {100 * (r['P1_mean_3_5'] / ref['P1_mean_3_5'] - 1):+.1f} %), "
              f"rise T {r['P1_rise_T']} (measured {ref['P1_rise_T']:.3f}), P2 peak "
              f"{r['P2_peak']:.3f} (measured {ref['P2_peak']:.3f}), {r['wall_time_s']:.0f} s")
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        ax[0].plot(Tm1, Pm1, "k.", ms=3, label="Buchner 2002 (digitised)")
        ax[1].plot(Tm2, Pm2, "k.", ms=3, label="Buchner 2002 (digitised)")
        for r in runs:
            if "error" in r:
                continue
            lab = f"isph H/dp = {r['H_over_dp']:.0f} (5 ms average)"
            ax[0].plot(r["T"], r["p1"], lw=0.8, label=lab)
            ax[1].plot(r["T"], r["p2"], lw=0.8, label=lab)
        for k, name in enumerate(["P1 (z = 0.16 m)", "P2 (z = 0.584 m)"]):
            ax[k].set_ylabel(f"{name}: p / (rho g H)")
            ax[k].legend(fontsize=7)
            ax[k].set_xlim(1.5, 6.5)
            ax[k].grid(alpha=0.3)
        ax[1].set_xlabel("T = t sqrt(g / H)")
        fig.tight_layout()
        fig.savefig(a.plot, dpi=110)
        print(f"figure {a.plot}")
    commit = subprocess.run(["git", "-C", ROOT, "describe", "--always", "--dirty"],
                            capture_output=True, text=True).stdout.strip()
    path = a.json or os.path.join(ROOT, "bench", "results",
                                  f"{datetime.date.today().isoformat()}-{commit}-buchner.json")
    for r in runs:
        for k in ("T", "p1", "p2"):
            r.pop(k, None)
    json.dump({"commit": commit, "overrides": a.set, "measured": ref, "runs": runs},
              open(path, "w"), indent=1)
    print(f"written {path}")


if __name__ == "__main__":
    sys.exit(main())
