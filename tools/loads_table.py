#!/usr/bin/python3
"""Markdown tables of bench/loads_study.py results (docs/seed-case.md's "Convergence and scatter").

    /usr/bin/python3 tools/loads_table.py bench/results/A-loads.json [B-loads.json ...]

Merges the groups of every file (a later file's group of the same spacing and CFL replaces an
earlier one) and prints, per (spacing, CFL), the mean +- sample standard deviation over the
ensemble's members of each figure, the member count, and the change of the means between
successive spacings at the first CFL.
"""
import json
import sys

COLUMNS = [
    ("front_speed_m_s", "U at G1, 5 mm (m/s)", "{:.3f}"),
    ("front_rule_speed_m_s", "U at G1, front rule (m/s)", "{:.3f}"),
    ("fx_lp_peak", "F_x peak, 15 Hz (N/m)", "{:.1f}"),
    ("fz_lp_peak", "F_z peak, 15 Hz (N/m)", "{:.1f}"),
    ("fx_raw_peak", "F_x peak, raw (N/m)", "{:.0f}"),
    ("fx_impulse_0p3s", "F_x impulse, first 0.3 s (N s/m)", "{:.2f}"),
    ("fx_guard_impulse_0p3s", "of it the wall guard's (N s/m)", "{:.2f}"),
]


def cell(stat, fmt):
    if not stat:
        return "–"
    if stat.get("std") is None:
        return fmt.format(stat["mean"])
    return f"{fmt.format(stat['mean'])} ± {fmt.format(stat['std'])}"


def main(paths):
    groups = {}
    for path in paths:
        for g in json.load(open(path))["groups"]:
            if g["members"] > 0:
                groups[(g["spacing_m"], g["cfl"])] = g
    keys = sorted(groups, key=lambda k: (k[1], -k[0]))
    head = ["dp (m)", "CFL", "n"] + [c[1] for c in COLUMNS] + ["raw / filtered F_x"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for k in keys:
        g = groups[k]
        ratio = ""
        if g.get("fx_raw_peak") and g.get("fx_lp_peak"):
            ratio = f"{g['fx_raw_peak']['mean'] / g['fx_lp_peak']['mean']:.2f}"
        row = [f"{k[0]:g}", f"{k[1]:g}", str(g["members"])]
        row += [cell(g.get(c[0]), c[2]) for c in COLUMNS] + [ratio]
        print("| " + " | ".join(row) + " |")
    first_cfl = min(k[1] for k in keys)
    spacings = sorted((k[0] for k in keys if k[1] == first_cfl), reverse=True)
    for a, b in zip(spacings, spacings[1:]):
        ga, gb = groups[(a, first_cfl)], groups[(b, first_cfl)]
        parts = []
        for key, label, _ in COLUMNS:
            if ga.get(key) and gb.get(key) and ga[key]["mean"]:
                parts.append(f"{label.split(' (')[0]} {100 * (gb[key]['mean'] / ga[key]['mean'] - 1):+.1f} %")
        print(f"\nFrom dp {a:g} to {b:g} m (CFL {first_cfl:g}): " + "; ".join(parts) + ".")


if __name__ == "__main__":
    main(sys.argv[1:])
