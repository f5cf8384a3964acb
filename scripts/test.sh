#!/usr/bin/env bash
# Set up and build rollerdem (scripts/setup.sh --cuda), run its test suite with CTest and the host side's tests under
# ASan + UBSan (scripts/sanitize.sh), and check that
# kernels, core, program and benchmark compile for CUDA (when nvcc is installed; no GPU is needed). Exits non-zero if any
# step failed. Environment: as for scripts/setup.sh; ROLLERDEM_CTEST_ARGS adds arguments to ctest.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

report="$(mktemp "${TMPDIR:-/tmp}/rollerdem-setup-report.XXXXXX")"
trap 'rm -f "$report"' EXIT

# ---------------------------------------------------------------- set-up, build, CUDA compile check
setup_rc=0
ROLLERDEM_SETUP_REPORT="$report" bash scripts/setup.sh --cuda || setup_rc=$?

# phase_field PHASE COLUMN: the seconds (2) or status (3) setup.sh reported for a phase, or "".
phase_field() { awk -F '\t' -v p="$1" -v c="$2" '$1 == p { v = $c } END { print v }' "$report"; }

secs_of() { local s; s="$(phase_field "$1" 2)"; echo "${s:-0}"; }
setup_secs=$(($(secs_of packages) + $(secs_of kokkos) + $(secs_of kokkos-cuda)))
build_secs="$(secs_of build)"
cuda_secs="$(secs_of cuda-kernels)"
build_status="$(phase_field build 3)"
cuda_status="$(phase_field cuda-kernels 3)"
[[ -n "$cuda_status" ]] || cuda_status="$(phase_field kokkos-cuda 3)"   # skipped (no nvcc) or failed
[[ -n "$build_status" ]] || build_status="not run"
[[ -n "$cuda_status" ]] || cuda_status="not run"

# ---------------------------------------------------------------- tests
tests_rc=0
tests_secs=0
tests_status="not run"
if [[ "$build_status" == ok ]]; then
    extra=()
    read -r -a extra <<<"${ROLLERDEM_CTEST_ARGS:-}"
    t0=$(date +%s)
    echo
    echo "==> phase: tests (ctest)"
    ctest --test-dir build -j 2 --output-on-failure --no-tests=error "${extra[@]}" || tests_rc=$?
    tests_secs=$(($(date +%s) - t0))
    if ((tests_rc == 0)); then tests_status=ok; else tests_status="FAILED (ctest exit $tests_rc)"; fi
fi

# ---------------------------------------------------------------- sanitizers (scripts/sanitize.sh: the host side)
san_rc=0
san_secs=0
san_status="not run"
if [[ "$build_status" == ok ]]; then
    t0=$(date +%s)
    echo
    echo "==> phase: sanitize (ASan + UBSan: scene parser, saved states, output writer, hostile-input regressions)"
    bash scripts/sanitize.sh || san_rc=$?
    san_secs=$(($(date +%s) - t0))
    if ((san_rc == 0)); then san_status=ok; else san_status="FAILED (sanitize.sh exit $san_rc)"; fi
fi

# ---------------------------------------------------------------- summary
failed=0
((setup_rc == 0)) || failed=1
((tests_rc == 0)) || failed=1
[[ "$tests_status" == ok ]] || failed=1
[[ "$san_status" == ok ]] || failed=1

echo
echo "test phase times: set-up ${setup_secs} s, build ${build_secs} s, tests ${tests_secs} s, sanitize ${san_secs} s, cuda-compile ${cuda_secs} s"
echo "  set-up:       packages, Kokkos, CUDA Kokkos (setup.sh exit ${setup_rc})"
echo "  build:        ${build_status}"
echo "  tests:        ${tests_status}"
echo "  sanitize:     ${san_status}"
case "$cuda_status" in
    ok | cached) echo "  cuda-compile: ok (${ROLLERDEM_CUDA_TARGETS:-rollerdem rollerdem_bench rollerdem_floor} compiled with nvcc: kernels, core, program, benchmark, floor kernel; not run, no GPU needed)" ;;
    "skipped: nvcc not found") echo "  cuda-compile: *** CUDA compile check SKIPPED: nvcc not found ***" ;;
    *) echo "  cuda-compile: ${cuda_status}" ;;
esac
if ((failed)); then
    echo "test.sh: FAILED"
    exit 1
fi
echo "test.sh: all passed"
