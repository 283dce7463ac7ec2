#!/usr/bin/python3
"""Plot an isph output folder: front position, gauge levels, probe pressures, forces, and
particle snapshots of the flow around each force body.

Usage: /usr/bin/python3 tools/plot_run.py OUT_DIR   (writes OUT_DIR/figures/*.png)
Needs Debian's python3-matplotlib and python3-numpy (system interpreter); reads the VTK frames
with python3-vtk9 if installed, else with its own parser (tools/isph_vtu.py).

Figures (each only if its data exist):
  front.png          bore front x and PPE iterations against time (series.csv)
  gauges.png         gauge levels (gauges.csv);  probes.png  probe pressures (probes.csv)
  forces.png         per force component of each body with measure_force = true: raw, low-pass
                     filtered and wall-guard part (forces.csv)
  impact.png         F_x against time on top, with the frames below it marked; below, the
                     particles (fluid coloured by pressure, walls grey) around the body at the
                     first contact (the first time the low-passed F_x reaches 10 % of its peak,
                     as bench/loads_study.py defines it) and at the peak of |low-passed F_x|
  flow_contact.png   the first-contact snapshot alone;  flow_peak.png  the peak snapshot alone
The snapshots use the frame of OUT_DIR/particles.pvd nearest each time (its own time is in the
title); a run without frames at those times (output.vtk_interval = 0) gets no snapshots.
With several force bodies, the second and later ones' impact and flow files end in _<body>.
"""
import json
import math
import os
import re
import sys
import tomllib
import traceback

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from isph_csv import read_csv  # noqa: E402
import isph_vtu  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.gridspec import GridSpec  # noqa: E402

CONTACT_SHARE = 0.1  # first contact: |F_x lp| reaches this share of its peak (bench/loads_study.py)
UPSTREAM_M, DOWNSTREAM_M, HEIGHT_M = 0.6, 0.3, 0.5  # snapshot window around the body
COMPONENT_NAMES = {"fx": "horizontal force", "fy": "transverse force", "fz": "vertical force"}
PARTS = ("pressure", "viscous", "collision", "guard")


def unit_label(suffix):
    """'N_per_m' -> 'N/m', 'N' -> 'N'."""
    return suffix.replace("_per_", "/")


def symbol(comp):
    """'fx' -> '$F_x$'."""
    return f"$F_{comp[1]}$"


def save(fig, path, written, dpi=120):
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    written.append(path)


def force_columns(d, body):
    """{comp: {'raw': col, 'lp': col, 'hz': str, 'guard': col, 'unit': 'N/m'}} of one body's
    force components in forces.csv (columns <body>_<comp>[_<part>|_lp<hz>]_<N|N_per_m>)."""
    pat = re.compile(re.escape(body) + r"_(f[xyz])(?:_(lp[0-9.eE+-]+|" + "|".join(PARTS)
                     + r"))?_(N|N_per_m)$")
    comps = {}
    for c in d:
        m = pat.match(c)
        if not m:
            continue
        comp, part, unit = m.groups()
        e = comps.setdefault(comp, {"unit": unit_label(unit)})
        if part is None:
            e["raw"] = c
        elif part.startswith("lp"):
            e.setdefault("lp", c)  # the first filter if there were several
            e.setdefault("hz", part[2:])
        else:
            e[part] = c
    return {k: v for k, v in sorted(comps.items()) if "raw" in v}


def force_bodies(case, d, summary):
    """Names of the bodies with measure_force = true, in the case's order."""
    names = [w.get("name") for w in case.get("wall", []) if w.get("measure_force")]
    if not names and summary:
        names = list(summary.get("forces", {}))
    return [n for n in names if n and force_columns(d, n)]


def plot_forces(d, bodies, dims, fig_dir, written):
    rows = [(b, comp, e) for b in bodies for comp, e in force_columns(d, b).items()]
    if not rows:
        return
    t = np.asarray(d["time_s"])
    per = " per metre of width" if dims == 2 else ""
    fig, ax = plt.subplots(len(rows), 1, figsize=(8, 3.2 * len(rows)), sharex=True, squeeze=False)
    for k, (body, comp, e) in enumerate(rows):
        a, s = ax[k][0], symbol(comp)
        a.plot(t, d[e["raw"]], lw=0.5, color="0.6", label=f"raw {s} (all parts)")
        if "lp" in e:
            a.plot(t, d[e["lp"]], lw=1.6, color="C0",
                   label=f"{s}, {e['hz']} Hz low-pass (zero-phase)")
        guard = e.get("guard")
        if guard and np.nanmax(np.abs(d[guard])) > 0:
            a.plot(t, d[guard], lw=0.5, color="C3", label=f"wall-guard part of {s} (raw)")
        a.set_ylabel(f"{s} [{e['unit']}]")
        a.set_title(f"{body}: {COMPONENT_NAMES[comp]} {s}{per}", fontsize=10)
        a.axhline(0, color="k", lw=0.4)
        a.legend(fontsize=7, loc="upper left")
    ax[-1][0].set_xlabel("time [s]")
    fig.tight_layout()
    save(fig, os.path.join(fig_dir, "forces.png"), written)


# ---------------------------------------------------------------- particle snapshots


def body_section(wall, dims):
    """The body's x-z outline (closed polygon, k x 2) and, in 3D, its y range."""
    if "polygon" in wall:
        xz = np.array(wall["polygon"], float)
        ext = wall.get("extrude")
        yr = (ext["from"], ext["to"]) if dims == 3 and ext else None
    else:
        lo, hi = np.array(wall["box"]["min"], float), np.array(wall["box"]["max"], float)
        (x0, z0), (x1, z1) = (lo[[0, -1]], hi[[0, -1]])
        xz = np.array([[x0, z0], [x1, z0], [x1, z1], [x0, z1]])
        yr = (lo[1], hi[1]) if dims == 3 else None
    return np.vstack([xz, xz[:1]]), yr


def events(t, lp):
    """(first-contact time, peak time, peak value of |lp|) or None if lp is never non-zero."""
    a = np.abs(np.nan_to_num(lp))
    peak = a.max() if len(a) else 0.0
    if not peak > 0:
        return None
    first = np.nonzero(a >= CONTACT_SHARE * peak)[0][0]
    return t[first], t[int(np.argmax(a))], peak


def load_frame(path, dims, yr, dp):
    """x, z, pressure, is_fluid of one frame (3D: the slab of one spacing at the body's mid y)."""
    points, arrays = isph_vtu.read_vtu(path)
    x, z = points[:, 0], points[:, 2]  # 2D frames hold x 0 z
    keep = np.ones(len(x), bool)
    if dims == 3 and len(x):
        # One layer of particles: those within dp/2 of the particle nearest the body's mid y.
        y = points[:, 1]
        mid = 0.5 * (yr[0] + yr[1]) if yr else 0.5 * (y.min() + y.max())
        y0 = y[np.argmin(np.abs(y - mid))]
        keep = np.abs(y - y0) < 0.5 * dp
    kind = arrays.get("kind", np.zeros(len(x), np.uint8))
    p = arrays.get("pressure_Pa", np.full(len(x), np.nan))
    return x[keep], z[keep], p[keep], kind[keep] == 0


def draw_snapshot(a, frame, window, outline, vmin, vmax):
    """Scatter one frame into axes `a` (marker sizes are set later by fit_markers)."""
    x, z, p, fluid = frame
    x0, x1, z0, z1 = window
    m = (x >= x0 - 0.05) & (x <= x1 + 0.05) & (z >= z0 - 0.05) & (z <= z1 + 0.05)
    w, f = m & ~fluid, m & fluid
    walls = a.scatter(x[w], z[w], s=1, c="0.6", marker="s", linewidths=0)
    sc = a.scatter(x[f], z[f], s=1, c=p[f], cmap="viridis", vmin=vmin, vmax=vmax, linewidths=0)
    a.plot(outline[:, 0], outline[:, 1], color="k", lw=0.8)
    a.set_xlim(x0, x1)
    a.set_ylim(z0, z1)
    a.set_aspect("equal", adjustable="box")
    a.set_xlabel("x [m]")
    a.set_ylabel("z [m]")
    return sc, (walls, sc)


def colorbar_beside(fig, a, mappable, extend, label):
    """A colour bar as tall as axes `a` once its aspect is applied, just right of it."""
    fig.canvas.draw()
    box = a.get_position()
    cb = fig.colorbar(mappable, cax=fig.add_axes([box.x1 + 0.01, box.y0, 0.012, box.height]),
                      extend=extend)
    cb.set_label(label)


def fit_markers(fig, items, dp):
    """Set each scatter's markers to the particle spacing on paper; returns a dpi at which one
    spacing covers at least 3 pixels (120-300)."""
    fig.canvas.draw()
    best = 300.0
    for a, handles in items:
        box = a.get_window_extent()
        pts_per_m = box.width / fig.dpi * 72 / (a.get_xlim()[1] - a.get_xlim()[0])
        d = dp * pts_per_m
        walls, fluid = handles
        walls.set_sizes([(1.15 * d) ** 2])  # squares a little wider than dp: a solid band
        fluid.set_sizes([d * d])
        best = min(best, max(120.0, 3 * 72 / d))
    return min(300.0, best)


def plot_snapshots(out, case, d, body, fx, dims, fig_dir, written, suffix):
    """impact.png, flow_contact.png and flow_peak.png for one body, or a printed note why not."""
    t = np.asarray(d["time_s"])
    if "lp" not in fx:
        print(f"plot_run: {body}: no low-passed F_x in forces.csv; no snapshots")
        return
    lp, raw = np.asarray(d[fx["lp"]]), np.asarray(d[fx["raw"]])
    ev = events(t, lp) if np.nanmax(np.abs(raw)) > 0 else None
    if ev is None:
        print(f"plot_run: {body}: F_x is zero throughout (no contact): no flow snapshots")
        return
    t_contact, t_peak, peak = ev
    pvd = os.path.join(out, "particles.pvd")
    interval = case.get("output", {}).get("vtk_interval", None)
    frames = isph_vtu.read_pvd(pvd) if os.path.exists(pvd) else []
    frames = [(ft, f) for ft, f in frames if os.path.exists(f) and math.isfinite(ft)]
    if interval == 0 or not frames:
        why = "output.vtk_interval = 0" if interval == 0 else "no VTK frames in particles.pvd"
        print(f"plot_run: {why}: no flow snapshots for {body} (impact, flow_contact, flow_peak)")
        return
    ft = np.array([f[0] for f in frames])
    picks = [int(np.argmin(np.abs(ft - target))) for target in (t_contact, t_peak)]
    # A frame further than one output interval from its event belongs to another moment.
    tol = 1.01 * interval if interval else 0.1
    far = [abs(ft[i] - tt) for i, tt in zip(picks, (t_contact, t_peak)) if abs(ft[i] - tt) > tol]
    if far:
        print(f"plot_run: the nearest VTK frame is {max(far):.3g} s from the first contact or the "
              f"peak of {body}'s F_x; no flow snapshots")
        return

    wall = next(w for w in case["wall"] if w.get("name") == body)
    outline, yr = body_section(wall, dims)
    dp = float(case["particles"]["spacing"])
    data = [load_frame(frames[i][1], dims, yr, dp) for i in picks]
    if not all(len(f[0]) for f in data):
        print(f"plot_run: a VTK frame holds no particles: no flow snapshots for {body}")
        return
    allx = np.concatenate([f[0] for f in data])
    allz = np.concatenate([f[1] for f in data])
    gx0, gx1 = outline[:, 0].min(), outline[:, 0].max()
    x0 = max(gx0 - UPSTREAM_M, allx.min() - dp)
    x1 = min(gx1 + DOWNSTREAM_M, allx.max() + dp)
    inx = (allx >= x0) & (allx <= x1)
    z0 = (allz[inx].min() if inx.any() else outline[:, 1].min()) - dp
    layers = case.get("boundary", {}).get("wall_layers", 3)
    # The bed's wall layers, then 0.5 m above the bed, or up to just above a taller body.
    z1 = max(z0 + HEIGHT_M + layers * dp, outline[:, 1].max() + 0.1)
    z1 = min(z1, allz.max() + dp)
    window = (x0, x1, z0, z1)
    pw = np.concatenate([f[2][(f[0] >= x0) & (f[0] <= x1) & (f[1] >= z0) & (f[1] <= z1) & f[3]]
                         for f in data])
    pw = pw[np.isfinite(pw)]
    vmax = max(1.0, float(np.percentile(pw, 99.5))) if len(pw) else 1.0
    vmin = min(0.0, float(np.percentile(pw, 0.5))) if len(pw) else 0.0
    extend = "max" if len(pw) and pw.max() > vmax else "neither"

    s = symbol("fx")
    hz, unit = fx.get("hz", "?"), fx["unit"]
    slab = (f", the particle layer at y = {0.5 * (yr[0] + yr[1]):.3g} m" if dims == 3 and yr else
            ", one particle layer at mid y" if dims == 3 else "")
    labels = [
        f"(a) first contact: the {hz} Hz low-passed {s} reaches {CONTACT_SHARE:.0%} of its peak"
        f" at t = {t_contact:.3f} s",
        f"(b) peak of the low-passed |{s}|: {s} = {np.interp(t_peak, t, lp):.3g} {unit}"
        f" at t = {t_peak:.3f} s",
    ]
    titles = [f"{lab}\nframe t = {ft[i]:.3f} s{slab}" for lab, i in zip(labels, picks)]
    cbar_label = "fluid gauge pressure [Pa]"
    legend = (f"fluid particles coloured by pressure, wall particles grey, black line: the outline"
              f" of {body}; dp = {dp:g} m")

    # Combined figure: force history on top, the two snapshots below.
    fig = plt.figure(figsize=(13, 7.6))
    gs = GridSpec(2, 2, figure=fig, height_ratios=[1, 1.1], hspace=0.32, wspace=0.14,
                  left=0.06, right=0.92, top=0.95, bottom=0.09)
    fig.text(0.5, 0.01, legend, ha="center", fontsize=8)
    top = fig.add_subplot(gs[0, :])
    top.plot(t, raw, lw=0.5, color="0.6", label=f"raw {s} (all parts)")
    top.plot(t, lp, lw=1.6, color="C0", label=f"{s}, {hz} Hz low-pass (zero-phase)")
    top.axhline(0, color="k", lw=0.4)
    top.axhline(CONTACT_SHARE * peak * np.sign(lp[np.argmax(np.abs(lp))]), color="C0", lw=0.6,
                ls=":", label=f"{CONTACT_SHARE:.0%} of the low-pass peak")
    for tag, i, te, col in (("a", picks[0], t_contact, "C2"), ("b", picks[1], t_peak, "C3")):
        top.axvline(ft[i], color=col, lw=1.2, ls="--", label=f"frame ({tag}), t = {ft[i]:.3f} s")
        top.plot([te], [np.interp(te, t, lp)], "o", color=col, ms=5)
    lo = max(t[0], t_contact - 0.5)
    top.set_xlim(lo, t[-1])
    top.set_xlabel("time [s]")
    top.set_ylabel(f"{s} [{unit}]")
    per = " per metre of width" if dims == 2 else ""
    top.set_title(f"{case.get('case', {}).get('name', '')}: {body}'s horizontal force {s}{per}"
                  f" (from t = {lo:.2f} s; dots: the events, dashed: the frames below)", fontsize=10)
    top.legend(fontsize=7, loc="best")
    items, sc = [], None
    for k in range(2):
        a = fig.add_subplot(gs[1, k])
        sc, handles = draw_snapshot(a, data[k], window, outline, vmin, vmax)
        a.set_title(titles[k], fontsize=9)
        items.append((a, handles))
    colorbar_beside(fig, items[-1][0], sc, extend, cbar_label)
    dpi = fit_markers(fig, items, dp)
    save(fig, os.path.join(fig_dir, f"impact{suffix}.png"), written, dpi=max(130, dpi))

    for k, name in enumerate(("flow_contact", "flow_peak")):
        fig, a = plt.subplots(figsize=(9, 5.2))
        sc, handles = draw_snapshot(a, data[k], window, outline, vmin, vmax)
        a.set_title(f"{case.get('case', {}).get('name', '')}, {body}: " + titles[k][4:], fontsize=9)
        fig.subplots_adjust(left=0.08, right=0.89, bottom=0.12, top=0.9)
        fig.text(0.5, 0.015, legend, ha="center", fontsize=8)
        colorbar_beside(fig, a, sc, extend, cbar_label)
        dpi = fit_markers(fig, [(a, handles)], dp)
        save(fig, os.path.join(fig_dir, f"{name}{suffix}.png"), written, dpi=dpi)


# ---------------------------------------------------------------- main


def main(out):
    fig_dir = os.path.join(out, "figures")
    os.makedirs(fig_dir, exist_ok=True)
    written = []
    summary_path = os.path.join(out, "summary.json")
    summary = json.load(open(summary_path)) if os.path.exists(summary_path) else {}
    case_path = os.path.join(out, "case.resolved.toml")
    case = tomllib.load(open(case_path, "rb")) if os.path.exists(case_path) else {}
    dims = summary.get("dimensions", case.get("case", {}).get("dimensions", 2))
    name = summary.get("case", case.get("case", {}).get("name", os.path.basename(out)))

    path = os.path.join(out, "series.csv")
    if os.path.exists(path):
        s = read_csv(path)
        fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        ax[0].plot(s["time_s"], s["front_x_m"])
        ax[0].set_ylabel("front x [m]")
        ax[0].set_title(f"{name}: bore front and PPE iterations")
        ax[1].plot(s["time_s"], s["ppe_iterations"])
        ax[1].set_ylabel("PPE iterations")
        ax[1].set_xlabel("time [s]")
        fig.tight_layout()
        save(fig, os.path.join(fig_dir, "front.png"), written)
    for stem, unit in (("gauges", "level [m]"), ("probes", "gauge pressure [Pa]")):
        path = os.path.join(out, stem + ".csv")
        if not os.path.exists(path):
            continue
        d = read_csv(path)
        if len(d) <= 1:
            continue
        fig, ax = plt.subplots(figsize=(7, 4))
        for col, values in d.items():
            if col != "time_s":
                ax.plot(d["time_s"], values, label=col)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(unit)
        ax.legend()
        fig.tight_layout()
        save(fig, os.path.join(fig_dir, stem + ".png"), written)

    path = os.path.join(out, "forces.csv")
    if not os.path.exists(path):
        print("plot_run: no forces.csv (no wall with measure_force = true): no force figures")
    else:
        d = {k: np.asarray(v) for k, v in read_csv(path).items()}
        bodies = force_bodies(case, d, summary)
        if not bodies or len(d.get("time_s", [])) == 0:
            print("plot_run: forces.csv has no force rows or columns: no force figures")
        else:
            plot_forces(d, bodies, dims, fig_dir, written)
            if not case.get("wall"):
                print("plot_run: no case.resolved.toml: no flow snapshots")
            for k, body in enumerate(bodies if case.get("wall") else []):
                fx = force_columns(d, body).get("fx")
                if not fx:
                    continue
                try:
                    plot_snapshots(out, case, d, body, fx, dims, fig_dir, written,
                                   "" if k == 0 else f"_{body}")
                except Exception:  # a figure must not fail the run's job: say so, go on
                    traceback.print_exc()
                    print(f"plot_run: warning: the flow snapshots of {body} failed (above)",
                          file=sys.stderr)
    for p in written:
        print("wrote", p)
    print("figures in", fig_dir)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
