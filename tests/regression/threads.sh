#!/usr/bin/env bash
# Reproducibility (issue 5): the same case gives bit-identical series, forces and frames with 1
# and 2 OpenMP threads (every reduction runs in a fixed order, the tank's load with its
# collision and wall-guard parts too, which act from about 0.15 s; docs/running.md).
set -u
isph="$1"; src="$2"; out="$3"
rm -rf "$out"; mkdir -p "$out"
# The 2-thread run with its own spin count and 2 MB allocator pages, the 1-thread run with 4 KB
# pages: summary.json must record both settings (docs/outputs.md), and neither how idle threads
# wait nor the page size may change the bits.
for n in 1 2; do
  GLIBC_TUNABLES=glibc.malloc.hugetlb=$((n - 1)) GOMP_SPINCOUNT=$((1233 + n)) "$isph" run "$src/cases/dambreak_2d.toml" --out "$out/t$n" --quiet --threads "$n" \
    --set case.end_time=0.2 --set output.vtk_interval=0.05 --set wall.tank.measure_force=true \
    || { echo "FAIL: run with $n threads"; exit 1; }
done
fail=0
grep -q '"GOMP_SPINCOUNT": "1235"' "$out/t2/summary.json" ||
  { echo "FAIL: summary.json's build.omp_environment does not give GOMP_SPINCOUNT=1235"; fail=1; }
grep -q '"GLIBC_TUNABLES": "glibc.malloc.hugetlb=1"' "$out/t2/summary.json" ||
  { echo "FAIL: summary.json's build.malloc_environment does not give the GLIBC_TUNABLES set"; fail=1; }
grep -Eq '"transparent_huge_pages": "(always|madvise|never|unknown)"' "$out/t2/summary.json" ||
  { echo "FAIL: summary.json's build.transparent_huge_pages is missing or not a kernel mode"; fail=1; }
for f in series.csv gauges.csv probes.csv forces.csv; do
  cmp -s "$out/t1/$f" "$out/t2/$f" || { echo "FAIL: $f differs between 1 and 2 threads"; fail=1; }
done
for f in "$out"/t1/vtk/*.vtu; do
  cmp -s "$f" "$out/t2/vtk/$(basename "$f")" || { echo "FAIL: $(basename "$f") differs"; fail=1; }
done
[ $fail -eq 0 ] && echo "ok   1 and 2 threads bit-identical"
exit $fail
