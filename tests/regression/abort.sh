#!/usr/bin/env bash
# Abort regression (issue 5): a failed every-step check stops the run with exit 3 and a
# diagnosis naming the check, writes abort_<step>.vtu with the offending particles flagged and
# a checkpoint of the last good step, leaves particles.pvd listing only complete frames, and the
# run continues from that checkpoint (checks.* are safe to change on a restart) to the same
# result as a run that never aborted.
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
exit $fail
