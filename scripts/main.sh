#!/usr/bin/env bash
# The main job: build isph and run the seed case (the founding paper's flume, 2D, dp = 0.01 m),
# then write its summary and figures into out/flume_2d/. Installs missing Debian packages first.
# Idempotent. ISPH_MAIN_CASE=path/to/case.toml runs another case.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# Idle OpenMP threads spin briefly, then sleep, unless the user chose (scripts/omp-env.sh).
source "$root/scripts/omp-env.sh"
# glibc's allocator uses 2 MB pages unless the user chose (scripts/malloc-env.sh).
source "$root/scripts/malloc-env.sh"
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/build.sh" "$root/build"
case_file="${ISPH_MAIN_CASE:-$root/examples/nakao2011/flume_2d.toml}"
name="$(basename "$case_file" .toml)"
out="$root/out/$name"
"$root/build/isph" run "$case_file" --out "$out" --overwrite
/usr/bin/python3 "$root/tools/plot_run.py" "$out"
echo "isph: summary in $out/summary.json, figures in $out/figures/"
