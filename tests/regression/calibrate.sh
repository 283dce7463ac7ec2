#!/usr/bin/env bash
# CLI regression of `isph calibrate` (about 20 s): a search that must converge, the same search
# interrupted and resumed (--resume, also after SIGTERM mid-run), one whose target is not bracketed (exit 2, clear message,
# no crash) and a bad parameter key (exit 2, no run).
# The searched quantity is summary.json's end_time against case.end_time: exactly linear, so the
# Illinois step must land on the target at the third run.
# Usage: calibrate.sh ISPH SRC_DIR OUT_DIR
set -u
isph="$1"; src="$2"; out="$3"
rm -rf "$out"; mkdir -p "$out"
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
case="$src/cases/dambreak_2d.toml"
fail=0
base=(--param case.end_time --tolerance 0.001 --set output.vtk_interval=0 --threads 1 --quiet)
common=("${base[@]}" --range 0.004,0.012 --max-runs 5)

"$isph" calibrate "$case" --target end_time=0.007 --out "$out/ok" "${common[@]}" > "$out/ok.log" 2>&1
rc=$?
[ $rc -eq 0 ] || { echo "FAIL converge: exit $rc: $(tail -3 "$out/ok.log")"; fail=1; }
for f in calibration.csv calibration.json run_0/summary.json run_1/summary.json run_2/summary.json; do
  [ -s "$out/ok/$f" ] || { echo "FAIL converge: missing $f"; fail=1; }
done
head -1 "$out/ok/calibration.csv" | grep -qx "run,param_value,target_value,target,error" \
  || { echo "FAIL: calibration.csv header: $(head -1 "$out/ok/calibration.csv")"; fail=1; }
[ "$(($(wc -l < "$out/ok/calibration.csv") - 1))" -eq 3 ] \
  || { echo "FAIL: expected 3 trials: $(cat "$out/ok/calibration.csv")"; fail=1; }
/usr/bin/python3 - "$out/ok/calibration.json" <<'PY' || fail=1
import json, sys
j = json.load(open(sys.argv[1]))
ok = j["status"] == "converged" and abs(j["param_value"] - 0.007) < 1e-6 and j["runs"] == 3
print(("ok  " if ok else "FAIL") + f" converge: status {j['status']}, param {j['param_value']}, runs {j['runs']}")
sys.exit(0 if ok else 1)
PY

# --resume: a search stopped after its two ends (exit 3) continues where it stopped, reusing
# both runs (none repeated), and converges at its third run as the uninterrupted one did.
"$isph" calibrate "$case" --target end_time=0.007 --out "$out/re" "${base[@]}" --range 0.004,0.012 \
  --max-runs 2 \
  > "$out/re1.log" 2>&1
rc=$?
[ $rc -eq 3 ] || { echo "FAIL resume: the 2-run search must exit 3, got $rc"; fail=1; }
"$isph" calibrate "$case" --target end_time=0.007 --out "$out/re" "${common[@]}" --resume \
  > "$out/re2.log" 2>&1
rc=$?
reused=$(grep -c "reused from" "$out/re2.log")
if [ $rc -ne 0 ] || [ "$reused" -ne 2 ] || [ "$(($(wc -l < "$out/re/calibration.csv") - 1))" -ne 3 ] \
   || ! cmp -s <(cut -d, -f2 "$out/re/calibration.csv") <(cut -d, -f2 "$out/ok/calibration.csv"); then
  echo "FAIL resume: exit $rc, $reused reused runs (want 0 and 2), csv: $(cat "$out/re/calibration.csv")"
  fail=1
else
  echo "ok   resume: 2 runs reused, converged at run 2 as without the interruption"
fi
# A resumed search that asks for other values (another range) is refused, and runs nothing.
"$isph" calibrate "$case" --target end_time=0.007 --out "$out/re" "${base[@]}" --resume \
  --range 0.005,0.012 --max-runs 5 > "$out/re3.log" 2>&1
rc=$?
if [ $rc -ne 2 ] || ! grep -q "use another --out" "$out/re3.log"; then
  echo "FAIL resume mismatch: exit $rc, want 2: $(tail -2 "$out/re3.log")"; fail=1
else
  echo "ok   resume mismatch: $(grep -o 'run 0 was made with[^:]*' "$out/re3.log" | head -1)"
fi

# --resume after SIGTERM: the stopped run leaves a checkpoint and no row; the resumed search
# continues that run from its checkpoint (not from t = 0) and goes on to converge.
"$isph" calibrate "$case" --target end_time=0.4 --out "$out/sig" "${base[@]}" --range 0.3,0.5 \
  --max-runs 5 > "$out/sig1.log" 2>&1 &
pid=$!
for _ in $(seq 1200); do
  f="$out/sig/run_0/series.csv"
  [ -f "$f" ] && [ "$(wc -l < "$f")" -ge 12 ] && break
  sleep 0.1
done
kill -TERM $pid 2> /dev/null
wait $pid
rc=$?
"$isph" calibrate "$case" --target end_time=0.4 --out "$out/sig" "${base[@]}" --range 0.3,0.5 \
  --max-runs 5 --resume > "$out/sig2.log" 2>&1
rc2=$?
if [ $rc -ne 5 ] || [ $rc2 -ne 0 ] || ! grep -q "run 0: .*continued from" "$out/sig2.log" \
   || ! grep -q '"end_time": 0.3' "$out/sig/run_0/summary.json"; then
  echo "FAIL resume after SIGTERM: exits $rc (want 5) and $rc2 (want 0): $(tail -2 "$out/sig2.log")"
  fail=1
else
  echo "ok   resume after SIGTERM: run 0 continued from its checkpoint, search converged"
fi

"$isph" calibrate "$case" --target end_time=0.05 --out "$out/nb" "${common[@]}" > "$out/nb.log" 2>&1
rc=$?
if [ $rc -ne 2 ] || ! grep -q "not bracketed" "$out/nb.log"; then
  echo "FAIL not bracketed: exit $rc, want 2 and 'not bracketed': $(tail -2 "$out/nb.log")"; fail=1
else
  echo "ok   not bracketed: $(grep 'not bracketed' "$out/nb.log" | head -1 | cut -c1-120)"
fi
grep -q '"status": "not_bracketed"' "$out/nb/calibration.json" \
  || { echo "FAIL: calibration.json of the non-bracketed search"; fail=1; }

"$isph" calibrate "$case" --param boundary.slip_ratoi --target end_time=0.007 --out "$out/bad" \
  --threads 1 --quiet > "$out/bad.log" 2>&1
rc=$?
if [ $rc -ne 2 ] || ! grep -q "slip_ratoi" "$out/bad.log" || [ -d "$out/bad/run_0" ]; then
  echo "FAIL bad key: exit $rc: $(cat "$out/bad.log")"; fail=1
else
  echo "ok   bad key: $(head -1 "$out/bad.log" | cut -c1-120)"
fi
"$isph" calibrate "$case" --param case.end_time --target end_time --out "$out/bad2" > "$out/bad2.log" 2>&1
[ $? -eq 2 ] || { echo "FAIL: malformed --target must give exit 2"; fail=1; }
exit $fail
