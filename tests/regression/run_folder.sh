#!/usr/bin/env bash
# The run folder (issue 27): a folder in use by another run is refused (exit 2, naming the
# holder); a non-empty folder is refused unless restarting or given --overwrite, which clears
# it first (and only an isph run folder); --overwrite with --restart is refused; a refused
# restart names the keys that differ and leaves case.resolved.toml as it was; a restart whose
# end time is not after the checkpoint's is refused; bytes appended to a checkpoint are refused;
# a series_interval far below the time step writes one row per step (no loop); an end time of
# 1e19 s gives a positive step estimate; under an address-space limit (ulimit -v) the memory
# check refuses a case that does not fit (exit 2), and with --skip-memory-check a failed
# allocation, also inside an OpenMP region, ends with exit 4 and a message.
set -u
isph="$1"; src="$2"; out="$3"
rm -rf "$out"; mkdir -p "$out"
case_file="$src/cases/dambreak_2d.toml"
common=(--quiet --set particles.spacing=0.02 --set case.end_time=0.1 --set output.vtk_interval=0.05
        --set output.checkpoint_interval=0.05)
fail=0
ok() { echo "ok   $1"; }
bad() { echo "FAIL: $1"; fail=1; }
expect_refused() { # name log pattern rc
  { [ "$4" -eq 2 ] && grep -q -- "$3" "$2"; } && ok "$1" || bad "$1: exit $4: $(cat "$2")"
}

# 1. A folder in use: a second run into it is refused while the first runs.
"$isph" run "$case_file" --out "$out/busy" --quiet --set case.end_time=5 --set output.vtk_interval=0 &
pid=$!
# Wait (up to 2 min on a loaded machine) until the first run has written its first row.
for _ in $(seq 1 1200); do [ -s "$out/busy/series.csv" ] && break; sleep 0.1; done
"$isph" run "$case_file" --out "$out/busy" "${common[@]}" --overwrite > "$out/busy.log" 2>&1
rc=$?
expect_refused "a folder in use is refused, naming the run's process" "$out/busy.log" "in use by another isph run (process $pid)" $rc
kill -TERM "$pid"; wait "$pid" 2> /dev/null
rows_before=$(wc -l < "$out/busy/series.csv")
[ "$rows_before" -gt 1 ] || bad "the first run wrote no rows"

# 2. A non-empty folder: refused without --overwrite, its files untouched.
"$isph" run "$case_file" --out "$out/done" "${common[@]}" || { echo "FAIL: first run"; exit 1; }
sum_before=$(md5sum < "$out/done/series.csv")
touch "$out/done/stale_forces.csv"; touch "$out/done/vtk/particles_000099.vtu"
"$isph" run "$case_file" --out "$out/done" "${common[@]}" > "$out/nonempty.log" 2>&1
expect_refused "a non-empty folder is refused" "$out/nonempty.log" "is not empty" $?
[ "$(md5sum < "$out/done/series.csv")" = "$sum_before" ] && [ -e "$out/done/stale_forces.csv" ] \
  && ok "the refused folder is untouched" || bad "the refusal changed the folder"

# 3. --overwrite clears the folder first: no file of the old run survives; the result is a
#    fresh run's.
"$isph" run "$case_file" --out "$out/done" "${common[@]}" --overwrite || bad "--overwrite run"
"$isph" run "$case_file" --out "$out/fresh" "${common[@]}" || bad "fresh run"
{ [ ! -e "$out/done/stale_forces.csv" ] && [ ! -e "$out/done/vtk/particles_000099.vtu" ]; } \
  && ok "--overwrite removed the old run's files" || bad "--overwrite left old files"
cmp -s "$out/done/series.csv" "$out/fresh/series.csv" && cmp -s "$out/done/particles.pvd" "$out/fresh/particles.pvd" \
  && ok "--overwrite gives the fresh run's series" || bad "--overwrite run differs from a fresh run"

# 4. --overwrite only clears an isph run folder; with --restart it is refused.
mkdir -p "$out/mine"; echo "keep me" > "$out/mine/notes.txt"
"$isph" run "$case_file" --out "$out/mine" "${common[@]}" --overwrite > "$out/mine.log" 2>&1
expect_refused "--overwrite of a folder that holds no isph run is refused" "$out/mine.log" "does not hold an isph run" $?
[ -e "$out/mine/notes.txt" ] && ok "that folder is untouched" || bad "--overwrite deleted a user's file"
"$isph" run "$case_file" --out "$out/done" "${common[@]}" --overwrite --restart "$out/done/checkpoints/latest" \
  > "$out/both.log" 2>&1
expect_refused "--overwrite with --restart is refused" "$out/both.log" "give one of them" $?

# 5. A refused restart names the keys that differ and leaves case.resolved.toml alone.
cp "$out/done/case.resolved.toml" "$out/resolved_before.toml"
first=$(ls "$out/done/checkpoints" | grep '^checkpoint_' | head -1)
"$isph" run "$case_file" --out "$out/done" "${common[@]}" --set ppe.relaxation=0.1 \
  --set boundary.slip_ratio=0.5 --restart "$out/done/checkpoints/$first" > "$out/changed.log" 2>&1
rc=$?
expect_refused "a changed case is refused" "$out/changed.log" "case differs" $rc
{ grep -q "ppe.relaxation: 0.05 -> 0.1" "$out/changed.log" && grep -q "boundary.slip_ratio: 1.0 -> 0.5" "$out/changed.log"; } \
  && ok "the refusal names both changed keys with their values" || bad "keys not named: $(cat "$out/changed.log")"
cmp -s "$out/done/case.resolved.toml" "$out/resolved_before.toml" \
  && ok "a refused restart leaves case.resolved.toml as it was" || bad "a refused restart rewrote case.resolved.toml"

# 6. A restart whose end time is not after the checkpoint's time.
"$isph" run "$case_file" --out "$out/done" "${common[@]}" --set case.end_time=0.04 \
  --restart "$out/done/checkpoints/latest" > "$out/early.log" 2>&1
expect_refused "a restart ending before its checkpoint is refused" "$out/early.log" "case.end_time.*is before the checkpoint's time" $?

# 7. Bytes appended after a checkpoint's checksum.
last=$(cat "$out/done/checkpoints/latest")
{ cat "$out/done/checkpoints/$last"; printf 'garbage'; } > "$out/appended.bin"
"$isph" run "$case_file" --out "$out/appended" "${common[@]}" --set case.end_time=0.2 --restart "$out/appended.bin" \
  > "$out/appended.log" 2>&1
expect_refused "a checkpoint with bytes appended is refused" "$out/appended.log" "7 bytes after its checksum" $?

# 8. series_interval far below dt: one row per step, within a normal run time.
timeout 120 "$isph" run "$case_file" --out "$out/tiny_interval" --quiet --set particles.spacing=0.02 \
  --set case.end_time=0.01 --set output.series_interval=1e-15 --set output.vtk_interval=0 \
  > "$out/tiny.log" 2>&1
rc=$?
steps=$(grep -o '"steps": [0-9]*' "$out/tiny_interval/summary.json" 2>/dev/null | grep -o '[0-9]*$')
rows=$(grep -vc '^#' "$out/tiny_interval/series.csv" 2>/dev/null)
{ [ $rc -eq 0 ] && [ -n "$steps" ] && [ "$rows" -eq $((steps + 2)) ]; } \
  && ok "series_interval = 1e-15 s: one row per step ($steps steps)" \
  || bad "series_interval = 1e-15 s: exit $rc, $rows lines for ${steps:-?} steps: $(tail -2 "$out/tiny.log")"

# 8b. 2D series: the per-metre values also under their 2D units (the 3D-named columns stay).
awk -F, '/^#/ {next}
  !h {for (i = 1; i <= NF; i++) c[$i] = i; h = 1
      if (!("kinetic_energy_J_per_m" in c) || !("fluid_volume_m2" in c) || !("potential_energy_J_per_m" in c) ||
          !("correction_energy_J_per_m" in c) || !("kinetic_energy_J" in c)) exit 1; next}
  {n++; if ($c["kinetic_energy_J"] != $c["kinetic_energy_J_per_m"] || $c["fluid_volume_m3"] != $c["fluid_volume_m2"] ||
        $c["potential_energy_J"] != $c["potential_energy_J_per_m"] ||
        $c["correction_energy_J"] != $c["correction_energy_J_per_m"]) exit 1}
  END {exit n > 0 ? 0 : 1}' "$out/fresh/series.csv" \
  && ok "2D series.csv repeats the per-metre values under _J_per_m and _m2" \
  || bad "2D series.csv lacks the per-metre columns: $(grep -v '^#' "$out/fresh/series.csv" | head -1)"

# 8c. A restart whose series.csv has other columns (a checkpoint of another build) is refused
#     before any file is cut.
cp -r "$out/fresh" "$out/narrow"
sed -i '/^time_s,/s/,kinetic_energy_J_per_m.*$//' "$out/narrow/series.csv"
sum_narrow=$(md5sum < "$out/narrow/series.csv")
first=$(ls "$out/narrow/checkpoints" | grep '^checkpoint_' | head -1)
"$isph" run "$case_file" --out "$out/narrow" "${common[@]}" --set case.end_time=0.2 \
  --restart "$out/narrow/checkpoints/$first" > "$out/narrow.log" 2>&1
rc=$?
{ [ $rc -ne 0 ] && grep -q "series.csv: its header row is" "$out/narrow.log" && [ "$(md5sum < "$out/narrow/series.csv")" = "$sum_narrow" ]; } \
  && ok "a restart onto a series.csv of other columns is refused, the file untouched" \
  || bad "restart onto other columns: exit $rc: $(cat "$out/narrow.log")"

# 9. end_time = 1e19 s: the step estimate stays positive.
"$isph" check "$case_file" --set case.end_time=1e19 > "$out/huge.log" 2>&1
est=$(grep 'steps (estimate)' "$out/huge.log" | awk '{print $3}')
/usr/bin/python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) > 1e21 else 1)" "${est:-0}" \
  && ok "end_time = 1e19 s: step estimate $est" || bad "end_time = 1e19 s: $(cat "$out/huge.log")"

# 10. ulimit -v (skipped for a sanitizer build, whose shadow memory needs a vast address space).
if ldd "$isph" 2> /dev/null | grep -q libasan; then
  echo "note: sanitizer build: the ulimit -v checks are skipped"
else
  big=(--quiet --threads 2 --set case.end_time=0.02 --set particles.spacing=0.0025 --set output.vtk_interval=0)
  (ulimit -v 100000; "$isph" run "$src/examples/nakao2011/flume_2d.toml" --out "$out/limited" "${big[@]}") \
    > "$out/limited.log" 2>&1
  expect_refused "the memory check counts the address-space limit" "$out/limited.log" "particles.spacing.*MB available" $?
  (ulimit -v 100000; "$isph" run "$src/examples/nakao2011/flume_2d.toml" --out "$out/oom" "${big[@]}" --skip-memory-check) \
    > "$out/oom.log" 2>&1
  rc=$?
  { [ $rc -eq 4 ] && grep -q "out of memory: an allocation failed under the address-space limit" "$out/oom.log"; } \
    && ok "an allocation failure exits 4 with a message" || bad "out of memory: exit $rc: $(tail -3 "$out/oom.log")"
fi
exit $fail
