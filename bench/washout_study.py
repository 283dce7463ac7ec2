#!/usr/bin/python3
"""The girder's washout (issue 25): the founding paper's flume with the girder free on its
bearing pads, in 2D (examples/nakao2011/flume_2d_washout.toml, two pads) or 3D
(--dimensions 3: flume_3d_washout.toml, dp 0.02 m, four pads, run to --end-time), for each
girder density of --densities and bearing friction coefficient of --frictions. Per run, from
summary.json, bodies.csv and forces.csv: when the girder left its bearings (summary.json
bodies.girder.left_supports_at_s), when it first slid (its reference point 1 mm from where it
was set up), where it ended, and the quasi-static washout criterion of the same run's load: the
first time the horizontal load (raw, and 15 Hz low-passed) exceeds mu (W - F_z), W the girder's
weight (its F_z counts upward). A run whose summary.json exists is read, not rerun. Writes a
JSON file, prints a markdown table and draws the girder's paths; not a test.

    /usr/bin/python3 bench/washout_study.py [--dimensions 2] [--isph build/isph]
        [--densities 1200,2400] [--frictions 0.3,0.6] [--threads 2] [--end-time T]
        [--out out/washout_study] [--json bench/results/washout-2d.json]
        [--figure docs/figures/washout_2d_paths.png]
"""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from loads_study import read_csv  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GIRDER_AREA = (0.20 + 0.12) / 2 * 0.06  # m^2, the inverted trapezoid's section
G = 9.81
# Per dimension: the case, the girder's bearing pads, its volume per unit of the force's
# measure (2D: per metre of width; 3D: the extruded span 0.005-0.495 m) and the force unit.
SETUPS = {
    2: {"case": os.path.join(ROOT, "examples", "nakao2011", "flume_2d_washout.toml"),
        "supports": ("bearing_up", "bearing_down"), "volume": GIRDER_AREA, "unit": "N_per_m"},
    3: {"case": os.path.join(ROOT, "examples", "nakao2011", "flume_3d_washout.toml"),
        "supports": ("up_left", "down_left", "up_right", "down_right"),
        "volume": GIRDER_AREA * 0.49, "unit": "N"},
}


def run(isph, out, threads, density, friction, dims, end_time):
    setup = SETUPS[dims]
    if not os.path.exists(os.path.join(out, "summary.json")):
        args = [isph, "run", setup["case"], "--out", out, "--overwrite", "--quiet", "--threads",
                str(threads), "--set", "output.vtk_interval=0",
                "--set", f"wall.girder.density={density}"]
        if end_time is not None:
            args += ["--set", f"case.end_time={end_time}"]
        for support in setup["supports"]:
            args += ["--set", f"wall.girder.support.{support}.friction={friction}"]
        subprocess.run(args, check=True)
    s = json.load(open(os.path.join(out, "summary.json")))
    bodies = read_csv(os.path.join(out, "bodies.csv"))
    forces = read_csv(os.path.join(out, "forces.csv"))
    x0, z0 = float(bodies["girder_x_m"][0]), float(bodies["girder_z_m"][0])
    slid = next((float(t) for t, x in zip(bodies["time_s"], bodies["girder_x_m"])
                 if abs(x - x0) > 1e-3), None)
    u = setup["unit"]
    weight = density * setup["volume"] * G
    criterion = next((float(t) for t, fx, fz in zip(forces["time_s"], forces[f"girder_fx_{u}"],
                                             forces[f"girder_fz_{u}"])
                      if fx > friction * (weight - fz)), None)
    criterion_lp = next((float(t) for t, fx, fz in zip(forces["time_s"],
                                                       forces[f"girder_fx_lp15_{u}"],
                                                       forces[f"girder_fz_lp15_{u}"])
                         if fx > friction * (weight - fz)), None)
    extra = {}
    if dims == 3:
        extra = {"final_dy_m": float(bodies["girder_y_m"][-1]) - float(bodies["girder_y_m"][0]),
                 "final_qw": float(bodies["girder_qw"][-1]),
                 "status": s["status"],
                 "max_fluid_particles_leaked": s["walls"]["max_fluid_particles_leaked"],
                 "wall_time_s": s["wall_time_s"]}
    return {"density_kg_m3": density, "bearing_friction": friction,
            "end_time_s": s["end_time"], f"weight_{u}": weight, **extra,
            "left_supports_at_s": s["bodies"]["girder"]["left_supports_at_s"],
            "first_slide_at_s": slid,
            "criterion_exceeded_at_s": criterion,
            "criterion_lp15_exceeded_at_s": criterion_lp,
            "final_dx_m": float(bodies["girder_x_m"][-1]) - x0,
            "final_dz_m": float(bodies["girder_z_m"][-1]) - z0,
            "final_rot_y_rad": float(bodies["girder_rot_y_rad"][-1]),
            f"fx_lp15_peak_{u}": s["forces"]["girder"][f"fx_lp15_peak_{u}"],
            "path": {"t": [float(v) for v in bodies["time_s"][::20]],
                     "x": [float(v) for v in bodies["girder_x_m"][::20]],
                     "z": [float(v) for v in bodies["girder_z_m"][::20]]},
            "build": s["build"]["git"]}


def fmt(v, spec):
    return "stays" if v is None else format(v, spec)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dimensions", type=int, choices=(2, 3), default=2)
    p.add_argument("--end-time", type=float, default=None,
                   help="s, case.end_time of the runs (default: the case's)")
    p.add_argument("--isph", default=os.path.join(ROOT, "build", "isph"))
    p.add_argument("--densities", default="1200,2400")
    p.add_argument("--frictions", default="0.3,0.6")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", default=None, help="default out/washout_study (3D: _3d)")
    p.add_argument("--json", default=None,
                   help="default bench/results/washout-2d.json (3D: washout-3d.json)")
    p.add_argument("--figure", default=None,
                   help="default docs/figures/washout_2d_paths.png (3D: _3d_)")
    a = p.parse_args()
    d = a.dimensions
    a.out = a.out or os.path.join(ROOT, "out", "washout_study" + ("_3d" if d == 3 else ""))
    a.json = a.json or os.path.join(ROOT, "bench", "results", f"washout-{d}d.json")
    a.figure = a.figure or os.path.join(ROOT, "docs", "figures", f"washout_{d}d_paths.png")
    u = SETUPS[d]["unit"]
    runs = []
    for density in [float(v) for v in a.densities.split(",")]:
        for friction in [float(m) for m in a.frictions.split(",")]:
            out = os.path.join(a.out, f"rho{density:g}_mu{friction:g}")
            runs.append(run(a.isph, out, a.threads, density, friction, d, a.end_time))
    os.makedirs(os.path.dirname(a.json), exist_ok=True)
    with open(a.json, "w") as f:
        json.dump({"case": os.path.relpath(SETUPS[d]["case"], ROOT), "end_time_s": a.end_time,
                   "runs": runs}, f, indent=1)
    print(f"| density kg/m^3 | bearing mu | W {u.replace('_', ' ')} | mu (W - F_z) first "
          "exceeded, raw / 15 Hz, s | first slide (1 mm) s | left bearings s | final dx m | "
          "final rot rad |")
    print("|---|---|---|---|---|---|---|---|")
    for r in runs:
        print(f"| {r['density_kg_m3']:g} | {r['bearing_friction']:g} | "
              f"{r['weight_' + u]:.1f} | {fmt(r['criterion_exceeded_at_s'], '.3f')} / "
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
    ax.set_title(f"Girder paths, {d}D flume" + (" (its reference point's x and z)" if d == 3 else
                                                 ", 0-4 s"))
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.figure, dpi=120)


if __name__ == "__main__":
    main()
