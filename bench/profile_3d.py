#!/usr/bin/python3
"""3D profile of isph's step by phase (issue 29). Python standard library only; never part of the
test suite: it measures, nothing passes or fails.

For each size of the 3D dam break (bench/cases/dambreak_small_3d.toml at the spacing that gives
about 0.13 M, 1 M and 4 M fluid + wall particles) it

1. runs each binary from rest to --flow-time with a checkpoint there (kept in --work per build,
   by its version string, and reused when present: a checkpoint holds the kept AMG hierarchy,
   which the restart reuses for up to ppe.amg_reuse_steps solves, so each build must start from
   its own),
2. restarts from that checkpoint for --steps steps ("in flow") on each of --threads, and with
   --baseline BINARY also restarts that binary from its checkpoint, alternating with this one,
   so that speed ratios come from one invocation; and runs the first --steps steps from rest
   ("from rest", the first thread count),

and from each restarted or short run's summary.json takes the phase times, the work counts of
the steps (timing.work_per_step) and the PPE matrix traffic; the peak resident memory of the
process comes from /usr/bin/time -v (else os.wait4). For each phase it counts the bytes the
phase must move at least (the model below) and their ratio to the phase's time, which is a lower
bound of the bandwidth it achieves, to be read against the STREAM-like probe of the same
invocation (bench/stream_triad.cpp).

The traffic model (bytes per step; N = fluid + wall particles, Nf fluid, Nw wall, Ef / Em the
entries of the fluid / marker neighbour lists, nnz / U the PPE matrix's entries / rows): every
array a phase needs is read once and every array it produces written once; the data of a
particle's neighbours are taken as found in cache (the particles are sorted by cell). A list
entry is 4 bytes, a list offset 8, a vector 24, a scalar 8, a flag 1.

  neighbor_search       read x (24 N) and the markers (24 Nw); permute the fluid state
                        (106 bytes per fluid particle, read and written); write both lists
                        (4 (Ef + Em) + 8 N)
  density_free_surface  read the fluid list (4 Ef + 8 Nf), x and m (32 N); write rho, flag (9 Nf)
  marker_interpolation  twice: read the marker list (4 Em + 8 Nw), x, m, rho (40 N), u and p of
                        the fluid (32 Nf), the markers (24 Nw); write v_v, p_v, the wall velocity
                        (56 Nw)
  predictor             read the fluid list, x, u, m, rho (64 N); write u* (24 Nf)
  ppe_assembly          read both lists, x, u*, m, rho (64 N); write the matrix (8 nnz + 16 U)
  ppe_solve             the solver's own count of its matrix passes (timing.ppe_matrix_bytes)
  corrector             read the fluid list, x, p, m, rho (48 N), u* (24 Nf); write u (24 Nf)
  move                  read u, read and write x (72 Nf)

    /usr/bin/python3 bench/profile_3d.py                      # 0.13 M, 1 M, 4 M; about an hour
    /usr/bin/python3 bench/profile_3d.py --sizes 0.13,1       # a subset (labels of SIZES)
    /usr/bin/python3 bench/profile_3d.py --threads 2,1 --baseline /path/to/older/isph
    /usr/bin/python3 bench/profile_3d.py --isph build/isph --steps 10 --flow-time 0.05
                                         --work /tmp/isph-profile --json FILE

Writes bench/results/profile-3d.json (--json) and prints the table docs/benchmarks.md shows.
"""

import argparse
import datetime
import json
import os
import re
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import bench  # noqa: E402  (the harness's machine, memory and STREAM helpers)

CASE = os.path.join(ROOT, "bench", "cases", "dambreak_small_3d.toml")
# Size label (millions of fluid + wall particles) -> spacing of the dam break, m.
SIZES = {"0.13": 0.01, "1": 0.0043, "4": 0.0026}
PHASES = ["neighbor_search", "density_free_surface", "marker_interpolation", "predictor",
          "ppe_assembly", "ppe_solve", "corrector", "move"]
STATE_BYTES_FLUID = 106  # x, u, u* (24 each), p, rho, m, id (8 each), kind, flag (1 each)


def traffic(work, timing):
    """Bytes per step each phase must move at least (the model in the module's docstring)."""
    nf, nw = work["fluid_particles"], work["wall_particles"]
    n = nf + nw
    ef, em = work["fluid_neighbor_entries"], work["marker_neighbor_entries"]
    nnz, u = work["ppe_nonzeros"], work["ppe_unknowns"]
    return {
        "neighbor_search": 24 * n + 24 * nw + 2 * STATE_BYTES_FLUID * nf + 4 * (ef + em) + 8 * n,
        "density_free_surface": 4 * ef + 8 * nf + 32 * n + 9 * nf,
        "marker_interpolation": 2 * (4 * em + 8 * nw + 40 * n + 32 * nf + 24 * nw + 56 * nw),
        "predictor": 4 * ef + 8 * nf + 64 * n + 24 * nf,
        "ppe_assembly": 4 * (ef + em) + 8 * n + 64 * n + 8 * nnz + 16 * u,
        "ppe_solve": None,  # filled from the solver's count
        "corrector": 4 * ef + 8 * nf + 48 * n + 48 * nf,
        "move": 72 * nf,
    }


def run(cmd, label):
    bench.log(f"{label}: {' '.join(cmd)}")
    rc, elapsed, rss, user, sysc, method, err = bench.run_measured(cmd, env=bench.run_env())
    if rc != 0:
        raise SystemExit(f"profile_3d: {label} failed (exit {rc}):\n{err}")
    return {"elapsed_s": elapsed, "peak_rss_bytes": rss, "user_s": user, "sys_s": sysc,
            "rss_method": method}


def profile_of(outdir, measured, threads):
    with open(os.path.join(outdir, "summary.json")) as f:
        s = json.load(f)
    timing = s["timing"]
    steps = s["steps_this_process"]
    work = timing["work_per_step"]
    n = work["fluid_particles"] + work["wall_particles"]
    model = traffic(work, timing)
    model["ppe_solve"] = timing["ppe_matrix_bytes"] / max(1, steps)
    phases = {}
    total = 0.0
    for p in PHASES:
        sec = timing[p + "_s"] / max(1, steps)
        total += sec
        phases[p] = {"s_per_step": sec, "us_per_particle_step": sec / n * 1e6,
                     "min_bytes_per_step": model[p],
                     "min_GB_s": model[p] / sec / 1e9 if sec > 0 else None}
    return {
        "threads": threads,
        "steps": steps,
        "start_time_s": s.get("start_time_this_process_s"),
        "end_time_s": s.get("end_time"),
        "work_per_step": work,
        "particles": n,
        "ppe_mean_iterations": s["ppe"]["mean_iterations"],
        "ppe_setup_s_per_step": timing["ppe_setup_s"] / max(1, steps),
        "phases": phases,
        "steps_s_per_step": total,
        "us_per_particle_step": total / n * 1e6,
        "wall_time_s": s["wall_time_s"],
        "peak_rss_bytes": measured["peak_rss_bytes"],
        "peak_rss_bytes_per_particle": (measured["peak_rss_bytes"] / n
                                        if measured["peak_rss_bytes"] else None),
        "measured": measured,
    }


def last_dt(series_csv):
    rows = [l for l in open(series_csv) if l[:1].isdigit()]
    return float(rows[-1].split(",")[1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--isph", default=os.path.join(ROOT, "build", "isph"))
    ap.add_argument("--sizes", default=",".join(SIZES), help="labels of SIZES, comma-separated")
    ap.add_argument("--steps", type=int, default=10, help="steps measured per run")
    ap.add_argument("--flow-time", type=float, default=0.05,
                    help="s, the checkpoint the in-flow runs restart from")
    ap.add_argument("--threads", default="2",
                    help="comma-separated thread counts of the in-flow runs (the from-rest runs "
                         "use the first)")
    ap.add_argument("--no-rest", action="store_true", help="skip the from-rest runs")
    ap.add_argument("--baseline", help="another isph binary (e.g. an earlier commit's): its in-flow "
                    "runs alternate with this one's, for speed ratios measured in one invocation")
    ap.add_argument("--work", default="/tmp/isph-profile-3d",
                    help="run folders; the flow checkpoints there are reused")
    ap.add_argument("--json", default=os.path.join(ROOT, "bench", "results", "profile-3d.json"))
    args = ap.parse_args()
    bench.TMP = args.work
    os.makedirs(args.work, exist_ok=True)
    exe = os.path.join(args.work, "isph")  # a private copy: a rebuild cannot change it
    shutil.copy2(args.isph, exe)
    binaries = [("isph", exe)]
    if args.baseline:
        base_exe = os.path.join(args.work, "isph-baseline")
        shutil.copy2(args.baseline, base_exe)
        binaries = [("baseline", base_exe), ("isph", exe)]
    res = {"tool": "bench/profile_3d.py", "date": datetime.date.today().isoformat(),
           "git": bench.git_info(ROOT), "machine": bench.machine_info(), "case": "bench/cases/dambreak_small_3d.toml",
           "steps_per_run": args.steps, "flow_time_s": args.flow_time,
           "threads": [int(t) for t in args.threads.split(",")],
           "baseline": ({"path": args.baseline,
                         "version": bench.sh([args.baseline, "--version"])} if args.baseline else None),
           "stream": bench.stream_probe(ROOT, [1, 2]), "runs": []}
    threads = [int(t) for t in args.threads.split(",")]
    base = ["--quiet", "--set", "output.vtk_interval=0"]
    for label in args.sizes.split(","):
        dp = SIZES[label]
        tag = f"dp{dp:g}"
        # Each binary restarts from its own run's state: a checkpoint holds the kept AMG
        # hierarchy, which a restart reuses for up to ppe.amg_reuse_steps solves, so another
        # build's checkpoint would measure that build's preconditioner. Kept per build (the
        # version string) and reused by later invocations.
        flows = {}
        for who, binary in binaries:
            build = re.sub(r"[^A-Za-z0-9.]+", "_", bench.sh([binary, "--version"]).strip()).strip("_")
            flow = os.path.join(args.work, f"{tag}-to-flow-{build}")
            if not os.path.exists(os.path.join(flow, "checkpoints", "latest")):
                shutil.rmtree(flow, ignore_errors=True)
                run([binary, "run", CASE, "--out", flow, "--threads", str(max(threads)), *base,
                     "--set", f"particles.spacing={dp}",
                     "--set", f"case.end_time={args.flow_time}",
                     "--set", f"output.checkpoint_interval={args.flow_time}",
                     "--set", "output.checkpoint_keep=1"], f"{tag} to flow, {who}")
            flows[who] = flow
        for t in threads:
            for who, binary in binaries:
                flow = flows[who]
                # The restart runs to the checkpoint's time + (steps - 0.5) of its last step (dt
                # only shrinks slowly this early): summary.json counts the steps actually taken.
                end = args.flow_time + (args.steps - 0.5) * last_dt(os.path.join(flow, "series.csv"))
                out = os.path.join(args.work, f"{tag}-flow-{t}t-{who}")
                shutil.rmtree(out, ignore_errors=True)
                shutil.copytree(flow, out)  # a restart continues its run's files
                ckpt_copy = os.path.join(out, "checkpoints", "latest")
                m = run([binary, "run", CASE, "--out", out, "--threads", str(t), *base,
                         "--set", f"particles.spacing={dp}", "--set", f"case.end_time={end:.9g}",
                         "--restart", ckpt_copy], f"{tag} in flow, {t} thread(s), {who}")
                res["runs"].append({"size_label_M": label, "spacing_m": dp, "state": "in flow",
                                    "binary": who, **profile_of(out, m, t)})
        if not args.no_rest:
            out = os.path.join(args.work, f"{tag}-rest")
            shutil.rmtree(out, ignore_errors=True)
            # max_dt = 0.002 s is the step from rest until the flow sets the CFL step.
            m = run([exe, "run", CASE, "--out", out, "--threads", str(threads[0]), *base,
                     "--set", f"particles.spacing={dp}",
                     "--set", f"case.end_time={0.002 * (args.steps - 0.5):.9g}"], f"{tag} from rest")
            res["runs"].append({"size_label_M": label, "spacing_m": dp, "state": "from rest",
                                "binary": "isph", **profile_of(out, m, threads[0])})
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)
    res["stream_end"] = bench.stream_probe(ROOT, [1, 2])
    with open(args.json, "w") as f:
        json.dump(res, f, indent=1)
    print(render(res))


def render(res):
    best = {}
    for key in ("stream", "stream_end"):
        for r in (res.get(key) or {}).get("runs", []):
            if "best_gb_s" in r:
                best[r["threads"]] = max(best.get(r["threads"], 0), r["best_gb_s"])
    stream = best.get(max(res["threads"]))
    L = []
    L.append("| binary | size | state | threads | particles | steps | µs / particle-step | " +
             " | ".join(PHASES) + " | PPE its | peak RSS B / particle |")
    L.append("|---|---|---|---:|---:|---:|---:|" + "---:|" * len(PHASES) + "---:|---:|")
    for r in res["runs"]:
        cells = []
        for p in PHASES:
            ph = r["phases"][p]
            gb = ph["min_GB_s"]
            frac = f" ({gb / stream:.0%})" if gb and stream else ""
            cells.append(f"{ph['us_per_particle_step']:.3f} / {gb:.1f}{frac}" if gb else
                         f"{ph['us_per_particle_step']:.3f}")
        rss = r["peak_rss_bytes_per_particle"]
        L.append(f"| {r.get('binary', 'isph')} | {r['size_label_M']} M | {r['state']} | {r['threads']} | {r['particles']:.0f} | {r['steps']} | "
                 f"{r['us_per_particle_step']:.3f} | " + " | ".join(cells) +
                 f" | {r['ppe_mean_iterations']:.1f} | " + (f"{rss:.0f} |" if rss else "– |"))
    L.append("")
    L.append(f"Each phase cell: µs per particle-step / lower bound of its bandwidth in GB/s (in "
             f"brackets: of the {max(res['threads'])}-thread STREAM triad, {stream:.1f} GB/s)."
             if stream else "")
    return "\n".join(L)


if __name__ == "__main__":
    sys.exit(main())
