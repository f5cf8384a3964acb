#!/usr/bin/env bash
# State hashes of every shipped scene's CI variant and the test scenes, one "scene<TAB>hash" line each:
#   bash scripts/state_hashes.sh [BUILD_DIR]      (default build/)
# Two builds give bitwise-identical runs when their tables agree (refactorings must keep them).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${1:-$ROOT/build}/apps/rollerdem"
[[ -x "$BIN" ]] || { echo "state_hashes.sh: no $BIN" >&2; exit 2; }
cd "$ROOT"
for s in apps/scenes/*_ci.toml apps/scenes/default.toml apps/scenes/seed001_roundtrip_reduced.toml tests/scenes/*.toml; do
    h=$("$BIN" run "$s" --no-output --quiet --print-hash --threads 2 2>&1 | sed -n 's/^state hash: //p' | tail -1)
    printf '%s\t%s\n' "$s" "${h:-FAILED}"
done
