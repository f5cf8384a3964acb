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

# the main job's numbers beside seed 001's (sec. 3.1: 2D porosity 0.18; about 20 mm settlement after one roundtrip
# simulated, 12 mm measured by Wersäll et al.)
py=python3
[[ -x /usr/bin/python3 ]] && py=/usr/bin/python3   # Debian's, with python3-h5py (setup.sh installs it)
"$py" - "$out/seed001.h5" <<'PY' || true
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    n = f.attrs.get("settled_porosity")
    s = f["/series/settlement/settlement_0mm"][-1] if "/series/settlement/settlement_0mm" in f else float("nan")
print(f"starting 2D porosity {n:.3f} (seed 001: 0.18); surface-layer settlement after the roundtrip {1e3 * s:.1f} mm "
      f"(seed 001: about 20 mm simulated, 12 mm measured; negative: the surface rose)")
PY

echo
echo "output: $(cd "$out" 2>/dev/null && pwd || echo "$out")"
