#!/usr/bin/python3
"""Time step against accuracy on issue 4's headline dam break (1 m x 2 m column, 4 m x 3 m tank).

Runs bench/cases/dambreak_headline_2d.toml over 0-1 s at several `time.cfl` values (the adaptive
step dt = cfl h / u_max) and prints, per run: steps, wall time, mean PPE iterations, the largest
deviation of the fluid volume from its start, the surge front against Martin & Moyce 1952
(n^2 = 2, the column's own aspect ratio; refdata README: worst relative error of Z = x / a over
the tabulated range up to t = 0.7 s, without and with the best constant time shift <= 0.09 s,
i.e. Delta T <= 0.4), and the far-wall probe P_bottom (10 ms moving average: its peak and its
rms difference from the first run's over 0.5-1 s). With --json FILE the rows are also written
there. Not a test: nothing passes or fails. Its figures are in docs/benchmarks.md, section
"Time step".

    /usr/bin/python3 bench/timestep_study.py [--isph build/isph] [--cfl 0.2,0.45,0.6,0.8,1.0]
        [--spacing 0.01] [--threads 2] [--out DIR] [--set KEY=VALUE ...] [--json FILE]

A run that aborts (e.g. speed_out_of_range) is reported with its exit status and message.
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench import series_accuracy  # noqa: E402  the harness's volume-deviation figure, not a second one

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REFDATA = os.path.join(ROOT, "validation", "data", "martin_moyce_1952",
                       "ocellaris_mm1952_surge_front.csv")
G = 9.81
A = 1.0  # column width (m) of the headline case


def read_csv(path):
    rows = [line for line in open(path) if not line.startswith("#")]
    return np.genfromtxt(rows, delimiter=",", names=True)


def front_errors(t, front):
    """Worst relative error of Z = x / a against Martin & Moyce (0.06 s < t <= 0.7 s): without
    a time shift, and the best over shifts 0-0.09 s with that shift."""
    mm = np.genfromtxt(REFDATA, delimiter=",", skip_header=1)
    tm, zm = mm[:, 0] / np.sqrt(2 * G / A), mm[:, 1]
    keep = (tm > 0.06) & (tm <= 0.7)
    tm, zm = tm[keep], zm[keep]

    def worst(shift):
        return float(np.max(np.abs(np.interp(tm - shift, t, front) / A - zm) / zm))

    best = min((worst(s), s) for s in np.arange(0.0, 0.09 + 1e-12, 0.0025))
    return worst(0.0), best[0], float(best[1])


def smoothed_probe(path, column="P_bottom_Pa"):
    p = read_csv(path)
    t, v = p["time_s"], np.nan_to_num(p[column])
    w = max(1, int(round(0.01 / np.median(np.diff(t)))))
    return t, np.convolve(v, np.ones(w) / w, mode="same")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--isph", default=os.path.join(ROOT, "build", "isph"))
    ap.add_argument("--cfl", default="0.2,0.45,0.6,0.8,1.0", help="comma-separated, each in (0, 1]")
    ap.add_argument("--spacing", type=float, default=0.01, help="particle spacing dp (m)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "timestep_study"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="further case overrides for every run")
    ap.add_argument("--json", metavar="FILE")
    a = ap.parse_args()
    try:
        cfls = [float(c) for c in a.cfl.split(",")]
    except ValueError:
        ap.error(f"--cfl: expected comma-separated numbers, got '{a.cfl}'")
    if a.threads < 1:
        ap.error(f"--threads must be >= 1, got {a.threads}")
    if not a.spacing > 0:
        ap.error(f"--spacing must be > 0 (m), got {a.spacing}")
    if any(not 0 < c <= 1 for c in cfls):
        ap.error(f"--cfl: each value must lie in (0, 1] (the case key time.cfl's range), got {a.cfl}")
    if not os.path.exists(REFDATA):
        sys.exit(f"timestep_study: reference data missing: {REFDATA}")
    case = os.path.join(ROOT, "bench", "cases", "dambreak_headline_2d.toml")
    rows, first_probe, build = [], None, None
    for c in cfls:
        out = os.path.join(a.out, f"cfl{c:g}")
        cmd = [a.isph, "run", case, "--out", out, "--threads", str(a.threads), "--quiet", "--overwrite",
               "--set", "case.end_time=1.0", "--set", f"time.cfl={c:g}",
               "--set", f"particles.spacing={a.spacing:g}", "--set", "output.vtk_interval=0"]
        for kv in a.set:
            cmd += ["--set", kv]
        p = subprocess.run(cmd, capture_output=True, text=True)
        row = {"cfl": c, "exit_status": p.returncode}
        if p.returncode != 0:
            row["message"] = (p.stderr.strip().splitlines() or ["(no message)"])[-1]
            rows.append(row)
            print(f"cfl {c:g}: exit status {p.returncode}: {row['message']}", flush=True)
            continue
        s = json.load(open(os.path.join(out, "summary.json")))
        build = build or s.get("build")
        se = read_csv(os.path.join(out, "series.csv"))
        vol = series_accuracy(os.path.join(out, "series.csv"))
        unshifted, best, shift = front_errors(se["time_s"], se["front_x_m"])
        tp, pp = smoothed_probe(os.path.join(out, "probes.csv"))
        kp = int(np.argmax(pp))
        row.update({
            "steps": s["steps"], "wall_time_s": s["wall_time_s"],
            "ppe_mean_iterations": s["ppe"]["mean_iterations"],
            **vol,
            "front_worst_error_unshifted": unshifted, "front_worst_error_best_shift": best,
            "front_best_shift_s": shift,
            "probe_peak_kPa": float(pp[kp]) / 1000, "probe_peak_time_s": float(tp[kp]),
        })
        if first_probe is None:
            first_probe = (c, tp, pp)
        else:
            tt = np.linspace(0.5, 1.0, 501)
            row["probe_rms_difference_kPa"] = float(np.sqrt(np.mean(
                (np.interp(tt, tp, pp) - np.interp(tt, first_probe[1], first_probe[2])) ** 2))) / 1000
        rows.append(row)
        print(f"cfl {c:g}: {row['steps']} steps, {row['wall_time_s']:.1f} s wall, "
              f"{row['ppe_mean_iterations']:.2f} PPE iterations, volume {row['volume_max_deviation_percent']:+.2f} % "
              f"at {row['volume_max_deviation_time_s']:.2f} s, front error {unshifted:.3f} "
              f"({best:.3f} shifted {shift:.4f} s), P_bottom peak {row['probe_peak_kPa']:.1f} kPa "
              f"at {row['probe_peak_time_s']:.3f} s"
              + (f", rms difference from cfl {first_probe[0]:g}: {row['probe_rms_difference_kPa']:.1f} kPa"
                 if "probe_rms_difference_kPa" in row else ""), flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"build": build, "spacing_m": a.spacing, "threads": a.threads,
                       "omp_environment": {k: v for k, v in os.environ.items() if k.startswith(("OMP_", "GOMP_"))},
                       "overrides": a.set, "runs": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
