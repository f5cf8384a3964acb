#!/usr/bin/env bash
# Set up and build rollerdem (scripts/setup.sh), then run the main job: the reduced seed 001 roundtrip
# (apps/scenes/seed001_roundtrip_reduced.toml) with its HDF5, XDMF and PNG plots.
#
#   bash scripts/run.sh [OUT_DIR] [EXTRA rollerdem ARGS...]
#
# OUT_DIR defaults to out/seed001; arguments after it (or all arguments, when the first one starts
# with '-') go to `rollerdem run` unchanged.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

out="out/seed001"
if (($# > 0)) && [[ "$1" != -* ]]; then
    out="$1"
    shift
fi

bash scripts/setup.sh

exe="build/apps/rollerdem"
[[ -x "$exe" ]] || { echo "run.sh: $exe was not built" >&2; exit 1; }

echo
echo "==> $exe run apps/scenes/seed001_roundtrip_reduced.toml --out $out --plot $*"
"$exe" run apps/scenes/seed001_roundtrip_reduced.toml --out "$out" --plot "$@"

echo
echo "output: $(cd "$out" 2>/dev/null && pwd || echo "$out")"
