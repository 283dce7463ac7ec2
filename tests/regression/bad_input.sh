#!/usr/bin/env bash
# CLI regression: bad case files each give exit status 2 and a message naming file, line, key.
set -u
isph="$1"; src="$2"; out="$3"
rm -rf "$out"; mkdir -p "$out"
fail=0
expect() { # name, expected-substring, toml-edit (sed expression)
  local name="$1" want="$2" edit="$3"
  sed -e "$edit" "$src/cases/dambreak_2d.toml" > "$out/$name.toml"
  "$isph" check "$out/$name.toml" > "$out/$name.log" 2>&1
  local rc=$?
  if [ $rc -ne 2 ] || ! grep -q -- "$want" "$out/$name.log"; then
    echo "FAIL $name: exit $rc, want 2 and '$want'; got: $(cat "$out/$name.log")"; fail=1
  else
    echo "ok   $name: $(head -1 "$out/$name.log")"
  fi
}
expect wrong_type      "wrong_type.toml:15: key 'particles.spacing'" 's/^spacing = 0.01/spacing = "fine"/'
expect out_of_range    "out_of_range.toml:24: key 'ppe.relaxation'" 's/^relaxation = .*/relaxation = 2.0/'
expect unknown_key     "did you mean 'density'" 's/^density = 1000.0/densty = 1000.0/'
expect fluid_in_wall   "fluid region overlaps wall 'tank'" 's/max = \[0.3, 0.6\]/max = [1.9, 0.6]/'
expect zero_spacing    "particles.spacing" 's/^spacing = 0.01/spacing = 0.0/'
expect malformed       "malformed.toml:10: malformed TOML" 's/^density = 1000.0/density = = 1000.0/'
expect end_before_start "end_before_start.toml:7: key 'case.end_time'" 's/^end_time = 0.5/end_time = 0.5\nstart_time = 1.0/'
expect negative_spacing "negative_spacing.toml:15: key 'particles.spacing'" 's/^spacing = 0.01/spacing = -0.01/'
expect empty_fluid     "the fluid is empty" 's/box = { min = \[0.0, 0.0\], max = \[0.3, 0.6\] }/box = { min = [0.1, 0.1], max = [0.103, 0.103] }/'
expect gauge_outside   "gauge_outside.toml:43: key 'gauge\[0\].x'" 's/^x = 0.9/x = 5.0/'
expect arrival_depth   "arrival_depth.toml:44: key 'gauge\[0\].arrival_depth': value 0.9 is out of range: must be in (0, 0.8)" 's/^x = 0.9/x = 0.9\narrival_depth = 0.9/'
expect probe_outside   "probe_outside.toml:47: key 'probe\[0\].position'" 's/^position = \[0.0, 0.05\]/position = [9.0, 0.05]/'
expect probe_wall      "probe_wall.toml:48: key 'probe\[0\].wall': no \[\[wall\]\] is named 'hull': the walls are tank" 's/^position = \[0.0, 0.05\]/position = [0.0, 0.05]\nwall = "hull"/'
expect probe_off_wall  "probe_off_wall.toml:47: key 'probe\[0\].position': probe 'P_bottom' at (0.5, 0.05) lies 0.05 m from the surface of wall 'tank'" 's/^position = \[0.0, 0.05\]/position = [0.5, 0.05]\nwall = "tank"/'
expect body_outside    "obstacle 'block'" '$a\
\
[[wall]]\
name = "block"\
box = { min = [3.0, 0.1], max = [3.2, 0.3] }\
side = "outside"'
expect too_large       "particles.spacing': the case needs about" 's/^spacing = 0.01/spacing = 0.00005/'
expect wall_layers     "wall_layers.toml:31: key 'boundary.wall_layers': boundary.wall_layers = 1 does not fill the kernel support" 's/^wall_layers = 3/wall_layers = 1/'
expect petsc_missing   "petsc_missing.toml:25: key 'ppe.backend': value \"petsc\" is not available in this binary" 's/^relaxation = \(.*\)/relaxation = \1\nbackend = "petsc"/'
expect probe_in_solid  "probe_in_solid.toml:47: key 'probe\[0\].position': probe 'P_bottom' at (-0.01, 0.05) lies 0.01 m inside the solid of wall 'tank'" 's/^position = \[0.0, 0.05\]/position = [-0.01, 0.05]/'
expect thin_wall       "key 'wall\[1\]': obstacle 'plate' is about 0.00[0-9]* m thick, thinner than the particle spacing dp = 0.01 m" '$a\
\
[[wall]]\
name = "plate"\
box = { min = [1.0, 0.0], max = [1.005, 0.3] }\
side = "outside"'
expect bow_tie         "key 'wall\[1\].polygon': the polygon edges 0 and 2 .* intersect" '$a\
\
[[wall]]\
name = "bow"\
polygon = [[1.0, 0.1], [1.2, 0.3], [1.2, 0.1], [1.0, 0.3]]\
side = "outside"'
# Mesh walls (3D): a closed cube (OBJ, 1 x 2 x 3 units, placed at 5 cm per unit) is valid; a
# missing face, a flipped face and two overlapping shells are each refused naming the problem.
cube_v='v 0 0 0
v 1 0 0
v 1 2 0
v 0 2 0
v 0 0 3
v 1 0 3
v 1 2 3
v 0 2 3'
cube_f='f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8'
printf '%s\n%s\n' "$cube_v" "$cube_f" > "$out/cube.obj"
printf '%s\n%s\n' "$cube_v" "$(echo "$cube_f" | sed '$d')" > "$out/cube_open.obj"
printf '%s\n%s\n' "$cube_v" "$(echo "$cube_f" | sed 's/^f 2 3 7 6$/f 6 7 3 2/')" > "$out/cube_flipped.obj"
printf '%s\n%s\n%s\n%s\n' "$cube_v" "$cube_f" "$(echo "$cube_v" | awk '{print $1, $2 + 0.5, $3 + 0.5, $4 + 0.5}')" \
  "$(echo "$cube_f" | awk '{print $1, $2 + 8, $3 + 8, $4 + 8, $5 + 8}')" > "$out/cube_two.obj"
mesh_case() { # name, mesh file
  cat > "$out/$1.toml" <<TOML
[case]
name = "$1"
dimensions = 3
end_time = 0.1
[fluid]
gravity = [0.0, 0.0, -9.81]
[particles]
spacing = 0.02
[time]
cfl = 0.2
[[fluid_region]]
box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.3, 0.1] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0, 0.0], max = [0.6, 0.3, 0.4] }
side = "inside"
open_top = true
[[wall]]
name = "block"
mesh = "$2"
mesh_scale = 0.05
mesh_translation = [0.3, 0.05, 0.0]
side = "outside"
TOML
}
mesh_expect() { # name, mesh file, expected-substring
  mesh_case "$1" "$2"
  "$isph" check "$out/$1.toml" > "$out/$1.log" 2>&1
  local rc=$?
  if [ $rc -ne 2 ] || ! grep -q -- "$3" "$out/$1.log"; then
    echo "FAIL $1: exit $rc, want 2 and '$3'; got: $(cat "$out/$1.log")"; fail=1
  else
    echo "ok   $1: $(head -1 "$out/$1.log")"
  fi
}
mesh_case mesh_good cube.obj
"$isph" check "$out/mesh_good.toml" > "$out/mesh_good.out" 2>&1 \
  && grep -q "mesh wall 'block': .*cube.obj, 1 shell(s), volume 0.00075 m^3, bounding box \[0.3, 0.05, 0\] .. \[0.35, 0.15, 0.15\] m" "$out/mesh_good.out" \
  && echo "ok   mesh_good: $(grep "mesh wall" "$out/mesh_good.out")" \
  || { echo "FAIL mesh_good: $(cat "$out/mesh_good.out")"; fail=1; }
mesh_expect mesh_open cube_open.obj "mesh_open.toml:20: key 'wall\[1\].mesh': .*cube_open.obj.*4 open edges (each on one triangle only: a missing face or a hole), at ("
mesh_expect mesh_flipped cube_flipped.obj "mesh_flipped.toml:20: key 'wall\[1\].mesh': .*edges whose two triangles run the same way (a flipped face"
mesh_expect mesh_two_shells cube_two.obj "mesh_two_shells.toml:20: key 'wall\[1\].mesh': .*shells 1 and 2 of the mesh overlap"
mesh_expect mesh_missing no_such.stl "mesh_missing.toml:20: key 'wall\[1\].mesh': cannot open the mesh file"
# The line numbers above are those of the seed case file; the key must be named in every case.
for f in "$out"/*.log; do grep -q "\.toml" "$f" || { echo "FAIL: no file name in $f"; fail=1; }; done
# An output folder that cannot be created is bad input too (exit 2, naming --out and the path).
"$isph" run "$src/cases/dambreak_2d.toml" --out /proc/isph_cannot_exist/out --quiet > "$out/out_dir.log" 2>&1
rc=$?
if [ $rc -ne 2 ] || ! grep -q -- "--out: cannot create directory /proc/isph_cannot_exist/out" "$out/out_dir.log"; then
  echo "FAIL out_dir: exit $rc; got: $(cat "$out/out_dir.log")"; fail=1
else
  echo "ok   out_dir: $(head -1 "$out/out_dir.log")"
fi
# Command-line errors are bad input too: exit 2 (not CLI11's own codes), with a message; --help 0.
cli() { # name, expected-substring, arguments...
  local name="$1" want="$2"; shift 2
  "$isph" "$@" > "$out/$name.log" 2>&1
  local rc=$?
  if [ $rc -ne 2 ] || ! grep -q -- "$want" "$out/$name.log"; then
    echo "FAIL $name: exit $rc, want 2 and '$want'; got: $(cat "$out/$name.log")"; fail=1
  else
    echo "ok   $name: $(head -1 "$out/$name.log")"
  fi
}
cli unknown_command "unknown command 'frobnicate': the commands are run, check" frobnicate
cli missing_case "case is required" run
cli unknown_option "not expected: --frob" run --frob "$src/cases/dambreak_2d.toml"
"$isph" --help > /dev/null 2>&1 || { echo "FAIL: --help exit $?"; fail=1; }
# More threads than cores: a warning, not a refusal.
"$isph" run "$src/cases/dambreak_2d.toml" --out "$out/threads" --quiet --threads 64 --set case.end_time=0.005 \
  > "$out/threads.log" 2>&1 && grep -q "warning: --threads 64 is more than the" "$out/threads.log" \
  && echo "ok   --threads 64: $(head -1 "$out/threads.log")" \
  || { echo "FAIL: --threads 64: $(cat "$out/threads.log")"; fail=1; }
# A valid run writes outputs that a third-party reader (VTK) opens.
sed -e 's/^end_time = 0.5/end_time = 0.02/' "$src/cases/dambreak_2d.toml" > "$out/short.toml"
"$isph" run "$out/short.toml" --out "$out/short" --quiet || { echo "FAIL: short run"; fail=1; }
for f in summary.json series.csv gauges.csv probes.csv particles.pvd case.resolved.toml; do
  [ -s "$out/short/$f" ] || { echo "FAIL: missing $f"; fail=1; }
done
"$isph" check "$out/short/case.resolved.toml" > /dev/null || { echo "FAIL: resolved case does not validate"; fail=1; }
if /usr/bin/python3 -c "import vtk" 2>/dev/null; then
  /usr/bin/python3 "$src/tests/unit/io/read_vtu.py" "$out/short/particles.pvd" > "$out/vtk.log" 2>&1 \
    || { echo "FAIL: VTK cannot read particles.pvd: $(cat "$out/vtk.log")"; fail=1; }
fi
exit $fail
