#!/usr/bin/env bash
# Build isph and pass all its tests: the Release build runs every test (unit, physics,
# regression, and the PETSc backend's: isph_petsc is built beside isph when petsc-dev is
# installed, which this script does); a second build with AddressSanitizer +
# UndefinedBehaviorSanitizer runs the unit, regression and (all but the longest) physics tests.
# Installs missing Debian packages first. Idempotent.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/install-deps.sh" --petsc
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-2}"
# Idle OpenMP threads spin briefly, then sleep, unless the user chose (scripts/omp-env.sh).
source "$root/scripts/omp-env.sh"
# glibc's allocator uses 2 MB pages unless the user chose (scripts/malloc-env.sh).
source "$root/scripts/malloc-env.sh"
bash "$root/scripts/build.sh" "$root/build"
(cd "$root/build" && ctest --output-on-failure -j 1 --timeout 1500)
bash "$root/scripts/build.sh" "$root/build-sanitize" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DISPH_SANITIZE=ON
export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
(cd "$root/build-sanitize" && ctest --output-on-failure -j 1 -L "unit|regression" --timeout 1500)
# The physics tests under the sanitizers too, all but the longest: the 3D tanks, the 3D
# submerged box and girder (polygon and meshed), the meshed sphere, the floating and sinking boxes
# (free bodies: FreeBody.SlidesWhen..., restart.sh and the RigidWorld unit tests), the hybrid and
# disturbed 2D tanks, three wall-shear sweeps, the jet on a plate and the dam break's energy run. They
# exercise no code path the others miss (3D: DamBreak3D; meshes: the unit tests;
# obstacles and the surface-integral force: SubmergedBox2D, SubmergedGirder2D; the
# still-water set and the hybrid gradient: Tank2DStillWaterSetStaysStill and the Release run;
# no-slip walls: NoSlipGivesStokesLayer; initial velocities and the load parts: BodyLoadParts
# and the Release run; the energy columns: the Martin & Moyce run).
(cd "$root/build-sanitize" && ctest --output-on-failure -j 1 -L physics --timeout 1500 \
  -E "Tank3DPressureProfile|Tank3DStillWaterSetStaysStill|SubmergedBox3D|SubmergedGirder3D|MeshedGirder|MeshedSphere|BoxFloatsAtHalfItsHeightIn3D|BoxOfHalfTheWaterDensity|BoxOfTwiceTheWaterDensity|Tank2DHybridGradientKeepsItsLatticeMode|Tank2DAfterARandomDisturbance|NoSlipErrorShrinksWithResolution|FreeSlipHasNoWallShear|BlendLiesBetween|JetOnPlate|EnergyNeverRisesAboveItsStart")
