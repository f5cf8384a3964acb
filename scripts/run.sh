#!/usr/bin/env bash
# Set up and build rollerdem (scripts/setup.sh), then run the default scene.
#
#   bash scripts/run.sh [OUT_DIR] [EXTRA rollerdem ARGS...]
#
# OUT_DIR defaults to out/default; arguments after it (or all arguments, when the first one starts
# with '-') go to `rollerdem run` unchanged.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

out="out/default"
if (($# > 0)) && [[ "$1" != -* ]]; then
    out="$1"
    shift
fi

bash scripts/setup.sh

exe="build/apps/rollerdem"
[[ -x "$exe" ]] || { echo "run.sh: $exe was not built" >&2; exit 1; }

echo
echo "==> $exe run apps/scenes/default.toml --out $out $*"
"$exe" run apps/scenes/default.toml --out "$out" "$@"

echo
echo "output: $(cd "$out" 2>/dev/null && pwd || echo "$out")"
