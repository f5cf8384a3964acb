#!/usr/bin/env bash
# rollerdem under AddressSanitizer and UndefinedBehaviorSanitizer (issue 17 item 5): a build in build-asan/
# (-O1 -g -fsanitize=address,undefined, undefined behaviour fatal, the kernel menu's general entry only, the same
# Kokkos as build/), then
#
#   bash scripts/sanitize.sh          the CI-sized subset: the scene parser and checker, the
#                                     saved-state reader, the output writer and the hostile-input regression
#                                     tests (the [scene] and [io] tests: the saved-state tests are tagged [io]
#                                     too; the [restart] runs and sweeps take long under ASan), and a fuzz of scenes
#                                     and states with the sanitized fuzzer (a hang there: 120 s, ASan being
#                                     some 7 times slower than a release build)
#   bash scripts/sanitize.sh --all    the whole suite, by hand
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
kokkos_dir="$(sed -n 's/^Kokkos_DIR:[A-Z]*=//p' build/CMakeCache.txt 2>/dev/null || true)"
[[ -n "$kokkos_dir" ]] || { echo "sanitize.sh: build/ is not configured: run scripts/setup.sh first" >&2; exit 1; }
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
t0=$(date +%s)
cmake -S . -B build-asan -DKokkos_DIR="$kokkos_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" "-DROLLERDEM_KERNEL_MENU=general:1:1:1:1" \
    -DROLLERDEM_DISCOVER_TESTS=OFF >/dev/null
cmake --build build-asan -j "${ROLLERDEM_JOBS:-2}" --target rollerdem_tests rollerdem_fuzz
t1=$(date +%s)
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:${ASAN_OPTIONS:-}" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
export OMP_NUM_THREADS=1 OMP_PROC_BIND=false
rc=0
if ((ALL)); then
    build-asan/tests/rollerdem_tests -r compact || rc=1
else
    build-asan/tests/rollerdem_tests "[scene],[io]" -r compact || rc=1
    mapfile -t corpus < <(ls apps/scenes/*.toml tests/scenes/*.toml perf/scenes/*.toml)
    build-asan/tests/rollerdem_fuzz scenes --corpus "${corpus[@]}" --executions 1000 --seed 11 --timeout 120 --out build-asan/fuzz/scenes || rc=1
    build-asan/tests/rollerdem_fuzz states --scene tests/scenes/restart.toml --executions 60 --seed 11 --timeout 120 --out build-asan/fuzz/states || rc=1
fi
t2=$(date +%s)
echo "sanitize.sh: build $((t1 - t0)) s, runs $((t2 - t1)) s: $([[ $rc == 0 ]] && echo ok || echo FAILED)"
exit "$rc"
