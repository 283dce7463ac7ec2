#!/usr/bin/env bash
# Abort regression (issue 5): a failed every-step check stops the run with exit 3 and a
# diagnosis naming the check, writes abort_<step>.vtu with the offending particles flagged and
# a checkpoint of the last good step, leaves particles.pvd listing only complete frames, and the
# run continues from that checkpoint (checks.* are safe to change on a restart) to the same
# result as a run that never aborted; also with a free body moving at the abort.
set -u
isph="$1"; src="$2"; out="$3"
rm -rf "$out"; mkdir -p "$out"
case_file="$src/cases/dambreak_2d.toml"
# ppe.amg_reuse_steps=1: the checkpoint of the last good step is the step just before the
# failure, not one after which the AMG hierarchy is rebuilt, so with reuse on the continuation
# matches a straight run only within the solver tolerance (docs/running.md).
common=(--quiet --set case.end_time=0.1 --set output.vtk_interval=0.02 --set ppe.amg_reuse_steps=1)
fail=0
# The surge reaches 0.8 m/s within a few steps: with that as the speed limit the run aborts.
"$isph" run "$case_file" --out "$out/aborted" "${common[@]}" --set checks.max_speed=0.8 \
  > "$out/aborted.log" 2>&1
rc=$?
log=$(cat "$out/aborted.log")
if [ $rc -ne 3 ] || ! grep -q "speed_out_of_range: at step [0-9]*" "$out/aborted.log"; then
  echo "FAIL: want exit 3 and speed_out_of_range; exit $rc: $log"; exit 1
fi
echo "ok   exit 3: $(grep 'run aborted' "$out/aborted.log")"
# The folder says so: summary.json's status is "aborted", with the check as the reason.
grep -q '"status": "aborted"' "$out/aborted/summary.json" \
  && grep -q '"status_reason": "speed_out_of_range: at step' "$out/aborted/summary.json" \
  && echo "ok   summary.json: status aborted, reason speed_out_of_range" \
  || { echo "FAIL: summary.json does not say the run aborted: $(grep status "$out/aborted/summary.json")"; fail=1; }
step=$(sed -n 's/.*speed_out_of_range: at step \([0-9]*\).*/\1/p' "$out/aborted.log")
[ -s "$out/aborted/abort_$step.vtu" ] || { echo "FAIL: no abort_$step.vtu"; fail=1; }
grep -q 'Name="offending"' "$out/aborted/abort_$step.vtu" || { echo "FAIL: no offending field"; fail=1; }
if /usr/bin/python3 -c "import vtk" 2>/dev/null; then
  flagged=$(/usr/bin/python3 - "$out/aborted/abort_$step.vtu" <<'PY'
import sys, vtk
from vtk.util.numpy_support import vtk_to_numpy
r = vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(sys.argv[1]); r.Update()
g = r.GetOutput().GetPointData()
off = vtk_to_numpy(g.GetArray("offending")); vel = vtk_to_numpy(g.GetArray("velocity_m_s"))
speed = (vel ** 2).sum(axis=1) ** 0.5
# every flagged particle is faster than the limit, every other slower or equal
print(int(off.sum()), int(((speed > 0.8) != (off == 1)).sum()))
PY
)
  set -- $flagged
  { [ "${1:-0}" -ge 1 ] && [ "${2:-1}" -eq 0 ]; } && echo "ok   abort_$step.vtu flags $1 particle(s), exactly those over the limit" \
    || { echo "FAIL: offending flags wrong: $flagged"; fail=1; }
fi
grep -q "abort_" "$out/aborted/particles.pvd" && { echo "FAIL: particles.pvd lists the abort frame"; fail=1; }
want=$(printf "checkpoint_%09d.bin" $((step - 1)))
got=$(cat "$out/aborted/checkpoints/latest" 2>/dev/null)
[ "$got" = "$want" ] && echo "ok   checkpoint of the last good step: $got" \
  || { echo "FAIL: latest checkpoint '$got', want $want"; fail=1; }
# Continue from it with the default limit: same rows as a run that never aborted.
"$isph" run "$case_file" --out "$out/aborted" "${common[@]}" --restart "$out/aborted/checkpoints/latest" \
  || { echo "FAIL: restart after the abort"; fail=1; }
"$isph" run "$case_file" --out "$out/straight" "${common[@]}" || { echo "FAIL: straight run"; fail=1; }
for f in series.csv gauges.csv probes.csv particles.pvd; do
  cmp -s "$out/aborted/$f" "$out/straight/$f" || { echo "FAIL: $f differs after abort + restart"; fail=1; }
done
[ $fail -eq 0 ] && echo "ok   abort + restart gives the straight run's series bit for bit"
# The same with a free body moving when the run aborts (a 0.1 x 0.06 m block of 600 kg/m^3 on
# two bearing pads, carried off by the dam break; the water passes 2.5 m/s at about 0.15 s, when
# the block has moved 0.1 m): the last good step's checkpoint holds the body's pose, velocity
# and rigid state of that step, not of the failed one, and the run's totals (the correction
# energy) of that step.
free_file="$out/free.toml"
cat "$case_file" "$src/tests/regression/lib/free_block.toml" > "$free_file"
free_common=(--quiet --set case.end_time=0.2 --set output.vtk_interval=0 --set ppe.amg_reuse_steps=1)
fail_before=$fail
"$isph" run "$free_file" --out "$out/free_aborted" "${free_common[@]}" --set checks.max_speed=2.5 \
  > "$out/free_aborted.log" 2>&1
rc=$?
[ $rc -eq 3 ] || { echo "FAIL: the free-body run should abort (exit 3), exit $rc: $(cat "$out/free_aborted.log")"; fail=1; }
"$isph" run "$free_file" --out "$out/free_aborted" "${free_common[@]}" \
  --restart "$out/free_aborted/checkpoints/latest" || { echo "FAIL: free-body restart after the abort"; fail=1; }
"$isph" run "$free_file" --out "$out/free_straight" "${free_common[@]}" || { echo "FAIL: free straight run"; fail=1; }
for f in series.csv gauges.csv forces.csv bodies.csv; do
  cmp -s "$out/free_aborted/$f" "$out/free_straight/$f" || { echo "FAIL: $f differs after the free body's abort + restart"; fail=1; }
done
moved=$(tail -1 "$out/free_straight/bodies.csv" | cut -d, -f2)
awk -v x="$moved" 'BEGIN { exit !(x > 0.45) }' \
  || { echo "FAIL: the free block did not move far (x = $moved m): the test shows nothing"; fail=1; }
[ $fail -eq $fail_before ] && echo "ok   a free body's abort + restart gives the straight run bit for bit (block at x = $moved m)"
exit $fail
