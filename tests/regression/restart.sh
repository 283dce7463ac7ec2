#!/usr/bin/env bash
# Restart regression (issue 5): a run of N steps and a run stopped at a checkpoint and restarted
# give bit-identical series, gauges, probes, forces, frames, final state and summary.json's
# gauge arrivals and force peaks (the water reaches gauge G2 before the mid-run checkpoint and
# G1 after it; the tank's load has all four parts); SIGTERM stops with exit 5
# and a checkpoint that restarts to the same result, and so does SIGHUP; output.checkpoint_keep
# deletes the older checkpoints; a changed case, a truncated and a foreign checkpoint are
# refused with exit 2; summary.json of the restarted run counts its own steps (steps_this_process).
# The mid-run checkpoint must hold a kept AMG hierarchy (format 3).
set -u
isph="$1"; src="$2"; out="$3"
rm -rf "$out"; mkdir -p "$out"
case_file="$out/dambreak_2d.toml"
sed -e 's/^x = 0.9/x = 0.55/' "$src/cases/dambreak_2d.toml" > "$case_file"
printf '\n[[gauge]]\nname = "G2"\nx = 0.4\n' >> "$case_file"
common=(--quiet --set case.end_time=0.2 --set output.checkpoint_interval=0.1 --set output.vtk_interval=0.05
        --set wall.tank.measure_force=true)
fail=0
same() { # folderA folderB
  for f in series.csv gauges.csv probes.csv forces.csv particles.pvd; do
    cmp -s "$1/$f" "$2/$f" || { echo "FAIL: $f differs between $1 and $2"; fail=1; }
  done
  for block in gauges forces; do # summary.json is written with two-space indents
    cmp -s <(sed -n "/^  \"$block\": {/,/^  }/p" "$1/summary.json") \
           <(sed -n "/^  \"$block\": {/,/^  }/p" "$2/summary.json") \
      || { echo "FAIL: summary.json's $block differ between $1 and $2"; fail=1; }
  done
  for f in "$1"/vtk/*.vtu; do
    cmp -s "$f" "$2/vtk/$(basename "$f")" || { echo "FAIL: $(basename "$f") differs"; fail=1; }
  done
  local last_a last_b
  last_a=$(cat "$1/checkpoints/latest"); last_b=$(cat "$2/checkpoints/latest")
  cmp -s "$1/checkpoints/$last_a" "$2/checkpoints/$last_b" || { echo "FAIL: final state differs"; fail=1; }
}
# 1. Straight run, then a copy restarted from its mid-run checkpoint (the rows and frames written
#    after the checkpoint are dropped and rewritten).
"$isph" run "$case_file" --out "$out/straight" "${common[@]}" || { echo "FAIL: straight run"; exit 1; }
first=$(ls "$out/straight/checkpoints" | grep '^checkpoint_' | head -1)
# The checkpoint is written at t = 0.1 s whatever the AMG hierarchy's age: this one must hold a
# kept hierarchy (format 3's amg_* blobs, their names stored as plain bytes), so that the
# restart below checks that a kept hierarchy is restored exactly.
grep -q amg_counters "$out/straight/checkpoints/$first" \
  || { echo "FAIL: $first holds no kept AMG hierarchy; the restart does not exercise one"; fail=1; }
cp -r "$out/straight" "$out/restarted"
"$isph" run "$case_file" --out "$out/restarted" "${common[@]}" --restart "$out/restarted/checkpoints/$first" \
  || { echo "FAIL: restart run"; fail=1; }
# The gauges' arrivals by depth: G2's before the checkpoint (the checkpoint must carry it), G1's
# after it.
arrivals=$(grep '"arrival_time_s"' "$out/straight/summary.json" | tr -d ' \n')
[[ "$arrivals" =~ ^\"arrival_time_s\":0\.1[1-9][0-9]*,\"arrival_time_s\":0\.0[0-9]*,$ ]] \
  || { echo "FAIL: want G1's arrival in (0.1, 0.2) s and G2's before 0.1 s, got $arrivals"; fail=1; }
same "$out/straight" "$out/restarted" && echo "ok   restart from $first is bit-identical"
{ grep -q '"status": "completed"' "$out/restarted/summary.json" \
    && grep -q '"status_reason": null' "$out/restarted/summary.json"; } \
  && echo "ok   summary.json: status completed" \
  || { echo "FAIL: summary.json status of a finished run"; fail=1; }
# The restarted process's timings cover the steps after the checkpoint, and say so.
steps_all=$(grep -o '"steps": [0-9]*' "$out/restarted/summary.json" | grep -o '[0-9]*$')
steps_here=$(grep -o '"steps_this_process": [0-9]*' "$out/restarted/summary.json" | grep -o '[0-9]*$')
ckpt_step=$((10#$(echo "$first" | grep -o '[0-9]\+')))
{ [ -n "$steps_here" ] && [ "$steps_here" -eq $((steps_all - ckpt_step)) ] \
    && grep -q '"start_time_this_process_s": 0.1' "$out/restarted/summary.json"; } \
  && echo "ok   summary.json after a restart: $steps_here of $steps_all steps in this process, from t = 0.1 s" \
  || { echo "FAIL: steps_this_process $steps_here, steps $steps_all, checkpoint step $ckpt_step"; fail=1; }
# 2. SIGTERM: stop with exit 5 and a checkpoint, restart from latest, same result.
"$isph" run "$case_file" --out "$out/signal" "${common[@]}" --set case.end_time=0.2 &
pid=$!
for _ in $(seq 1 200); do [ -s "$out/signal/series.csv" ] && [ "$(wc -l < "$out/signal/series.csv")" -gt 8 ] && break; sleep 0.05; done
kill -TERM "$pid"; wait "$pid"; rc=$?
if [ "$rc" -eq 5 ]; then
  "$isph" run "$case_file" --out "$out/signal" "${common[@]}" --restart "$out/signal/checkpoints/latest" \
    || { echo "FAIL: restart after SIGTERM"; fail=1; }
  same "$out/straight" "$out/signal" && echo "ok   SIGTERM (exit 5) + restart is bit-identical"
elif [ "$rc" -eq 0 ]; then
  echo "note: the run finished before the signal arrived; SIGTERM path not exercised"
else
  echo "FAIL: SIGTERM gave exit $rc, want 5"; fail=1
fi
# 2b. SIGHUP (a closed terminal) is a stop request like SIGTERM: exit 5 with a checkpoint.
"$isph" run "$case_file" --out "$out/hangup" "${common[@]}" &
pid=$!
for _ in $(seq 1 200); do [ -s "$out/hangup/series.csv" ] && [ "$(wc -l < "$out/hangup/series.csv")" -gt 8 ] && break; sleep 0.05; done
kill -HUP "$pid"; wait "$pid"; rc=$?
if [ "$rc" -eq 5 ]; then
  [ -s "$out/hangup/checkpoints/latest" ] && echo "ok   SIGHUP stops with exit 5 and a checkpoint" \
    || { echo "FAIL: SIGHUP left no checkpoint"; fail=1; }
  { grep -q '"status": "stopped"' "$out/hangup/summary.json" \
      && grep -q '"status_reason": "signal 1"' "$out/hangup/summary.json"; } \
    && echo "ok   summary.json: status stopped, reason signal 1" \
    || { echo "FAIL: summary.json after SIGHUP: $(grep status "$out/hangup/summary.json")"; fail=1; }
elif [ "$rc" -eq 0 ]; then
  echo "note: the run finished before the signal arrived; SIGHUP path not exercised"
else
  echo "FAIL: SIGHUP gave exit $rc, want 5"; fail=1
fi
# 2c. output.checkpoint_keep: of the run's checkpoints only the newest N stay on disk.
"$isph" run "$case_file" --out "$out/keep" "${common[@]}" --set output.checkpoint_interval=0.02 \
  --set output.checkpoint_keep=2 || { echo "FAIL: keep run"; fail=1; }
kept=$(ls "$out/keep/checkpoints" | grep -c '^checkpoint_.*\.bin$')
newest=$(ls "$out/keep/checkpoints" | grep '^checkpoint_.*\.bin$' | sort | tail -1)
{ [ "$kept" -eq 2 ] && [ "$(cat "$out/keep/checkpoints/latest")" = "$newest" ]; } \
  && echo "ok   checkpoint_keep = 2 keeps the newest 2 of 10" \
  || { echo "FAIL: checkpoint_keep = 2 left $kept checkpoints: $(ls "$out/keep/checkpoints")"; fail=1; }
# 2d. A gate moving by a prescribed law (a 0.03 m obstacle lifted at 1 m/s from 0.05 to 0.15 s,
#     across the checkpoint at 0.1 s; its load measured): its wall particles are in the
#     checkpoint, its displacement follows from the law, so the restart is bit-identical too.
gate_file="$out/gate.toml"
cat "$src/cases/dambreak_2d.toml" - > "$gate_file" <<'GATE'

[[wall]]
name = "gate"
box = { min = [0.3, 0.0], max = [0.33, 0.65] }
side = "outside"
measure_force = true
motion = "prescribed"
motion_law = "constant_velocity"
motion_velocity = [0.0, 1.0]
motion_start = 0.05
motion_end = 0.15
GATE
"$isph" run "$gate_file" --out "$out/gate_straight" "${common[@]}" || { echo "FAIL: gate run"; fail=1; }
gate_first=$(ls "$out/gate_straight/checkpoints" | grep '^checkpoint_' | head -1)
cp -r "$out/gate_straight" "$out/gate_restarted"
"$isph" run "$gate_file" --out "$out/gate_restarted" "${common[@]}" \
  --restart "$out/gate_restarted/checkpoints/$gate_first" || { echo "FAIL: gate restart"; fail=1; }
fail_before=$fail
same "$out/gate_straight" "$out/gate_restarted"
cmp -s "$out/gate_straight/bodies.csv" "$out/gate_restarted/bodies.csv" \
  || { echo "FAIL: bodies.csv differs after the gate's restart"; fail=1; }
[ $fail -eq $fail_before ] && echo "ok   a moving gate's restart from $gate_first is bit-identical"
# 2e. A free body (a 0.1 x 0.06 m box of 600 kg/m^3 on two bearing pads, struck by the dam
#     break across the checkpoint at 0.1 s): its rigid state and lagged loads are in the
#     checkpoint and the rigid world keeps no contact cache, so the restart is bit-identical.
free_file="$out/free.toml"
cat "$src/cases/dambreak_2d.toml" "$src/tests/regression/lib/free_block.toml" > "$free_file"
"$isph" run "$free_file" --out "$out/free_straight" "${common[@]}" || { echo "FAIL: free run"; fail=1; }
free_first=$(ls "$out/free_straight/checkpoints" | grep '^checkpoint_' | head -1)
cp -r "$out/free_straight" "$out/free_restarted"
"$isph" run "$free_file" --out "$out/free_restarted" "${common[@]}" \
  --restart "$out/free_restarted/checkpoints/$free_first" || { echo "FAIL: free restart"; fail=1; }
fail_before=$fail
same "$out/free_straight" "$out/free_restarted"
for f in bodies.csv bodies.pvd; do
  cmp -s "$out/free_straight/$f" "$out/free_restarted/$f" \
    || { echo "FAIL: $f differs after the free body's restart"; fail=1; }
done
moved=$(tail -1 "$out/free_straight/bodies.csv" | cut -d, -f2)
awk -v x="$moved" 'BEGIN { exit !(x > 0.3501) }' \
  || { echo "FAIL: the free block did not move (x = $moved m): the test shows nothing"; fail=1; }
[ $fail -eq $fail_before ] && echo "ok   a free body's restart from $free_first is bit-identical (block at x = $moved m)"
# 3. Refusals, each exit 2 with a message.
"$isph" run "$case_file" --out "$out/changed" "${common[@]}" --set ppe.relaxation=0.1 \
  --restart "$out/straight/checkpoints/latest" > "$out/changed.log" 2>&1
rc=$?; { [ $rc -eq 2 ] && grep -q "case differs" "$out/changed.log"; } && echo "ok   changed case refused" \
  || { echo "FAIL: changed case: exit $rc: $(cat "$out/changed.log")"; fail=1; }
last=$(cat "$out/straight/checkpoints/latest")
head -c 1000 "$out/straight/checkpoints/$last" > "$out/truncated.bin"
"$isph" run "$case_file" --out "$out/trunc" "${common[@]}" --restart "$out/truncated.bin" > "$out/trunc.log" 2>&1
rc=$?; { [ $rc -eq 2 ] && grep -q "truncated" "$out/trunc.log"; } && echo "ok   truncated checkpoint refused" \
  || { echo "FAIL: truncated: exit $rc: $(cat "$out/trunc.log")"; fail=1; }
"$isph" run "$case_file" --out "$out/foreign" "${common[@]}" --restart "$case_file" > "$out/foreign.log" 2>&1
rc=$?; { [ $rc -eq 2 ] && grep -q "not an isph checkpoint" "$out/foreign.log"; } && echo "ok   foreign file refused" \
  || { echo "FAIL: foreign: exit $rc: $(cat "$out/foreign.log")"; fail=1; }
exit $fail
