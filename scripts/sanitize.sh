#!/usr/bin/env bash
# rollerdem under AddressSanitizer and UndefinedBehaviorSanitizer (issue 17 item 5), undefined behaviour fatal.
#
#   bash scripts/sanitize.sh          what .ci/run runs (scripts/test.sh): in build/, the scene parser and
#                                     checker, the saved-state file, the output writer and the tests that drive
#                                     them (tests/test_scene, _explicit, _hostile, _h5_writer.cpp) instrumented at
#                                     -O1 -g (tests/CMakeLists.txt: rollerdem_tests_san), linked with build/'s
#                                     uninstrumented rest; runs their [scene] and [io] tests and a fuzz of scenes
#                                     and states with the instrumented fuzzer (a hang there: 120 s)
#   bash scripts/sanitize.sh --all    the whole suite, every line instrumented (kernels too, the kernel menu's
#                                     general entry only), in build-asan/, by hand
#
# Needs scripts/setup.sh to have run. Leak detection is off (Kokkos and HDF5 keep process-lifetime allocations).
# Exits non-zero on a failed test or any sanitizer report (each aborts its process).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
ALL=0
for a in "$@"; do
    case "$a" in
        --all) ALL=1 ;;
        -h | --help) sed -n '2,/^set -euo/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "sanitize.sh: unknown argument '$a'" >&2; exit 2 ;;
    esac
done
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:${ASAN_OPTIONS:-}" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
export OMP_NUM_THREADS=1 OMP_PROC_BIND=false
rc=0
t0=$(date +%s)
if ((ALL)); then
    kokkos_dir="$(sed -n 's/^Kokkos_DIR:[A-Z]*=//p' build/CMakeCache.txt 2>/dev/null || true)"
    [[ -n "$kokkos_dir" ]] || { echo "sanitize.sh: build/ is not configured: run scripts/setup.sh first" >&2; exit 1; }
    cmake -S . -B build-asan -DKokkos_DIR="$kokkos_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
        -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" "-DROLLERDEM_KERNEL_MENU=general:1:1:1:1" \
        -DROLLERDEM_DISCOVER_TESTS=OFF >/dev/null
    cmake --build build-asan -j "${ROLLERDEM_JOBS:-2}" --target rollerdem_tests rollerdem_fuzz
    t1=$(date +%s)
    build-asan/tests/rollerdem_tests -r compact || rc=1
else
    [[ -f build/CMakeCache.txt ]] || { echo "sanitize.sh: build/ is not configured: run scripts/setup.sh first" >&2; exit 1; }
    cmake --build build -j "${ROLLERDEM_JOBS:-2}" --target rollerdem_tests_san rollerdem_fuzz_san
    t1=$(date +%s)
    # (the tests' own short fuzz is left to the two below)
    build/tests/rollerdem_tests_san "[scene]~[fuzz],[io]~[fuzz]" -r compact || rc=1
    mapfile -t corpus < <(ls apps/scenes/*.toml tests/scenes/*.toml perf/scenes/*.toml)
    build/tests/rollerdem_fuzz_san scenes --corpus "${corpus[@]}" --executions 1000 --seed 11 --timeout 120 --out build/fuzz-san/scenes || rc=1
    build/tests/rollerdem_fuzz_san states --scene tests/scenes/restart.toml --executions 60 --seed 11 --timeout 120 --out build/fuzz-san/states || rc=1
fi
t2=$(date +%s)
echo "sanitize.sh: build $((t1 - t0)) s, runs $((t2 - t1)) s: $([[ $rc == 0 ]] && echo ok || echo FAILED)"
exit "$rc"
