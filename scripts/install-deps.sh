#!/usr/bin/env bash
# Install the Debian packages isph needs (only the missing ones). Idempotent.
#   --petsc  also PETSc with hypre (petsc-dev, with OpenMPI), for isph_petsc and its tests
#            (docs/cluster.md); scripts/test.sh passes it, the main job does not need it.
set -euo pipefail
packages=(
  build-essential cmake git pkg-config clang-format
  libeigen3-dev libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libomp-dev clang libclang-rt-14-dev
  python3-numpy python3-matplotlib python3-vtk9
  # Bullet physics (double precision): free bodies' dynamics, supports and contact.
  libbullet-dev
  # AMG candidates compared by bench/ppe_solvers (bench/run --ppe-solvers); isph itself uses its
  # own AMG (src/isph/linsolve/amg.hpp says why) and builds without them.
  libviennacl-dev libhypre-dev
)
if [ "${1:-}" = "--petsc" ]; then
  packages+=(petsc-dev)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "isph: installing missing Debian packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
