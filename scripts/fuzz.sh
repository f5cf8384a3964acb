#!/usr/bin/env bash
# Fuzz the scene checker and the saved-state reader with tests/fuzz.cpp's seeded mutation driver (issue 17 item 5):
#
#   bash scripts/fuzz.sh [--seconds 1800] [--executions 100000] [--seed 1] [--build build] [--out out/fuzz]
#
# Two runs, one after the other: `scenes` over every shipped scene (apps/scenes, tests/scenes, perf/scenes) as the
# corpus, until --executions inputs or --seconds; then `states` on tests/scenes/restart.toml's prepared specimen
# for a fifth of --seconds (each input loads and runs a mutated state: some 50 per second). A hang is an input
# taking more than 10 s, a memory finding one needing more than 1 GB. Reproducers are kept in OUT/scenes and
# OUT/states (crash-N, hang-N, memory-N). Exits non-zero if either run found anything. Builds rollerdem_fuzz in
# the build folder first (scripts/setup.sh must have configured it).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SECONDS_BUDGET=1800 EXECUTIONS=100000 SEED=1 BUILD=build OUT=out/fuzz
while (($#)); do
    case "$1" in
        --seconds) SECONDS_BUDGET="$2"; shift 2 ;;
        --executions) EXECUTIONS="$2"; shift 2 ;;
        --seed) SEED="$2"; shift 2 ;;
        --build) BUILD="$2"; shift 2 ;;
        --out) OUT="$2"; shift 2 ;;
        -h | --help) sed -n '2,/^set -euo/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "fuzz.sh: unknown argument '$1'" >&2; exit 2 ;;
    esac
done
cmake --build "$BUILD" -j "${ROLLERDEM_JOBS:-2}" --target rollerdem_fuzz
FUZZ="$BUILD/tests/rollerdem_fuzz"
mapfile -t corpus < <(ls apps/scenes/*.toml tests/scenes/*.toml perf/scenes/*.toml)
rc=0
"$FUZZ" scenes --corpus "${corpus[@]}" --executions "$EXECUTIONS" --seconds "$SECONDS_BUDGET" --seed "$SEED" --out "$OUT/scenes" || rc=1
"$FUZZ" states --scene tests/scenes/restart.toml --executions "$EXECUTIONS" --seconds "$((SECONDS_BUDGET / 5 + 1))" --seed "$SEED" \
    --out "$OUT/states" || rc=1
exit "$rc"
