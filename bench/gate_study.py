#!/usr/bin/python3
"""The gate's opening against the instant release (issue 25): the founding paper's flume in 2D
(examples/nakao2011/flume_2d.toml, instant release) and examples/nakao2011/flume_2d_gate.toml
with the gate lifted at each of --speeds m/s by 0.4 m. Per run, from summary.json and
forces.csv of the girder: the mean front speed at G1 (arrival of 5 mm of water, and by the
front rule), the 15 Hz filtered F_x and F_z peaks, the raw F_x peak and the F_x impulse over the
0.3 s after first contact (the definitions of bench/loads_study.py). A run whose summary.json
exists is read, not rerun. Writes a JSON file and prints a markdown table; not a test.

    /usr/bin/python3 bench/gate_study.py [--isph build/isph] [--speeds 1,2,4] [--threads 2]
        [--out out/gate_study] [--json bench/results/flume2d-gate.json]
"""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from loads_study import impulse_after_contact, read_csv  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(isph, case, out, threads, extra):
    if not os.path.exists(os.path.join(out, "summary.json")):
        args = [isph, "run", case, "--out", out, "--overwrite", "--quiet", "--threads",
                str(threads), "--set", "output.vtk_interval=0"]
        for s in extra:
            args += ["--set", s]
        subprocess.run(args, check=True)
    s = json.load(open(os.path.join(out, "summary.json")))
    g = s["gauges"]["G1"]
    f = s["forces"]["girder"]
    forces = read_csv(os.path.join(out, "forces.csv"))
    impulse, contact = impulse_after_contact(forces, "girder_fx_N_per_m",
                                             "girder_fx_lp15_N_per_m", 0.3)
    return {"front_speed_m_s": g["mean_front_speed_m_s"],
            "front_rule_speed_m_s": g["front_mean_front_speed_m_s"],
            "fx_lp_peak": f["fx_lp15_peak_N_per_m"], "fz_lp_peak": f["fz_lp15_peak_N_per_m"],
            "fx_raw_peak": f["fx_peak_N_per_m"], "fx_impulse_0p3s": impulse,
            "first_contact_s": contact, "status": s["status"],
            "leaked": s["walls"]["max_fluid_particles_leaked"],
            "isph_version": s["build"]["git"]}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--isph", default=os.path.join(ROOT, "build", "isph"))
    p.add_argument("--speeds", default="1,2,4")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", default=os.path.join(ROOT, "out", "gate_study"))
    p.add_argument("--json", default=os.path.join(ROOT, "bench", "results", "flume2d-gate.json"))
    a = p.parse_args()
    rows = {"instant": run(a.isph, os.path.join(ROOT, "examples/nakao2011/flume_2d.toml"),
                           os.path.join(a.out, "instant"), a.threads, [])}
    for v in [float(x) for x in a.speeds.split(",")]:
        rows[f"{v:g} m/s"] = run(
            a.isph, os.path.join(ROOT, "examples/nakao2011/flume_2d_gate.toml"),
            os.path.join(a.out, f"v{v:g}"), a.threads,
            [f"wall.gate.motion_velocity=[0, {v:g}]", f"wall.gate.motion_end={0.4 / v:.9g}"])
    with open(a.json, "w") as out:
        json.dump({"case": "examples/nakao2011/flume_2d.toml, flume_2d_gate.toml (dp 0.01 m)",
                   "runs": rows}, out, indent=1)
    base = rows["instant"]
    print("| release | U at G1 (5 mm) m/s | U front rule m/s | F_x lp15 peak N/m | F_z lp15 peak N/m "
          "| F_x raw peak N/m | F_x impulse 0.3 s N s/m | first contact s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, r in rows.items():
        rel = "" if name == "instant" else f" ({100 * (r['fx_lp_peak'] / base['fx_lp_peak'] - 1):+.1f} %)"
        relz = "" if name == "instant" else f" ({100 * (r['fz_lp_peak'] / base['fz_lp_peak'] - 1):+.1f} %)"
        print(f"| {name} | {r['front_speed_m_s']:.3f} | {r['front_rule_speed_m_s']:.3f} | "
              f"{r['fx_lp_peak']:.1f}{rel} | {r['fz_lp_peak']:.1f}{relz} | {r['fx_raw_peak']:.1f} | "
              f"{r['fx_impulse_0p3s']:.2f} | {r['first_contact_s']:.3f} |")


if __name__ == "__main__":
    main()
