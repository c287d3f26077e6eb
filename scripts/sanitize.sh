#!/usr/bin/env bash
# Builds quadsim with AddressSanitizer and UndefinedBehaviorSanitizer (gcc) into
# build-sanitize/ and runs the whole test suite under them: the first error of either
# halts the program that made it, and its test fails.
# The Python module is left out: it is a shared object loaded by an uninstrumented
# interpreter, which the sanitizer runtimes cannot start in; the normal build runs its
# tests. Open MPI's own allocations that it never frees at exit are not reported
# (tests/lsan_suppressions.txt).
# Usage: scripts/sanitize.sh [extra cmake arguments]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/install_deps.sh"
jobs="$(nproc 2>/dev/null || echo 2)"
# -O1 -g1: line numbers in the reports at a fraction of the compile time of -O2 -g.
cmake -S "$root" -B "$root/build-sanitize" -DCMAKE_BUILD_TYPE=None -DCMAKE_C_FLAGS="-O1 -g1" -DCMAKE_CXX_FLAGS="-O1 -g1" \
  -DQUADSIM_SANITIZE=address,undefined -DQUADSIM_BUILD_BENCH=OFF -DQUADSIM_BUILD_PYTHON=OFF "$@"
cmake --build "$root/build-sanitize" -j"$jobs"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$root/tests/lsan_suppressions.txt:print_suppressions=0"
cd "$root/build-sanitize"
# The Slurm test checks the deployment (daemons, sbatch, mpirun), not our memory: not here.
ctest --output-on-failure -j"$jobs" -LE slurm
