#!/usr/bin/env bash
# kill -9 regression (issue 5): a run killed with SIGKILL at random moments (a bounded count,
# fixed seed) leaves every file in its output folder complete or absent (the only other files
# are the hidden temporaries ".<name>.tmp.<pid>" of an atomic write, removed by the next run),
# the latest checkpoint restarts, and the run finished through all the kills equals a run that
# was never killed, bit for bit.
set -u
isph="$1"; src="$2"; out="$3"
rm -rf "$out"; mkdir -p "$out"
case_file="$src/cases/dambreak_2d.toml"
common=(--quiet --set case.end_time=0.12 --set output.checkpoint_interval=0.01
        --set output.vtk_interval=0.01 --set output.series_interval=0.002)
kills=${ISPH_KILL_COUNT:-6}
RANDOM=20261214 # fixed seed: the same kill moments every run of the test
fail=0
source "$src/tests/regression/lib/complete.bash"
"$isph" run "$case_file" --out "$out/straight" "${common[@]}" || { echo "FAIL: straight run"; exit 1; }
run="$out/killed"
for k in $(seq 1 "$kills"); do
  args=("${common[@]}")
  # Killed before its first checkpoint: the folder holds a partial run, begun afresh.
  if [ -s "$run/checkpoints/latest" ]; then args+=(--restart "$run/checkpoints/latest"); else args+=(--overwrite); fi
  "$isph" run "$case_file" --out "$run" "${args[@]}" 2> "$out/kill_$k.log" &
  pid=$!
  ms=$((800 + RANDOM % 2400)) # 0.8 .. 3.2 s: start-up, steps, frames and checkpoints alike
  delay=$(printf "%d.%03d" $((ms / 1000)) $((ms % 1000)))
  sleep "$delay"
  if kill -KILL "$pid" 2>/dev/null; then
    wait "$pid" 2>/dev/null
    complete "$run" && echo "ok   kill $k after $delay s: all files complete ($(find "$run" -name '.*.tmp.*' | wc -l) temporaries); latest = $(cat "$run/checkpoints/latest" 2>/dev/null || echo none)" || fail=1
  else
    wait "$pid"; echo "note: run $k finished before its kill at $delay s"
  fi
done
args=("${common[@]}")
if [ -s "$run/checkpoints/latest" ]; then args+=(--restart "$run/checkpoints/latest"); else args+=(--overwrite); fi
"$isph" run "$case_file" --out "$run" "${args[@]}" || { echo "FAIL: the final restart"; exit 1; }
[ -z "$(find "$run" -name '.*.tmp.*')" ] || { echo "FAIL: temporaries left after a complete run"; fail=1; }
for f in series.csv gauges.csv probes.csv particles.pvd; do
  cmp -s "$run/$f" "$out/straight/$f" || { echo "FAIL: $f differs from the run that was never killed"; fail=1; }
done
for f in "$out"/straight/vtk/*.vtu; do
  cmp -s "$f" "$run/vtk/$(basename "$f")" || { echo "FAIL: $(basename "$f") differs"; fail=1; }
done
[ $fail -eq 0 ] && echo "ok   after $kills kills the finished run equals the straight run bit for bit"
exit $fail
