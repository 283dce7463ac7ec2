#!/usr/bin/python3
"""The girder's washout (issue 25): the founding paper's flume in 2D with the girder free on two
bearing pads (examples/nakao2011/flume_2d_washout.toml), for each girder density of --densities
and bearing friction coefficient of --frictions. Per run, from summary.json, bodies.csv and
forces.csv: when the girder left its bearings (summary.json bodies.girder.left_supports_at_s),
when it first slid (its reference point 1 mm from where it was set up), where it ended, and the
quasi-static washout criterion of the same run's load: the first time the horizontal load (raw,
and 15 Hz low-passed) exceeds mu (W - F_z), W the girder's weight (its F_z counts upward). A run whose summary.json
exists is read, not rerun. Writes a JSON file, prints a markdown table and draws the girder's
paths; not a test.

    /usr/bin/python3 bench/washout_study.py [--isph build/isph] [--densities 1200,2400]
        [--frictions 0.3,0.6] [--threads 2] [--out out/washout_study]
        [--json bench/results/washout-2d.json] [--figure docs/figures/washout_2d_paths.png]
"""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from loads_study import read_csv  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASE = os.path.join(ROOT, "examples", "nakao2011", "flume_2d_washout.toml")
GIRDER_AREA = (0.20 + 0.12) / 2 * 0.06  # m^2, the inverted trapezoid's section
G = 9.81


def run(isph, out, threads, density, friction):
    if not os.path.exists(os.path.join(out, "summary.json")):
        args = [isph, "run", CASE, "--out", out, "--overwrite", "--quiet", "--threads",
                str(threads), "--set", "output.vtk_interval=0",
                "--set", f"wall.girder.density={density}"]
        for support in ("bearing_up", "bearing_down"):
            args += ["--set", f"wall.girder.support.{support}.friction={friction}"]
        subprocess.run(args, check=True)
    s = json.load(open(os.path.join(out, "summary.json")))
    bodies = read_csv(os.path.join(out, "bodies.csv"))
    forces = read_csv(os.path.join(out, "forces.csv"))
    x0, z0 = float(bodies["girder_x_m"][0]), float(bodies["girder_z_m"][0])
    slid = next((float(t) for t, x in zip(bodies["time_s"], bodies["girder_x_m"])
                 if abs(x - x0) > 1e-3), None)
    weight = density * GIRDER_AREA * G
    criterion = next((float(t) for t, fx, fz in zip(forces["time_s"], forces["girder_fx_N_per_m"],
                                             forces["girder_fz_N_per_m"])
                      if fx > friction * (weight - fz)), None)
    criterion_lp = next((float(t) for t, fx, fz in zip(forces["time_s"],
                                                       forces["girder_fx_lp15_N_per_m"],
                                                       forces["girder_fz_lp15_N_per_m"])
                         if fx > friction * (weight - fz)), None)
    return {"density_kg_m3": density, "bearing_friction": friction,
            "weight_N_per_m": weight,
            "left_supports_at_s": s["bodies"]["girder"]["left_supports_at_s"],
            "first_slide_at_s": slid,
            "criterion_exceeded_at_s": criterion,
            "criterion_lp15_exceeded_at_s": criterion_lp,
            "final_dx_m": float(bodies["girder_x_m"][-1]) - x0,
            "final_dz_m": float(bodies["girder_z_m"][-1]) - z0,
            "final_rot_y_rad": float(bodies["girder_rot_y_rad"][-1]),
            "fx_lp15_peak_N_per_m": s["forces"]["girder"]["fx_lp15_peak_N_per_m"],
            "path": {"t": [float(v) for v in bodies["time_s"][::20]],
                     "x": [float(v) for v in bodies["girder_x_m"][::20]],
                     "z": [float(v) for v in bodies["girder_z_m"][::20]]},
            "build": s["build"]["git"]}


def fmt(v, spec):
    return "stays" if v is None else format(v, spec)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--isph", default=os.path.join(ROOT, "build", "isph"))
    p.add_argument("--densities", default="1200,2400")
    p.add_argument("--frictions", default="0.3,0.6")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", default=os.path.join(ROOT, "out", "washout_study"))
    p.add_argument("--json", default=os.path.join(ROOT, "bench", "results", "washout-2d.json"))
    p.add_argument("--figure", default=os.path.join(ROOT, "docs", "figures",
                                                    "washout_2d_paths.png"))
    a = p.parse_args()
    runs = []
    for density in [float(d) for d in a.densities.split(",")]:
        for friction in [float(m) for m in a.frictions.split(",")]:
            out = os.path.join(a.out, f"rho{density:g}_mu{friction:g}")
            runs.append(run(a.isph, out, a.threads, density, friction))
    os.makedirs(os.path.dirname(a.json), exist_ok=True)
    with open(a.json, "w") as f:
        json.dump({"case": os.path.relpath(CASE, ROOT), "runs": runs}, f, indent=1)
    print("| density kg/m^3 | bearing mu | W N/m | mu (W - F_z) first exceeded, raw / 15 Hz, s | "
          "first slide (1 mm) s | left bearings s | final dx m | final rot rad |")
    print("|---|---|---|---|---|---|---|---|")
    for r in runs:
        print(f"| {r['density_kg_m3']:g} | {r['bearing_friction']:g} | "
              f"{r['weight_N_per_m']:.1f} | {fmt(r['criterion_exceeded_at_s'], '.3f')} / "
              f"{fmt(r['criterion_lp15_exceeded_at_s'], '.3f')} | "
              f"{fmt(r['first_slide_at_s'], '.3f')} | {fmt(r['left_supports_at_s'], '.3f')} | "
              f"{r['final_dx_m']:.3f} | {r['final_rot_y_rad']:.2f} |")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(8, 3.2))
    for r in runs:
        ax.plot(r["path"]["x"], r["path"]["z"],
                label=f"rho {r['density_kg_m3']:g}, mu {r['bearing_friction']:g}")
    ax.set_xlabel("x of the girder's centroid (m)")
    ax.set_ylabel("z (m)")
    ax.set_title("Girder paths, 2D flume, 0-4 s")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.figure, dpi=120)


if __name__ == "__main__":
    main()
