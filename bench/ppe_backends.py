#!/usr/bin/python3
"""The PPE on PETSc (KSP BiCGSTAB + hypre BoomerAMG, ppe.backend = "petsc") against isph's own
BiCGSTAB + AMG (the default), on the 2D dam break (cases/dambreak_2d.toml) at dp 0.01, 0.005
and 0.0025 m (1x, 4x and 16x the particles), from rest to --end-time, one thread each (Debian's
hypre is not threaded) and the built-in solver also on --threads. Per run, from summary.json:
steps, mean and largest PPE iterations, the PPE solve's and its preconditioner set-up's time per
step, the wall time. Writes a JSON file and prints a table. Timings are from one run on a
shared machine: compare them within this run only. Not a test.

    /usr/bin/python3 bench/ppe_backends.py [--isph-petsc build/isph_petsc] [--end-time 0.1]
        [--spacings 0.01,0.005,0.0025] [--threads 2] [--out out/ppe_backends]
        [--json bench/results/ppe-backends.json]
"""
import argparse
import json
import os
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASE = os.path.join(ROOT, "cases", "dambreak_2d.toml")


def run(isph, out, spacing, backend, threads, end_time):
    subprocess.run([isph, "run", CASE, "--out", out, "--overwrite", "--quiet", "--threads",
                    str(threads), "--set", f"particles.spacing={spacing}",
                    "--set", f"case.end_time={end_time}", "--set", "output.vtk_interval=0",
                    "--set", f'ppe.backend="{backend}"'], check=True)
    s = json.load(open(os.path.join(out, "summary.json")))
    steps = s["steps_this_process"]
    return {"spacing_m": spacing, "backend": backend, "threads": threads,
            "fluid_particles": s["particles"]["fluid"], "wall_particles": s["particles"]["wall"],
            "steps": steps,
            "ppe_mean_iterations": s["ppe"]["mean_iterations"],
            "ppe_max_iterations": s["ppe"]["max_iterations"],
            "ppe_solve_s_per_step": s["timing"]["ppe_solve_s"] / steps,
            "ppe_setup_s_per_step": s["timing"]["ppe_setup_s"] / steps,
            "wall_time_s": s["wall_time_s"],
            "build": s["build"]["git"], "petsc": s["build"]["petsc"]}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--isph-petsc", default=os.path.join(ROOT, "build", "isph_petsc"))
    p.add_argument("--end-time", type=float, default=0.1)
    p.add_argument("--spacings", default="0.01,0.005,0.0025")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", default=os.path.join(ROOT, "out", "ppe_backends"))
    p.add_argument("--json", default=os.path.join(ROOT, "bench", "results", "ppe-backends.json"))
    a = p.parse_args()
    rows = []
    for dp in [float(v) for v in a.spacings.split(",")]:
        for backend, threads in (("builtin", 1), ("petsc", 1), ("builtin", a.threads)):
            out = os.path.join(a.out, f"dp{dp:g}_{backend}_t{threads}")
            rows.append(run(a.isph_petsc, out, dp, backend, threads, a.end_time))
            r = rows[-1]
            print(f"dp {dp:g} m, {backend:7s}, {threads} thread(s): {r['steps']} steps, "
                  f"{r['ppe_mean_iterations']:.2f} iterations (max {r['ppe_max_iterations']}), "
                  f"solve {1e3 * r['ppe_solve_s_per_step']:.2f} ms/step "
                  f"(set-up {1e3 * r['ppe_setup_s_per_step']:.2f}), wall {r['wall_time_s']:.1f} s",
                  flush=True)
    os.makedirs(os.path.dirname(a.json), exist_ok=True)
    with open(a.json, "w") as f:
        json.dump({"case": os.path.relpath(CASE, ROOT), "end_time_s": a.end_time,
                   "command": "bench/ppe_backends.py", "rows": rows}, f, indent=1)
    print(f"wrote {a.json}")


if __name__ == "__main__":
    main()
