# Sourced by main.sh and test.sh: how idle OpenMP threads wait, unless the user chose
# (OMP_WAIT_POLICY or GOMP_SPINCOUNT set). A bounded spin: an idle thread polls for 10 000
# rounds (tens of microseconds) before it sleeps. Measured (docs/running.md, "Threads"): on an
# idle machine 12 % faster per step than OMP_WAIT_POLICY=passive, whose every fork and barrier
# costs a sleep and a wake-up; beside two busy processes 4.4 s against passive's 5.4 s and
# libgomp's default (300 000 rounds) 15.9 s.
if [ -z "${OMP_WAIT_POLICY:-}" ] && [ -z "${GOMP_SPINCOUNT:-}" ]; then
  export GOMP_SPINCOUNT=10000
fi
