#!/usr/bin/python3
"""Convergence and scatter of the founding paper's flume loads (issue 24, item 5).

Runs examples/nakao2011/flume_2d.toml (or --case) at several spacings, each as an ensemble of
members whose initial positions are perturbed by 1e-3 dp ([particles] position_jitter, a seed
per member), and optionally at several CFL numbers. Per run it reads summary.json and forces.csv:

- U: the mean front speed at the first gauge (summary gauges.<G>.mean_front_speed_m_s, the
  arrival of `arrival_depth` of water), m/s, and by the front rule
  (front_mean_front_speed_m_s);
- Fx, Fz: the filtered (15 Hz) peaks of the girder's force, and the raw F_x peak;
- I: the impulse of F_x over the first impact, the integral of the raw F_x over the 0.3 s after
  first contact, N s (2D: per metre); first contact = the first sample at which the 15 Hz
  F_x reaches 10 % of its peak (a splash droplet touches the girder long before the bore), and
  the guard part's share of the same integral.

It writes every run's figures and, per (spacing, cfl), their mean and standard deviation to
a JSON file (default bench/results/<date>-<commit>-loads.json) and prints a table. A member
whose summary.json exists is read, not rerun, so the study can be resumed; a run longer than
--piece-hours is split into pieces through checkpoints (--restart). Not a test: nothing
passes or fails. Figures: docs/validation.md, "The flume's loads".

    /usr/bin/python3 bench/loads_study.py [--isph build/isph] [--spacings 0.01,0.005,0.0025]
        [--members 5] [--cfl 0.2] [--jobs 2] [--threads 1] [--out out/loads_study]
        [--end-time 4.0] [--set KEY=VALUE ...] [--json FILE]
"""
import argparse
import datetime
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def read_csv(path):
    rows = [line for line in open(path) if not line.startswith("#")]
    return np.genfromtxt(rows, delimiter=",", names=True)


def impulse_after_contact(forces, column, filtered, window, share=0.1):
    """Integral of the raw `column` over `window` seconds from the first contact of the bore:
    the first row where the low-passed force reaches `share` of its peak (a splash droplet
    touching the girder earlier gives a non-zero raw force long before the bore does)."""
    t, f, lp = forces["time_s"], forces[column], forces[filtered]
    peak = np.max(np.abs(lp))
    if not peak > 0:
        return None, None
    t0 = t[np.nonzero(np.abs(lp) >= share * peak)[0][0]]
    keep = (t >= t0) & (t <= t0 + window)
    return float(np.trapz(f[keep], t[keep])), float(t0)


def run_member(isph, case, out, spacing, cfl, seed, threads, end_time, extra, piece_hours):
    """Run one member (resumable); returns its figures or a dict with 'error'."""
    summary = os.path.join(out, "summary.json")
    if not os.path.exists(summary):
        args = [isph, "run", case, "--out", out, "--threads", str(threads), "--quiet",
                "--set", f"particles.spacing={spacing}", "--set", f"time.cfl={cfl}",
                "--set", "particles.position_jitter=0.001", "--set", f"particles.jitter_seed={seed}",
                "--set", f"case.end_time={end_time}", "--set", "output.vtk_interval=0",
                "--set", f"output.checkpoint_wall_interval={piece_hours * 3600:g}"]
        for s in extra:
            args += ["--set", s]
        latest = os.path.join(out, "checkpoints", "latest")
        if os.path.exists(latest):
            args += ["--restart", latest]
        else:
            args += ["--overwrite"]  # a member killed before its first checkpoint runs afresh
        start = time.time()
        r = subprocess.run(args, capture_output=True, text=True)
        if r.returncode != 0:
            return {"error": f"exit {r.returncode}: {r.stderr.strip().splitlines()[-1:]}",
                    "wall_s": time.time() - start}
    s = json.load(open(summary))
    if s.get("status") != "completed":  # an aborted member's record is shorter: not averaged
        return {"error": f"status {s.get('status')}: {s.get('status_reason', '')}",
                "end_time_s": s.get("end_time")}
    g = next(iter(s["gauges"].values()))
    name, f = next(iter(s["forces"].items()))
    forces = read_csv(os.path.join(out, "forces.csv"))
    unit = "N_per_m" if s["dimensions"] == 2 else "N"
    lp = [k for k in f if k.startswith("fx_lp") and k.endswith(f"_peak_{unit}")][0]
    lp_column = f"{name}_{lp.replace('_peak', '')}"
    impulse, contact = impulse_after_contact(forces, f"{name}_fx_{unit}", lp_column, 0.3)
    guard, _ = impulse_after_contact(forces, f"{name}_fx_guard_{unit}", lp_column, 0.3)
    return {
        "spacing_m": spacing, "cfl": cfl, "seed": seed,
        "front_speed_m_s": g["mean_front_speed_m_s"],
        "front_rule_speed_m_s": g.get("front_mean_front_speed_m_s"),
        "fx_lp_peak": f[lp], "fz_lp_peak": f[lp.replace("fx_", "fz_")],
        "fx_raw_peak": f[f"fx_peak_{unit}"],
        "fx_impulse_0p3s": impulse, "fx_guard_impulse_0p3s": guard, "first_contact_s": contact,
        "steps": s["steps"], "wall_time_s": s["wall_time_s"],
        "ppe_mean_iterations": s["ppe"]["mean_iterations"],
    }


def stats(rows, key):
    v = np.array([r[key] for r in rows if r.get(key) is not None], float)
    if len(v) == 0:
        return None
    return {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if len(v) > 1 else None,
            "n": int(len(v))}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--isph", default=os.path.join(ROOT, "build", "isph"))
    ap.add_argument("--case", default=os.path.join(ROOT, "examples", "nakao2011", "flume_2d.toml"))
    ap.add_argument("--spacings", default="0.01,0.005,0.0025")
    ap.add_argument("--members", type=int, default=5)
    ap.add_argument("--cfl", default="0.2")
    ap.add_argument("--jobs", type=int, default=2, help="runs at once")
    ap.add_argument("--threads", type=int, default=1, help="threads per run")
    ap.add_argument("--end-time", type=float, default=4.0)
    ap.add_argument("--piece-hours", type=float, default=2.0,
                    help="checkpoint every this many wall hours, so a run can be resumed")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "loads_study"))
    ap.add_argument("--set", action="append", default=[], help="extra case overrides")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    spacings = [float(x) for x in a.spacings.split(",")]
    cfls = [float(x) for x in a.cfl.split(",")]
    tasks = []
    for dp in spacings:
        for cfl in cfls:
            for seed in range(1, a.members + 1):
                out = os.path.join(a.out, f"dp{dp:g}_cfl{cfl:g}_seed{seed}")
                tasks.append((dp, cfl, seed, out))
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        results = list(pool.map(lambda t: (t, run_member(a.isph, a.case, t[3], t[0], t[1], t[2],
                                                          a.threads, a.end_time, a.set,
                                                          a.piece_hours)), tasks))
    runs = []
    for (dp, cfl, seed, out), r in results:
        r.update({"spacing_m": dp, "cfl": cfl, "seed": seed, "folder": os.path.relpath(out, ROOT)})
        runs.append(r)
    keys = ["front_speed_m_s", "front_rule_speed_m_s", "fx_lp_peak", "fz_lp_peak", "fx_raw_peak",
            "fx_impulse_0p3s", "fx_guard_impulse_0p3s"]
    groups = []
    print(f"{'dp':>7} {'cfl':>5} {'n':>2}  " + "  ".join(f"{k:>22}" for k in keys))
    for dp in spacings:
        for cfl in cfls:
            ok = [r for r in runs if r["spacing_m"] == dp and r["cfl"] == cfl and "error" not in r]
            failed = [r for r in runs if r["spacing_m"] == dp and r["cfl"] == cfl and "error" in r]
            g = {"spacing_m": dp, "cfl": cfl, "members": len(ok), "failed": len(failed)}
            cells = []
            for k in keys:
                st = stats(ok, k)
                g[k] = st
                cells.append("-" if st is None else
                             f"{st['mean']:.4g} +- {st['std']:.2g}" if st["std"] is not None else
                             f"{st['mean']:.4g}")
            groups.append(g)
            print(f"{dp:>7g} {cfl:>5g} {len(ok):>2}  " + "  ".join(f"{c:>22}" for c in cells))
    commit = subprocess.run(["git", "-C", ROOT, "describe", "--always", "--dirty"],
                            capture_output=True, text=True).stdout.strip()
    path = a.json or os.path.join(ROOT, "bench", "results",
                                  f"{datetime.date.today().isoformat()}-{commit}-loads.json")
    # The binary's own version (the tree it was built from), which may differ from the
    # checkout's commit when the study runs a copied binary.
    version = subprocess.run([a.isph, "--version"], capture_output=True, text=True).stdout.strip()
    json.dump({"case": os.path.relpath(a.case, ROOT), "commit": commit, "isph_version": version,
               "overrides": a.set,
               "end_time_s": a.end_time, "threads_per_run": a.threads, "jobs": a.jobs,
               "groups": groups, "runs": runs}, open(path, "w"), indent=1)
    print(f"written {path}")


if __name__ == "__main__":
    sys.exit(main())
