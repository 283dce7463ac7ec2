#!/usr/bin/python3
"""Benchmark driver of isph (issue 4), called by bench/run. Python standard library only.

Runs the benchmark cases at several spacings and thread counts with `isph run ... --quiet`,
measures each process's peak resident memory (/usr/bin/time -v, else os.wait4), runs the
STREAM-like triad probe bench/stream_triad.cpp, writes every figure to
bench/results/<date>-<git short hash>.json and its tables beside it (the same name, .md); the
generated section of docs/benchmarks.md is one line naming the latest tables file.

Never part of the test suite: it measures and reports, it does not pass or fail.
"""

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time

PHASES = [
    "neighbor_search",
    "density_free_surface",
    "marker_interpolation",
    "predictor",
    "ppe_assembly",
    "ppe_solve",
    "corrector",
    "move",
    "measurement",
    "output",
]
PHASE_SHORT = {
    "neighbor_search": "neigh",
    "density_free_surface": "dens+fs",
    "marker_interpolation": "markers",
    "predictor": "pred",
    "ppe_assembly": "ppe asm",
    "ppe_solve": "ppe solve",
    "corrector": "corr",
    "move": "move",
    "measurement": "meas",
    "output": "out",
}

# The benchmark set. `end_time` is the simulated end time (from t = 0).
# - The scaling cases run a few steps from rest at three spacings about 4x (2D) and 8x (3D) apart
#   in particle count, up to 320 000 (2D dam break) and 1 000 000 (3D) fluid particles: their
#   cost per particle-step is that of the first steps (max_dt-capped, near-hydrostatic flow).
# - The headline case (issue 4) is the 1 m x 2 m dam break simulated over the full 0-1 s,
#   with 2 threads, at 0.02 and 0.01 m (0.005 m is too long a run for the harness;
#   docs/benchmarks.md, "Current figures", has one run by hand).
FULL = {
    "cases": [
        {
            "key": "dambreak_headline_2d",
            "file": "bench/cases/dambreak_headline_2d.toml",
            "headline": False,
            "spacings": [0.01, 0.005, 0.0025],
            "end_time": 0.02,
            "threads": [1, 2],
        },
        {
            "key": "flume_2d",
            "file": "examples/nakao2011/flume_2d.toml",
            "headline": False,
            "spacings": [0.01, 0.005, 0.0025],
            "end_time": 0.02,
            "threads": [1, 2],
        },
        {
            "key": "dambreak_3d",
            "file": "bench/cases/dambreak_small_3d.toml",
            "headline": False,
            "spacings": [0.015, 0.0075, 0.00375],
            "end_time": 0.01,
            "threads": [1, 2],
        },
        {
            "key": "dambreak_headline_2d_0_1s",
            "file": "bench/cases/dambreak_headline_2d.toml",
            "headline": True,
            "spacings": [0.02, 0.01],
            "end_time": 1.0,
            "threads": [2],
        },
        # The same at the founding paper's step: Asai et al. 2012 ran dt = 1 ms at dp = 5 mm,
        # u dt / dp = 0.6 at 3 m/s (method-notes.md), i.e. cfl = 0.6 dp / h = 0.46 in isph's
        # dt = cfl h / u_max at h = 1.3 dp (docs/benchmarks.md, "Time step").
        {
            "key": "dambreak_headline_2d_0_1s_cfl045",
            "file": "bench/cases/dambreak_headline_2d.toml",
            "headline": True,
            "spacings": [0.02, 0.01],
            "end_time": 1.0,
            "threads": [2],
            "set": ["time.cfl=0.45"],
        },
        # The 2D flume at the seed case's own spacing over 200 steps: the scaling runs' 20 steps
        # from rest hold the one-time work of the first step (the first hierarchy, the first
        # sort from the lattice order, the first frames: a large part of a 20-step run on 2
        # threads); this run gives the thread ratio of the steps that follow, as a run of seconds
        # has it.
        {
            "key": "flume_2d_0_0p2s",
            "file": "examples/nakao2011/flume_2d.toml",
            "headline": False,
            "spacings": [0.01],
            "end_time": 0.2,
            "threads": [1, 2],
        },
        # Issue 4 also asks for the 2D flume at 0.005 m over 2 s (the seed case's own cfl, 0.2).
        {
            "key": "flume_2d_0_2s",
            "file": "examples/nakao2011/flume_2d.toml",
            "headline": False,
            "spacings": [0.005],
            "end_time": 2.0,
            "threads": [2],
        },
    ],
    "stream_threads": [1, 2],
}
QUICK = {
    "cases": [
        {
            "key": "dambreak_headline_2d",
            "file": "bench/cases/dambreak_headline_2d.toml",
            "headline": True,
            "spacings": [0.1, 0.08],
            "end_time": 0.01,
            "threads": [1, 2],
        },
        {
            "key": "dambreak_small_3d",
            "file": "bench/cases/dambreak_small_3d.toml",
            "headline": False,
            "spacings": [0.06],
            "end_time": 0.006,
            "threads": [2],
        },
    ],
    "stream_threads": [1, 2],
    "stream_n": 1 << 22,
}

# Reference figures quoted in issue 4 (wall seconds per simulated second, 2D headline dam
# break simulated 0-1 s, 2 threads), by spacing in m.
REFERENCES = {
    0.01: {"DualSPHysics 5.4 (WCSPH)": 317.0, "SPlisHSPlasH 2.16 (DFSPH)": 37.0},
    0.005: {"DualSPHysics 5.4 (WCSPH)": 2400.0, "SPlisHSPlasH 2.16 (DFSPH)": 273.0},
}

DOC_BEGIN = "<!-- bench:begin (generated by bench/run from bench/results/*.json; edits here are overwritten) -->"
DOC_END = "<!-- bench:end -->"


def log(msg):
    print(f"bench: {msg}", file=sys.stderr, flush=True)


def sh(cmd, cwd=None, strip=True):
    """Output of a command, or None when it fails."""
    try:
        out = subprocess.run(cmd, cwd=cwd, check=True, capture_output=True, text=True).stdout
        return out.strip() if strip else out
    except (OSError, subprocess.CalledProcessError):
        return None


# ---------------------------------------------------------------------------------------------
# Machine and source description


def transparent_huge_pages():
    """The kernel's transparent-huge-page mode (the bracketed word), or "unknown"."""
    try:
        with open("/sys/kernel/mm/transparent_hugepage/enabled") as f:
            text = f.read()
        return text[text.index("[") + 1:text.index("]")] or "unknown"
    except (OSError, ValueError):
        return "unknown"


def machine_info():
    info = {"nproc": None, "model_name": None, "mem_total_bytes": None, "l3_cache_bytes": None}
    info["nproc"] = int(sh(["nproc"]) or os.cpu_count() or 0)
    info["cpu_count_os"] = os.cpu_count()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    info["model_name"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    info["mem_total_bytes"] = int(line.split()[1]) * 1024
                if line.startswith("MemAvailable:"):
                    info["mem_available_bytes"] = int(line.split()[1]) * 1024
    except OSError:
        pass
    l3 = sh(["getconf", "LEVEL3_CACHE_SIZE"])
    if l3 and l3.isdigit() and int(l3) > 0:
        info["l3_cache_bytes"] = int(l3)
    info["kernel"] = platform.release()
    info["compiler"] = (sh(["g++", "--version"]) or "").splitlines()[0:1]
    info["compiler"] = info["compiler"][0] if info["compiler"] else None
    info["python"] = platform.python_version()
    return info


def git_info(root):
    head = sh(["git", "rev-parse", "--short", "HEAD"], cwd=root)
    full = sh(["git", "rev-parse", "HEAD"], cwd=root)
    subject = sh(["git", "log", "-1", "--format=%s"], cwd=root)
    status = sh(["git", "status", "--porcelain", "--", "src", "CMakeLists.txt"], cwd=root, strip=False)
    changed = [l[3:] for l in (status or "").splitlines() if l.strip()]
    return {
        "short_hash": head or "nogit",
        "hash": full,
        "subject": subject,
        "source_dirty": bool(changed),
        "source_changes": changed,
    }


# ---------------------------------------------------------------------------------------------
# Running things


def run_env():
    """Environment of the measured processes: ours, with OMP_WAIT_POLICY if --omp-wait-policy
    and GOMP_SPINCOUNT if --omp-spin-count."""
    env = dict(os.environ)
    if MALLOC_HUGE_PAGES:
        env["GLIBC_TUNABLES"] = with_huge_pages(env.get("GLIBC_TUNABLES"))
    if OMP_WAIT_POLICY:
        env["OMP_WAIT_POLICY"] = OMP_WAIT_POLICY
    if GOMP_SPINCOUNT is not None:
        env["GOMP_SPINCOUNT"] = str(GOMP_SPINCOUNT)
    return env


def with_huge_pages(tunables):
    """GLIBC_TUNABLES with glibc.malloc.hugetlb=1 added, unless it already sets hugetlb (what
    scripts/malloc-env.sh does for the README's commands)."""
    items = [t for t in (tunables or "").split(":") if t]
    if any(t.startswith("glibc.malloc.hugetlb=") for t in items):
        return ":".join(items)
    return ":".join(items + ["glibc.malloc.hugetlb=1"])


def run_measured(cmd, env=None):
    """Run cmd; return (rc, elapsed_s, peak_rss_bytes, user_s, sys_s, method, stderr_tail)."""
    time_bin = "/usr/bin/time"
    if os.access(time_bin, os.X_OK):
        tfile = os.path.join(TMP, f"time-{os.getpid()}-{time.monotonic_ns()}.txt")
        t0 = time.monotonic()
        p = subprocess.run([time_bin, "-v", "-o", tfile] + cmd, env=env, capture_output=True, text=True)
        elapsed = time.monotonic() - t0
        rss = user = sysc = None
        try:
            with open(tfile) as f:
                text = f.read()
            os.remove(tfile)
            m = re.search(r"Maximum resident set size \(kbytes\):\s*(\d+)", text)
            rss = int(m.group(1)) * 1024 if m else None
            m = re.search(r"User time \(seconds\):\s*([\d.]+)", text)
            user = float(m.group(1)) if m else None
            m = re.search(r"System time \(seconds\):\s*([\d.]+)", text)
            sysc = float(m.group(1)) if m else None
            m = re.search(r"Exit status:\s*(\d+)", text)
            rc = int(m.group(1)) if m else p.returncode
        except OSError:
            rc = p.returncode
        return rc, elapsed, rss, user, sysc, "/usr/bin/time -v", (p.stderr or "")[-2000:]
    # Fallback: os.wait4 gives the resource usage of exactly this child (ru_maxrss in KiB).
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = p.stderr.read()
    _, status, ru = os.wait4(p.pid, 0)
    elapsed = time.monotonic() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    return (p.returncode, elapsed, ru.ru_maxrss * 1024, ru.ru_utime, ru.ru_stime, "os.wait4",
            err[-2000:])


def isph_check(isph, case_file, spacing):
    out = sh([isph, "check", case_file, "--set", f"particles.spacing={spacing}"])
    if out is None:
        return None
    m = re.search(r"memory \(estimate\)\s+([\d.]+)\s*([kKMGT]?B)", out)
    if not m:
        return None
    scale = {"B": 1, "kB": 1e3, "KB": 1e3, "MB": 1e6, "GB": 1e9, "TB": 1e12}[m.group(2)]
    return float(m.group(1)) * scale


def stream_probe(root, threads_list, n_override=None):
    src = os.path.join(root, "bench", "stream_triad.cpp")
    exe = os.path.join(TMP, "stream_triad")
    cmd = ["g++", "-O3", "-fopenmp", "-o", exe, src]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        log("could not compile bench/stream_triad.cpp:\n" + p.stderr)
        return {"error": "compile failed", "compile_command": " ".join(cmd[:-3] + ["stream_triad.cpp"])}
    mi = machine_info()
    l3 = mi.get("l3_cache_bytes") or 32 * 2**20
    # Three arrays together at least 4x the last-level cache and at least 3 x 256 MiB, but at
    # most a quarter of the available memory.
    n = max(1 << 25, int(4 * l3 / 24))
    avail = mi.get("mem_available_bytes")
    if avail:
        n = min(n, int(avail / 4 / 24))
    if n_override:
        n = n_override
    result = {"compile_command": "g++ -O3 -fopenmp -o stream_triad bench/stream_triad.cpp",
              "n": n, "total_bytes": 24 * n, "bytes_per_pass": 24 * n, "runs": []}
    for t in threads_list:
        env = dict(run_env(), OMP_NUM_THREADS=str(t))
        p = subprocess.run([exe, str(n), "5"], env=env, capture_output=True, text=True)
        if p.returncode != 0:
            result["runs"].append({"threads": t, "error": p.stderr[-500:]})
            continue
        r = json.loads(p.stdout.strip().splitlines()[-1])
        r["loadavg"] = os.getloadavg()[0]
        result["runs"].append(r)
        log(f"stream triad, {t} thread(s): best {r['best_gb_s']:.2f} GB/s")
    return result


def core_transfer_build(root):
    """Compiles bench/core_transfer.cpp; returns the executable, or None (said in the log)."""
    src = os.path.join(root, "bench", "core_transfer.cpp")
    exe = os.path.join(TMP, "core_transfer")
    p = subprocess.run(["g++", "-O2", "-fopenmp", "-o", exe, src], capture_output=True, text=True)
    if p.returncode != 0:
        log("could not compile bench/core_transfer.cpp:\n" + p.stderr)
        return None
    return exe


def core_transfer_sample(exe, trips=100000, reps=5):
    """One-way time of a cache line between the two threads (ns), as placed now: it moves the
    2-thread figures whose threads share data every step (bench/core_transfer.cpp)."""
    if not exe:
        return None
    p = subprocess.run([exe, str(trips), str(reps)], env=dict(run_env(), OMP_NUM_THREADS="2"),
                       capture_output=True, text=True)
    if p.returncode != 0:
        return {"error": p.stderr[-300:]}
    r = json.loads(p.stdout.strip().splitlines()[-1])
    r["loadavg"] = os.getloadavg()[0]
    return r


def one_run(root, isph, case, spacing, threads, outdir):
    case_file = os.path.join(root, case["file"])
    cmd = [isph, "run", case_file, "--out", outdir, "--quiet", "--overwrite",
           "--set", f"particles.spacing={spacing}",
           "--set", f"case.end_time={case['end_time']}",
           "--threads", str(threads)]
    for kv in case.get("set", []):
        cmd += ["--set", kv]
    load0 = os.getloadavg()[0]
    rc, elapsed, rss, user, sysc, method, err = run_measured(cmd, env=run_env())
    load1 = os.getloadavg()[0]
    rec = {
        "case": case["key"],
        "case_file": case["file"],
        "headline": case["headline"],
        "overrides": list(case.get("set", [])),
        "spacing_m": spacing,
        "end_time_requested_s": case["end_time"],
        "threads": threads,
        "command": " ".join(["build/isph"] + cmd[1:2] + [case["file"]] + cmd[3:4] + ["DIR"] + cmd[5:]),
        "exit_status": rc,
        "process_elapsed_s": elapsed,
        "cpu_user_s": user,
        "cpu_sys_s": sysc,
        "cpu_utilisation": (user + sysc) / elapsed if user is not None and sysc is not None and elapsed > 0 else None,
        "peak_rss_bytes": rss,
        "memory_method": method,
        "loadavg_1min_before": load0,
        "loadavg_1min_after": load1,
        "predicted_memory_bytes": isph_check(isph, case_file, spacing),
    }
    summ_path = os.path.join(outdir, "summary.json")
    if rc != 0:
        rec["stderr_tail"] = err
    if not os.path.exists(summ_path):
        rec["summary"] = None
        return rec
    with open(summ_path) as f:
        s = json.load(f)
    fluid = s["particles"]["fluid"]
    wall = s["particles"]["wall"]
    total = fluid + wall
    steps = s["steps"]
    sim_t = s["end_time"]  # the cases start at t = 0
    wall_s = s["wall_time_s"]
    timing = s.get("timing", {})
    rec.update({
        "dimensions": s.get("dimensions"),
        "build_git": s.get("build", {}).get("git"),
        "build_type": s.get("build", {}).get("build_type"),
        "compiler": s.get("build", {}).get("compiler"),
        "threads_reported": s.get("build", {}).get("threads"),
        "particles_fluid": fluid,
        "particles_wall": wall,
        "particles_total": total,
        "particles_initial_fluid": s["particles"].get("initial_fluid"),
        "particles_removed": s["particles"].get("removed_out_of_domain"),
        "steps": steps,
        "simulated_time_s": sim_t,
        "mean_dt_s": sim_t / steps if steps else None,
        "wall_time_s": wall_s,
        "setup_and_exit_s": elapsed - wall_s,
        "wall_s_per_simulated_s": wall_s / sim_t if sim_t > 0 else None,
        "ppe_mean_iterations": s.get("ppe", {}).get("mean_iterations"),
        "ppe_max_iterations": s.get("ppe", {}).get("max_iterations"),
        "phase_s": {p: timing.get(p + "_s") for p in PHASES},
        "total_phases_s": timing.get("total_phases_s"),
        "per_particle_step_s_summary": timing.get("per_particle_step_s"),
        "mass_relative_change": s.get("mass", {}).get("relative_change"),
        "ppe_matrix_pass_s": timing.get("ppe_matrix_pass_s"),
        "ppe_matrix_bytes": timing.get("ppe_matrix_bytes"),
        "ppe_matrix_bandwidth_GB_s": timing.get("ppe_matrix_bandwidth_GB_s"),
        # The same passes split: products (Krylov, residuals, restrictions, prolongations) and
        # sweeps (smoother, ILU(0)); absent from the summary.json of older builds.
        "ppe_product_bandwidth_GB_s": timing.get("ppe_product_bandwidth_GB_s"),
        "ppe_sweep_bandwidth_GB_s": timing.get("ppe_sweep_bandwidth_GB_s"),
    })
    rec.update(series_accuracy(os.path.join(outdir, "series.csv")))
    ps = steps * fluid
    pst = steps * total
    if ps > 0:
        per = {p: (v / ps if v is not None else None) for p, v in rec["phase_s"].items()}
        per["other"] = (wall_s - (rec["total_phases_s"] or 0)) / ps
        per["total"] = wall_s / ps
        rec["per_fluid_particle_step_s"] = per
        rec["per_any_particle_step_s"] = wall_s / pst
        ps_solve = rec["phase_s"].get("ppe_solve")
        it = rec["ppe_mean_iterations"]
        if ps_solve is not None and it:
            # BiCGSTAB: one iteration = two products with A; per unknown-candidate particle.
            rec["ppe_solve_s_per_iteration_per_particle"] = ps_solve / (steps * it * total)
    if rss:
        rec["bytes_per_particle"] = rss / total
        rec["bytes_per_fluid_particle"] = rss / fluid if fluid else None
    if rss and rec["predicted_memory_bytes"]:
        rec["predicted_over_peak"] = rec["predicted_memory_bytes"] / rss
    return rec


def series_accuracy(path):
    """What a faster run may have traded away, read from series.csv: the largest deviation of
    the fluid volume (sum of m / rho) from its first value, in per cent, and when it occurred.
    Empty if the file or its columns are missing."""
    try:
        with open(path) as f:
            rows = [line for line in f if not line.startswith("#")]
        head = rows[0].strip().split(",")
        it, iv = head.index("time_s"), head.index("fluid_volume_m3")
        data = [(float(c[it]), float(c[iv])) for c in (r.strip().split(",") for r in rows[1:]) if c and len(c) > iv]
    except (OSError, ValueError, IndexError):
        return {}
    if not data or data[0][1] <= 0:
        return {}
    v0 = data[0][1]
    t_worst, v_worst = max(data, key=lambda tv: abs(tv[1] / v0 - 1))
    return {"volume_max_deviation_percent": 100 * (v_worst / v0 - 1), "volume_max_deviation_time_s": t_worst}


# ---------------------------------------------------------------------------------------------
# Derived figures


def derive(runs):
    """Speed-ups, resolution ratios, marginal memory, headline."""
    ok_all = [r for r in runs if r.get("steps")]
    d = {"speedup": [], "resolution": [], "marginal_memory": [], "headline": []}
    # Repeated configurations (--pairs): the fastest run of each stands for it.
    keyed = {}
    walls = {}
    for r in ok_all:
        k = (r["case"], r["spacing_m"], r["threads"])
        walls.setdefault(k, []).append(r["wall_time_s"])
        if k not in keyed or r["wall_time_s"] < keyed[k]["wall_time_s"]:
            keyed[k] = r
    ok = [r for r in ok_all if keyed[(r["case"], r["spacing_m"], r["threads"])] is r]
    cases = sorted({r["case"] for r in ok}, key=lambda c: [x["case"] for x in ok].index(c))
    for c in cases:
        spacings = sorted({r["spacing_m"] for r in ok if r["case"] == c}, reverse=True)
        threads = sorted({r["threads"] for r in ok if r["case"] == c})
        for s in spacings:
            a, b = keyed.get((c, s, 1)), keyed.get((c, s, 2))
            if a and b:
                d["speedup"].append({
                    "case": c, "spacing_m": s,
                    "wall_1_thread_s": a["wall_time_s"], "wall_2_threads_s": b["wall_time_s"],
                    "wall_1_thread_all_s": walls[(c, s, 1)], "wall_2_threads_all_s": walls[(c, s, 2)],
                    "speedup_2_over_1": a["wall_time_s"] / b["wall_time_s"],
                    "ppe_solve_speedup": (a["phase_s"]["ppe_solve"] / b["phase_s"]["ppe_solve"]
                                          if b["phase_s"].get("ppe_solve") else None),
                    "non_solve_speedup": ((a["wall_time_s"] - a["phase_s"]["ppe_solve"]) /
                                          (b["wall_time_s"] - b["phase_s"]["ppe_solve"])
                                          if b["phase_s"].get("ppe_solve") is not None else None),
                    "core_transfer_ns_2_threads": b.get("core_transfer_ns_before"),
                    "same_steps_and_iterations": (a["steps"] == b["steps"] and
                                                  a["ppe_mean_iterations"] == b["ppe_mean_iterations"] and
                                                  a["ppe_max_iterations"] == b["ppe_max_iterations"]),
                })
        for t in threads:
            rs = [keyed[(c, s, t)] for s in spacings if (c, s, t) in keyed]
            if len(rs) >= 2:
                lo, hi = rs[0], rs[-1]
                d["resolution"].append({
                    "case": c, "threads": t,
                    "coarsest_spacing_m": lo["spacing_m"], "finest_spacing_m": hi["spacing_m"],
                    "fluid_particles_ratio": hi["particles_fluid"] / lo["particles_fluid"],
                    "mean_iterations_ratio": (hi["ppe_mean_iterations"] / lo["ppe_mean_iterations"]
                                              if lo["ppe_mean_iterations"] else None),
                    "per_particle_step_ratio": (hi["per_fluid_particle_step_s"]["total"] /
                                                lo["per_fluid_particle_step_s"]["total"]),
                })
                if hi.get("peak_rss_bytes") and lo.get("peak_rss_bytes"):
                    dn = hi["particles_total"] - lo["particles_total"]
                    d["marginal_memory"].append({
                        "case": c, "threads": t,
                        "between_spacings_m": [lo["spacing_m"], hi["spacing_m"]],
                        "bytes_per_particle": (hi["peak_rss_bytes"] - lo["peak_rss_bytes"]) / dn if dn else None,
                    })
        for r in ok:
            if r["case"] == c and r["headline"]:
                d["headline"].append({
                    "case": c, "overrides": r.get("overrides", []),
                    "spacing_m": r["spacing_m"], "threads": r["threads"],
                    "simulated_time_s": r["simulated_time_s"],
                    "wall_time_s": r["wall_time_s"],
                    "wall_s_per_simulated_s": r["wall_s_per_simulated_s"],
                    "steps": r["steps"],
                })
    return d


# ---------------------------------------------------------------------------------------------
# The tables file (bench/results/<stem>.md) and docs/benchmarks.md's pointer to it


def stream_best(res):
    """Best triad GB/s per thread count over the probes before and after the cases (an older
    result file has only the first)."""
    best = {}
    for key in ("stream", "stream_end"):
        for r in (res.get(key) or {}).get("runs", []):
            if "best_gb_s" in r:
                best[r["threads"]] = max(best.get(r["threads"], 0.0), r["best_gb_s"])
    return best


def f(x, fmt="{:.3g}", none="–"):
    return none if x is None else fmt.format(x)


def us(x):
    return "–" if x is None else f"{x * 1e6:.2f}"


def render(res, results_rel):
    m = res["machine"]
    g = res["git"]
    runs = res["runs"]
    d = res["derived"]
    L = []
    L.append(f"Results file: `{results_rel}`, written {res['started']} (local time) by `bench/run`"
             f"{' (quick mode: smoke test of the harness, not a benchmark)' if res.get('quick') else ''}.")
    L.append("")
    dirty = (" The working tree's `src/` had uncommitted changes when the harness ran "
             f"(`{', '.join(g['source_changes'][:6])}`{', ...' if len(g['source_changes']) > 6 else ''})."
             if g["source_dirty"] else "")
    builds = sorted({r.get("build_git") for r in runs if r.get("build_git")})
    L.append(f"Source: commit `{g['short_hash']}` ({g['subject']}); binary reports "
             f"`{', '.join(builds) if builds else '?'}`.{dirty}")
    L.append("")
    L.append("## Machine")
    L.append("")
    L.append("| | |")
    L.append("|---|---|")
    L.append(f"| CPU (`/proc/cpuinfo` model name) | {m.get('model_name')} |")
    L.append(f"| `nproc` | {m.get('nproc')} |")
    L.append(f"| memory | {f(m.get('mem_total_bytes') and m['mem_total_bytes'] / 2**30, '{:.1f}')} GiB |")
    L.append(f"| last-level cache (`getconf LEVEL3_CACHE_SIZE`) | {f(m.get('l3_cache_bytes') and m['l3_cache_bytes'] / 2**20, '{:.0f}')} MiB |")
    L.append(f"| kernel, compiler | {m.get('kernel')}, {m.get('compiler')} |")
    L.append(f"| 1-minute load average at start / end | {res['loadavg_start'][0]:.2f} / {res['loadavg_end'][0]:.2f} |")
    L.append(f"| total harness time | {res['harness_seconds']:.0f} s |")
    ct = [res.get(k) for k in ("core_transfer", "core_transfer_end")]
    if any(c and "best_one_way_ns" in c for c in ct):
        L.append("| cache line between the two threads, one way (`bench/core_transfer.cpp`), start / end | " +
                 " / ".join(f"{c['best_one_way_ns']:.0f} ns" if c and "best_one_way_ns" in c else "–" for c in ct) + " |")
    omp = res.get("omp_environment")
    if omp is not None:
        L.append("| OpenMP environment of the runs | " +
                 (", ".join(f"`{k}={v}`" for k, v in sorted(omp.items())) or
                  "none set (libgomp defaults: threads spin a while before sleeping)") + " |")
    malloc_env = res.get("malloc_environment")
    if malloc_env is not None:
        L.append("| allocator environment of the runs (kernel's transparent huge pages) | " +
                 (", ".join(f"`{k}={v}`" for k, v in sorted(malloc_env.items())) or
                  "none set (glibc's 4 KB pages)") +
                 f" ({res.get('transparent_huge_pages', 'unknown')}) |")
    L.append("")
    if res.get("shared_machine_note"):
        L.append(f"**{res['shared_machine_note']}**")
        L.append("")
    L.append("Every ratio below (speed-ups, finest/coarsest, fractions of the STREAM bandwidth) is "
             "taken between figures measured in this one invocation of `bench/run`, on this machine. "
             "Where a configuration ran several times (`--pairs`), the derived figures use its "
             "fastest run; on a shared machine single runs scatter by several per cent, more for "
             "the 2-thread runs.")
    L.append("")

    # STREAM
    st = res.get("stream") or {}
    L.append("## Memory bandwidth (STREAM-like triad)")
    L.append("")
    if st.get("runs"):
        L.append(f"`a[i] = b[i] + s c[i]`, three arrays of {st['n']:,} doubles "
                 f"({st['total_bytes'] / 2**30:.2f} GiB together), best of 5 passes after a warm-up; "
                 "24 bytes per element counted (STREAM convention, no write-allocate traffic). "
                 f"Built with `{st['compile_command']}`.")
        L.append("")
        if res.get("stream_end"):
            L.append("The probe runs before the cases and again after them; the ratios below take "
                     "the better of the two for each thread count.")
        else:
            L.append("The probe ran once, before the cases (this result file predates the second "
                     "probe, after them).")
        L.append("")
        L.append("| probe | threads | best GB/s | median pass s | best pass s | load avg |")
        L.append("|---|---:|---:|---:|---:|---:|")
        for key, when in (("stream", "before"), ("stream_end", "after")):
            for r in (res.get(key) or {}).get("runs", []):
                if "error" in r:
                    L.append(f"| {when} | {r['threads']} | failed | | | |")
                else:
                    L.append(f"| {when} | {r['threads']} | {r['best_gb_s']:.2f} | {r['median_s']:.4f} | "
                             f"{r['best_s']:.4f} | {r['loadavg']:.2f} |")
        L.append("")
        best = stream_best(res)
        bw = [r for r in runs if r.get("ppe_matrix_bandwidth_GB_s")]
        if bw:
            L.append("")
            L.append("**The PPE's sparse-matrix passes against it.** isph times every pass over a "
                     "sparse matrix inside the PPE solve (Krylov products, residuals, AMG smoother "
                     "sweeps, restrictions and prolongations) and counts the bytes each must move at "
                     "least (values and column indices once, offsets, the vectors once each; "
                     "`timing.ppe_matrix_*` in `summary.json`). Their ratio is a lower bound of "
                     "the achieved bandwidth. Matrices smaller than the last-level cache can beat "
                     "STREAM's 2 GiB arrays.")
            L.append("")
            L.append("The last two columns split the passes into the products (Krylov products, "
                     "residuals, restrictions, prolongations) and the smoother's sweeps, whose rows "
                     "each wait for the rows before them.")
            L.append("")
            L.append("| case | dp (m) | threads | PPE matrix bytes (GB) | in passes (s) | of the PPE solve | GB/s | of STREAM, same threads | products GB/s | sweeps GB/s |")
            L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
            for r in bw:
                solve = r["phase_s"].get("ppe_solve")
                frac = (r["ppe_matrix_bandwidth_GB_s"] / best[r["threads"]]) if r["threads"] in best else None
                L.append(f"| {r['case']} | {r['spacing_m']:g} | {r['threads']} | {r['ppe_matrix_bytes'] / 1e9:.3g} | "
                         f"{r['ppe_matrix_pass_s']:.2f} | {f(solve and 100 * r['ppe_matrix_pass_s'] / solve, '{:.0f}')} % | "
                         f"{r['ppe_matrix_bandwidth_GB_s']:.1f} | **{f(frac and 100 * frac, '{:.0f}')} %** | "
                         f"{f(r.get('ppe_product_bandwidth_GB_s'), '{:.1f}')} | {f(r.get('ppe_sweep_bandwidth_GB_s'), '{:.1f}')} |")
    else:
        L.append(f"Not measured: {st.get('error', 'no result')}.")
    L.append("")

    # Headline
    hl = d.get("headline", [])
    if hl:
        case = next(r for r in runs if r.get("headline"))
        L.append("## Headline: 2D dam break, 1 m x 2 m column in a 4 m x 3 m tank")
        L.append("")
        L.append(f"Case `{case['case_file']}`, simulated from 0 to {case['end_time_requested_s']} s "
                 "(the issue's reference figures are for 0-1 s, 2 threads).")
        L.append("")
        L.append("| dp (m) | threads | settings | fluid particles | steps | simulated s | wall s | **wall s per simulated s** | fluid volume, largest deviation (at t) |")
        L.append("|---:|---:|---|---:|---:|---:|---:|---:|---:|")
        for h in hl:
            r = next(x for x in runs if x.get("headline") and x["spacing_m"] == h["spacing_m"]
                     and x["threads"] == h["threads"] and x["case"] == h.get("case", x["case"]))
            settings = ", ".join(f"`{kv}`" for kv in h.get("overrides", [])) or "case file"
            vol = (f"{r['volume_max_deviation_percent']:+.2f} % ({r['volume_max_deviation_time_s']:.2f} s)"
                   if r.get("volume_max_deviation_percent") is not None else "–")
            L.append(f"| {h['spacing_m']:g} | {h['threads']} | {settings} | {r['particles_fluid']:,} | {h['steps']} | "
                     f"{h['simulated_time_s']:.3g} | {h['wall_time_s']:.3g} | **{h['wall_s_per_simulated_s']:.3g}** | {vol} |")
        L.append("")
        L.append("The volume column is what a larger step may cost: the fluid volume (sum of m / rho, "
                 "`fluid_volume_m3` in `series.csv`) drifts further from its start the larger the "
                 "step (docs/benchmarks.md, section \"Time step\").")
        L.append("")
        comp = [h for h in hl if h["threads"] == 2 and any(abs(h["spacing_m"] - s) < 1e-12 for s in REFERENCES)]
        for h in comp:
            ref = next(v for s, v in REFERENCES.items() if abs(h["spacing_m"] - s) < 1e-12)
            same = abs(h["simulated_time_s"] - 1.0) < 1e-9
            refs = ", ".join(f"{k} about {v:g}" for k, v in ref.items())
            settings = (" with " + ", ".join(f"`{kv}`" for kv in h["overrides"])) if h.get("overrides") else ""
            if same:
                L.append(f"At dp = {h['spacing_m']:g} m, 2 threads, 0-1 s{settings}: isph {h['wall_s_per_simulated_s']:.1f} "
                         f"wall s per simulated s; issue 4's references on a similar machine: {refs}.")
            else:
                L.append(f"At dp = {h['spacing_m']:g} m, 2 threads, isph needed {h['wall_s_per_simulated_s']:.1f} "
                         f"wall s per simulated s **over 0-{h['simulated_time_s']:.3g} s only**. Issue 4's "
                         f"references ({refs}) are for 0-1 s; the later part of the run (faster flow, "
                         "smaller steps, the impact on the far wall) is not measured here, so this is "
                         "not a like-for-like comparison and no figure for 0-1 s is inferred from it.")
            L.append("")

    # All runs
    L.append("## All runs")
    L.append("")
    L.append("Per particle-step figures divide by the **fluid** particle count (as "
             "`timing.per_particle_step_s` in `summary.json` does); wall particles also cost work "
             "(they are PPE unknowns), and in the small 3D case they outnumber the fluid. "
             "Bytes per particle = peak resident set size of the process / (fluid + wall particles), "
             "so the fixed cost of the executable and its libraries dominates the small runs; the "
             "marginal figure below removes it.")
    L.append("")
    L.append("| case | dp (m) | thr | fluid | wall | steps | sim s | wall s | µs / fluid particle-step | "
             "µs / any particle-step | PPE it. mean / max | peak RSS MB | B / particle | `check` estimate / peak | CPU use |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in runs:
        if not r.get("steps"):
            L.append(f"| {r['case']} | {r['spacing_m']:g} | {r['threads']} | failed (exit {r['exit_status']}) "
                     "| | | | | | | | | | | |")
            continue
        L.append(
            f"| {r['case']} | {r['spacing_m']:g} | {r['threads']} | {r['particles_fluid']:,} | "
            f"{r['particles_wall']:,} | {r['steps']} | {r['simulated_time_s']:.3g} | {r['wall_time_s']:.2f} | "
            f"{us(r['per_fluid_particle_step_s']['total'])} | {us(r['per_any_particle_step_s'])} | "
            f"{r['ppe_mean_iterations']:.1f} / {r['ppe_max_iterations']} | "
            f"{f(r['peak_rss_bytes'] and r['peak_rss_bytes'] / 1e6, '{:.1f}')} | "
            f"{f(r.get('bytes_per_particle'), '{:.0f}')} | {f(r.get('predicted_over_peak'), '{:.2f}')} | "
            f"{f(r.get('cpu_utilisation'), '{:.2f}')} |")
    L.append("")
    L.append("CPU use = (user + system CPU seconds) / elapsed seconds of the process; a 2-thread run "
             "below about 1.9 did not keep two cores busy (serial sections, or the other users of the "
             "machine).")
    L.append("")

    # Phase split
    L.append("## Time per fluid particle-step by phase (µs)")
    L.append("")
    L.append("| case | dp (m) | thr | " + " | ".join(PHASE_SHORT[p] for p in PHASES) +
             " | other | total | PPE solve share |")
    L.append("|---|---:|---:|" + "---:|" * (len(PHASES) + 3))
    for r in runs:
        if not r.get("steps"):
            continue
        per = r["per_fluid_particle_step_s"]
        share = (r["phase_s"]["ppe_solve"] / r["wall_time_s"]) if r["wall_time_s"] else None
        L.append(f"| {r['case']} | {r['spacing_m']:g} | {r['threads']} | " +
                 " | ".join(us(per[p]) for p in PHASES) +
                 f" | {us(per['other'])} | {us(per['total'])} | {f(share and 100 * share, '{:.0f}')} % |")
    L.append("")
    L.append("Phases as timed inside the solver (`timing` in `summary.json`): neigh = neighbour "
             "search, dens+fs = density and free surface, markers = marker interpolation, pred = "
             "predictor, ppe asm / ppe solve = PPE assembly / solve, corr = corrector, move = "
             "collision, bodies, move, shifting (in corr in results files without it), meas = "
             "measurement, out = output; other = wall time of the time loop not in any phase. "
             "Set-up before the time loop is not included (see `setup_and_exit_s` in the results file).")
    L.append("")
    sol = [r for r in runs if r.get("ppe_solve_s_per_iteration_per_particle")]
    if sol:
        L.append("PPE solve time per BiCGSTAB iteration per particle (fluid + wall), ns: " +
                 ", ".join(f"{r['case']} {r['spacing_m']:g} m {r['threads']} thr "
                           f"{r['ppe_solve_s_per_iteration_per_particle'] * 1e9:.0f}" for r in sol) + ".")
        L.append("")

    # Speed-up
    if d["speedup"]:
        L.append("## Threads: 2 threads against 1")
        L.append("")
        def walls_cell(best, every):
            # The fastest run, and all of them when the configuration was repeated (--pairs).
            if every and len(every) > 1:
                return f"{best:.2f} ({' / '.join(f'{w:.2f}' for w in every)})"
            return f"{best:.2f}"
        if any(len(s.get("wall_1_thread_all_s") or []) > 1 for s in d["speedup"]):
            L.append("Each configuration ran several times, 1 and 2 threads alternating "
                     "(`bench/run --pairs`); the speed-up is that of the fastest run of each, all "
                     "runs in brackets.")
            L.append("")
        if any(s.get("core_transfer_ns_2_threads") for s in d["speedup"]):
            L.append("The last column is the one-way time of a cache line between the two threads "
                     "just before the fastest 2-thread run (`bench/core_transfer.cpp`): where the "
                     "host has put the two cores, which moves the figures whose threads share data "
                     "every step.")
            L.append("")
        L.append("| case | dp (m) | wall s, 1 thread | wall s, 2 threads | speed-up | PPE solve speed-up | rest speed-up | same steps and PPE iterations | core-to-core ns |")
        L.append("|---|---:|---:|---:|---:|---:|---:|---|---:|")
        for s in d["speedup"]:
            L.append(f"| {s['case']} | {s['spacing_m']:g} | {walls_cell(s['wall_1_thread_s'], s.get('wall_1_thread_all_s'))} | "
                     f"{walls_cell(s['wall_2_threads_s'], s.get('wall_2_threads_all_s'))} | "
                     f"**{s['speedup_2_over_1']:.2f}** | {f(s['ppe_solve_speedup'], '{:.2f}')} | "
                     f"{f(s['non_solve_speedup'], '{:.2f}')} | {'yes' if s['same_steps_and_iterations'] else 'no'} | "
                     f"{f(s.get('core_transfer_ns_2_threads'), '{:.0f}')} |")
        L.append("")
        slow = [s for s in d["speedup"] if s["speedup_2_over_1"] < 1]
        two = [r for r in runs if r["threads"] == 2 and r.get("steps")]
        loads = [max(r["loadavg_1min_before"], r["loadavg_1min_after"]) for r in two]
        nproc = m.get("nproc") or 0
        if slow and loads:
            L.append(f"**Caution:** {len(slow)} of {len(d['speedup'])} configurations ran slower with 2 "
                     f"threads than with 1. The 1-minute load average around the 2-thread runs was "
                     f"{min(loads):.1f}-{max(loads):.1f} on {nproc} cores"
                     + (", i.e. more runnable threads than cores: an OpenMP thread that is descheduled "
                        "stalls every barrier of its team (the PPE solve has several per iteration), "
                        "so these figures measure the contention on the machine, not isph's scaling."
                        if max(loads) > nproc else ".")
                     + " Repeat on an idle machine before drawing conclusions about threads.")
            L.append("")

    # Resolution
    if d["resolution"]:
        L.append("## Growth with resolution (finest over coarsest spacing)")
        L.append("")
        L.append("| case | threads | spacings (m) | fluid particles ratio | mean PPE iterations ratio | cost per particle-step ratio |")
        L.append("|---|---:|---|---:|---:|---:|")
        for r in d["resolution"]:
            L.append(f"| {r['case']} | {r['threads']} | {r['coarsest_spacing_m']:g} -> {r['finest_spacing_m']:g} | "
                     f"{r['fluid_particles_ratio']:.1f} | {f(r['mean_iterations_ratio'], '{:.2f}')} | "
                     f"{r['per_particle_step_ratio']:.2f} |")
        L.append("")
    if d["marginal_memory"]:
        L.append("Marginal memory (difference of peak RSS over difference of fluid + wall particles, "
                 "coarsest to finest): " +
                 ", ".join(f"{x['case']} {x['threads']} thr {f(x['bytes_per_particle'], '{:.0f}')} B" for x in d["marginal_memory"]) +
                 " per particle.")
        L.append("")

    # Targets
    L.append("## Issue 4's targets, at the sizes run here")
    L.append("")
    L.append("Each row is taken from this invocation's runs; the scaling runs are a few steps from "
             "rest, so their PPE iteration counts are those of a near-hydrostatic flow.")
    L.append("")
    L.append("| target | measured here |")
    L.append("|---|---|")
    res_rows = [r for r in d["resolution"] if r["threads"] == 2] or d["resolution"]
    L.append("| mean PPE iterations, finest / coarsest <= 1.5 | " +
             (", ".join(f"{r['case']}: {f(r['mean_iterations_ratio'], '{:.2f}')}" for r in res_rows) or "–") + " |")
    L.append("| cost per particle-step, finest / coarsest <= 1.3 | " +
             (", ".join(f"{r['case']}: {r['per_particle_step_ratio']:.2f}" for r in res_rows) or "–") + " |")
    mm3 = [x for x in d["marginal_memory"] if any(r["case"] == x["case"] and r.get("dimensions") == 3 for r in runs)]
    L.append("| 3D memory <= 1.5 KB per particle | " +
             (", ".join(f"marginal {f(x['bytes_per_particle'], '{:.0f}')} B ({x['threads']} thr)" for x in mm3) or "–") + " |")
    chk = [r for r in runs if r.get("predicted_over_peak")]
    if chk:
        fin = max(chk, key=lambda r: r["particles_total"])
        L.append(f"| `isph check` predicts the peak within 15 % | largest run ({fin['case']} {fin['spacing_m']:g} m): "
                 f"estimate / peak = {fin['predicted_over_peak']:.2f} |")
    L.append("| 2 threads >= 1.7x faster than 1 (on the 2D flume case) | " +
             (", ".join(f"{s['case']} {s['spacing_m']:g} m: {s['speedup_2_over_1']:.2f}" for s in d["speedup"]) or "–") + " |")
    st_best = stream_best(res)
    bwr = [r for r in runs if r.get("ppe_matrix_bandwidth_GB_s") and r["threads"] in st_best]
    if bwr:
        big = max(bwr, key=lambda r: (r["threads"], r.get("ppe_matrix_bytes") or 0, r["particles_total"]))
        prod = big.get("ppe_product_bandwidth_GB_s")
        prod_text = (f"; the products alone {100 * prod / st_best[big['threads']]:.0f} %" if prod else "")
        # The run with the largest matrix (most particles) is the one whose matrix least fits
        # in the caches: its figure is the memory system's, the others' partly the caches'.
        wide = max(bwr, key=lambda r: (r["threads"], r["particles_total"]))
        wide_prod = wide.get("ppe_product_bandwidth_GB_s")
        wide_text = (f"; largest matrix ({wide['case']} {wide['spacing_m']:g} m): all passes "
                     f"{100 * wide['ppe_matrix_bandwidth_GB_s'] / st_best[wide['threads']]:.0f} %"
                     + (f", products {100 * wide_prod / st_best[wide['threads']]:.0f} %" if wide_prod else "")
                     if wide is not big else "")
        L.append(f"| PPE sparse products >= 50 % of STREAM | largest 2-thread run ({big['case']} {big['spacing_m']:g} m): "
                 f"all passes {100 * big['ppe_matrix_bandwidth_GB_s'] / st_best[big['threads']]:.0f} %{prod_text}{wide_text} "
                 "(lower bounds, table above) |")
    else:
        L.append("| PPE sparse products >= 50 % of STREAM | not measured |")
    L.append("")
    L.append("The comparison of preconditioners is `bench/run --ppe-solvers` (docs/benchmarks.md, "
             "section \"PPE preconditioners\").")
    return "\n".join(L)


def tables_path(results_path):
    """The tables file of a results file: the same path with .md for .json."""
    return os.path.splitext(results_path)[0] + ".md"


def write_tables(root, res, results_path):
    """Writes render()'s tables of `res` (read from results_path) to tables_path(results_path),
    beside the results file; returns that path."""
    rel = os.path.relpath(results_path, root)
    path = tables_path(results_path)
    text = (f"# Benchmark tables of `{rel}`\n\n"
            "Generated by `bench/run` from the results file named here (`bench/run --render FILE` "
            "writes them again); edits are overwritten. docs/benchmarks.md describes the tools, the "
            "cases and what the figures mean.\n\n" + render(res, rel))
    with open(path + ".tmp", "w") as f:
        f.write(text if text.endswith("\n") else text + "\n")
    os.replace(path + ".tmp", path)
    log(f"wrote {os.path.relpath(path, root)}")
    return path


def point_doc(root, tables, results_path):
    """Sets the section between the bench markers of docs/benchmarks.md to one line naming the
    tables file and its results file; the rest of the doc is left as it is. Does nothing (but
    say so) when the doc or its markers are missing, or the files are not in bench/results/."""
    doc = os.path.join(root, "docs", "benchmarks.md")
    resdir = os.path.join(root, "bench", "results")
    if os.path.dirname(os.path.realpath(tables)) != os.path.realpath(resdir):
        log(f"{os.path.relpath(doc, root)} left alone: {tables} is not in bench/results/")
        return
    try:
        with open(doc) as f:
            old = f.read()
    except OSError:
        log(f"{os.path.relpath(doc, root)} not found: left alone")
        return
    if DOC_BEGIN not in old or DOC_END not in old.split(DOC_BEGIN, 1)[1]:
        log(f"{os.path.relpath(doc, root)} has no bench markers: left alone")
        return
    line = (f"The tables of the latest `bench/run` are in `{os.path.relpath(tables, root)}` "
            f"(from `{os.path.relpath(results_path, root)}`).")
    pre, rest = old.split(DOC_BEGIN, 1)
    post = rest.split(DOC_END, 1)[1]
    text = pre + DOC_BEGIN + "\n" + line + "\n" + DOC_END + post
    if text == old:
        return
    with open(doc + ".tmp", "w") as f:
        f.write(text)
    os.replace(doc + ".tmp", doc)
    log(f"wrote {os.path.relpath(doc, root)} (pointer to {os.path.relpath(tables, root)})")


def write_doc(root, res, results_path, point=True):
    """The tables of `res` beside its results file, and (point) docs/benchmarks.md's pointer to
    them."""
    tables = write_tables(root, res, results_path)
    if point:
        point_doc(root, tables, results_path)


# ---------------------------------------------------------------------------------------------


def main():
    global TMP, OMP_WAIT_POLICY, GOMP_SPINCOUNT, MALLOC_HUGE_PAGES
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap.add_argument("--isph", default=None, help="binary to benchmark (default ROOT/build/isph)")
    ap.add_argument("--quick", action="store_true", help="tiny smoke run of the harness itself")
    ap.add_argument("--render", metavar="FILE",
                    help="only write the tables of results file FILE (beside it, .md) and point "
                    "docs/benchmarks.md at them")
    ap.add_argument("--keep", action="store_true", help="keep the run folders")
    ap.add_argument("--no-docs", action="store_true",
                    help="do not touch docs/benchmarks.md (the tables file is still written)")
    ap.add_argument("--omp-wait-policy", choices=["passive", "active"], default=None,
                    help="set OMP_WAIT_POLICY for the runs (default: leave the environment as it is); "
                    "passive helps on a machine shared with other work")
    ap.add_argument("--omp-spin-count", type=int, default=None, metavar="N",
                    help="set GOMP_SPINCOUNT=N for the runs (libgomp: an idle thread polls N rounds, "
                    "then sleeps); scripts/omp-env.sh's 10000 is what the README's commands use")
    ap.add_argument("--no-malloc-huge-pages", action="store_true",
                    help="leave GLIBC_TUNABLES as it is; by default the runs get "
                    "glibc.malloc.hugetlb=1 (2 MB pages), as scripts/malloc-env.sh gives the "
                    "README's commands (docs/running.md, \"Memory pages\")")
    ap.add_argument("--note", default="The machine was shared with other work while these runs "
                    "were made (2 cores, other builds and tests running), so absolute times "
                    "and especially the 2-thread figures are pessimistic and noisy.",
                    help="a note on the machine's state, printed in bold in the tables file")
    ap.add_argument("--pairs", type=int, default=2, metavar="N",
                    help="run each 1-thread/2-thread configuration N times, the two thread counts "
                         "alternating; speed-ups and every derived figure use the fastest run of "
                         "each (the least disturbed on a shared machine), all runs are kept in "
                         "the results file (default 2; on a shared machine single runs minutes "
                         "apart can differ widely)")
    ap.add_argument("--ppe-solvers", action="store_true",
                    help="run the PPE preconditioner comparison instead (bench/ppe_bench.py)")
    ap.add_argument("--ppe-render", metavar="FILE",
                    help="only regenerate the PPE preconditioner section of docs/benchmarks.md")
    a = ap.parse_args()
    root = os.path.abspath(a.root)
    OMP_WAIT_POLICY = a.omp_wait_policy
    if a.omp_spin_count is not None and a.omp_spin_count < 0:
        ap.error(f"--omp-spin-count must be >= 0, got {a.omp_spin_count}")
    GOMP_SPINCOUNT = a.omp_spin_count
    MALLOC_HUGE_PAGES = not a.no_malloc_huge_pages

    if a.ppe_solvers or a.ppe_render:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        import ppe_bench
        if OMP_WAIT_POLICY:
            os.environ["OMP_WAIT_POLICY"] = OMP_WAIT_POLICY
        if GOMP_SPINCOUNT is not None:
            os.environ["GOMP_SPINCOUNT"] = str(GOMP_SPINCOUNT)
        if MALLOC_HUGE_PAGES:
            os.environ["GLIBC_TUNABLES"] = with_huge_pages(os.environ.get("GLIBC_TUNABLES"))
        return ppe_bench.main(root, quick=a.quick, render_file=a.ppe_render, no_docs=a.no_docs)

    if a.render:
        with open(a.render) as f:
            res = json.load(f)
        write_doc(root, res, os.path.abspath(a.render), point=not a.no_docs)
        return 0

    cfg = QUICK if a.quick else FULL
    stamp = time.strftime("%Y%m%d-%H%M%S")
    TMP = os.path.join(root, "bench", "results", f"tmp-{stamp}")
    os.makedirs(TMP, exist_ok=True)
    src_bin = a.isph or os.path.join(root, "build", "isph")
    if not os.access(src_bin, os.X_OK):
        log(f"no executable {src_bin}; run bash scripts/build.sh")
        return 1
    # A private copy, so that a rebuild by someone else during the run cannot change it.
    isph = os.path.join(TMP, "isph")
    shutil.copy2(src_bin, isph)

    t_start = time.monotonic()
    res = {
        "schema": 1,
        "quick": a.quick,
        "started": datetime.datetime.now().isoformat(timespec="seconds"),
        "machine": machine_info(),
        "git": git_info(root),
        "binary": os.path.relpath(src_bin, root) if src_bin.startswith(root) else src_bin,
        "loadavg_start": os.getloadavg(),
        "shared_machine_note": a.note,
        "omp_environment": {k: v for k, v in run_env().items() if k.startswith(("OMP_", "GOMP_"))},
        "malloc_environment": {k: v for k, v in run_env().items() if k == "GLIBC_TUNABLES"},
        "transparent_huge_pages": transparent_huge_pages(),
        "config": cfg,
    }
    log(f"machine: {res['machine']['nproc']} x {res['machine']['model_name']}, load {res['loadavg_start'][0]:.2f}")

    res["stream"] = stream_probe(root, cfg["stream_threads"], cfg.get("stream_n"))
    transfer_exe = core_transfer_build(root)
    res["core_transfer"] = core_transfer_sample(transfer_exe)
    if res["core_transfer"] and "best_one_way_ns" in res["core_transfer"]:
        log(f"core-to-core transfer: best {res['core_transfer']['best_one_way_ns']:.0f} ns one way")

    runs = []
    for case in cfg["cases"]:
        for sp in case["spacings"]:
            # Configurations with both thread counts run in alternating 1/2-thread pairs.
            pairs = max(1, a.pairs) if len(case["threads"]) > 1 else 1
            for rep in range(pairs):
              for th in case["threads"]:
                outdir = os.path.join(TMP, "runs", f"{case['key']}_dp{sp:g}_t{th}_r{rep}")
                log(f"{case['key']} dp={sp:g} m end={case['end_time']} s threads={th}"
                    + (f" (pair {rep + 1} of {pairs})" if pairs > 1 else "") + " ...")
                # Where the two threads' cores are just before a 2-thread run (the host moves them).
                transfer = core_transfer_sample(transfer_exe, 20000, 3) if th == 2 else None
                r = one_run(root, isph, case, sp, th, outdir)
                r["repeat"] = rep
                if transfer and "best_one_way_ns" in transfer:
                    r["core_transfer_ns_before"] = transfer["best_one_way_ns"]
                runs.append(r)
                if r.get("steps"):
                    log(f"  {r['particles_fluid']} fluid + {r['particles_wall']} wall, {r['steps']} steps, "
                        f"{r['wall_time_s']:.1f} s, PPE it {r['ppe_mean_iterations']:.1f}/{r['ppe_max_iterations']}, "
                        f"peak {r['peak_rss_bytes'] / 1e6 if r['peak_rss_bytes'] else float('nan'):.1f} MB")
                else:
                    log(f"  FAILED, exit status {r['exit_status']}: {r.get('stderr_tail', '')[-300:]}")
    res["runs"] = runs
    # The probe again after the cases: on a shared host the probe's result moves widely between
    # invocations and within one, so each ratio takes the better of the two.
    res["stream_end"] = stream_probe(root, cfg["stream_threads"], cfg.get("stream_n"))
    res["core_transfer_end"] = core_transfer_sample(transfer_exe)
    res["derived"] = derive(runs)
    res["loadavg_end"] = os.getloadavg()
    res["harness_seconds"] = time.monotonic() - t_start

    resdir = os.path.join(root, "bench", "results")
    if a.quick:
        path = os.path.join(resdir, "tmp-quick.json")
    else:
        path = os.path.join(resdir, f"{time.strftime('%Y-%m-%d')}-{res['git']['short_hash']}.json")
    with open(path + ".tmp", "w") as f:
        json.dump(res, f, indent=1)
        f.write("\n")
    os.replace(path + ".tmp", path)
    log(f"wrote {os.path.relpath(path, root)}")
    # The tables always (tmp-quick.md for --quick, a smoke test of the rendering); the doc's
    # pointer only for a full run.
    write_doc(root, res, path, point=not a.no_docs and not a.quick)
    if not a.keep:
        shutil.rmtree(TMP, ignore_errors=True)
    else:
        log(f"run folders kept in {os.path.relpath(TMP, root)}")
    return 0


TMP = "/tmp"
OMP_WAIT_POLICY = None
GOMP_SPINCOUNT = None
MALLOC_HUGE_PAGES = True

if __name__ == "__main__":
    sys.exit(main())
