#!/usr/bin/env bash
# The harness on a machine with an NVIDIA GPU, in one call: build rollerdem on a CUDA Kokkos, check the GPU
# against the CPU on a short run, time the standard scenes, and write the table.
#
#   bash perf/gpu.sh [--quick]          # --quick: the CI-size scenes only
#
# Kokkos: $Kokkos_ROOT (or $ROLLERDEM_KOKKOS_CUDA_ROOT) when set, a CUDA (or HIP) install of the user's own;
# otherwise scripts/setup.sh --cuda builds Kokkos 3.4.01 from Debian's source with the CUDA 13 changes and
# sm_80 + sm_90 code (so that an H100 or H200 runs SASS at once instead of JIT-compiling PTX for minutes).
# The CPU reference is the OpenMP build in build/ (made by setup.sh).
#
# Output: $OUT (or perf-gpu/ when OUT is unset): gpu.tsv (rollerdem_bench rows, space column), gpu.md (the
# table), check.txt (GPU vs CPU), build.log.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
QUICK=0
[[ "${1:-}" == --quick ]] && QUICK=1
OUTDIR="${OUT:-$ROOT/perf-gpu}"
mkdir -p "$OUTDIR"
JOBS="$(nproc)"
log() { printf '\n==> %s\n' "$*"; }

# ---- 1. Kokkos with a device backend, and the CPU build
K="${Kokkos_ROOT:-${ROLLERDEM_KOKKOS_CUDA_ROOT:-}}"
if [[ -z "$K" ]]; then
    log "building the CUDA Kokkos (scripts/setup.sh --cuda; sm_80 + sm_90)"
    ROLLERDEM_JOBS="$JOBS" bash scripts/setup.sh --cuda >"$OUTDIR/build.log" 2>&1 || { tail -30 "$OUTDIR/build.log"; exit 1; }
    K="$ROOT/.deps/kokkos-cuda"
else
    log "using the Kokkos at $K; building the CPU reference"
    ROLLERDEM_JOBS="$JOBS" bash scripts/setup.sh >"$OUTDIR/build.log" 2>&1 || { tail -30 "$OUTDIR/build.log"; exit 1; }
fi
CXX_DEV="$K/bin/nvcc_wrapper"
grep -q 'define KOKKOS_ENABLE_HIP' "$K"/include/KokkosCore_config.h 2>/dev/null && CXX_DEV="${HIPCXX:-hipcc}"
[[ -x "$CXX_DEV" ]] || command -v "$CXX_DEV" >/dev/null || { echo "gpu.sh: no device compiler ($CXX_DEV)" >&2; exit 1; }

# ---- 2. the device build: every target compiled by the device compiler (nvcc_wrapper passes host code on)
log "configuring and building build-gpu/ with $CXX_DEV"
t0=$(date +%s)
cmake -S "$ROOT" -B "$ROOT/build-gpu" -DCMAKE_BUILD_TYPE=Release -DKokkos_ROOT="$K" -DCMAKE_CXX_COMPILER="$CXX_DEV" \
    -DCMAKE_CXX_EXTENSIONS=OFF -DCMAKE_CXX_FLAGS=-DKOKKOS_IMPL_HALF_TYPE_DEFINED >>"$OUTDIR/build.log" 2>&1
cmake --build "$ROOT/build-gpu" -j "$JOBS" --target rollerdem_bench rollerdem >>"$OUTDIR/build.log" 2>&1 || {
    tail -40 "$OUTDIR/build.log"
    exit 1
}
echo "device build: $(($(date +%s) - t0)) s"
CPU="$ROOT/build/perf/rollerdem_bench"
GPU="$ROOT/build-gpu/perf/rollerdem_bench"

# ---- 3. GPU against CPU on a short run: same bed (prepared by the CPU build), same steps
log "check: GPU against CPU, S2D CI size, 2000 steps"
rm -f "$OUTDIR/check.tsv"
"$CPU" --scene s2d-gravity --size ci --threads "$JOBS" --steps 2000 --tsv "$OUTDIR/check.tsv" --cache "$OUTDIR/cache-cpu" >/dev/null
"$GPU" --scene s2d-gravity --size ci --threads 1 --steps 2000 --tsv "$OUTDIR/check.tsv" --cache "$OUTDIR/cache-gpu" >/dev/null
python3 - "$OUTDIR/check.tsv" >"$OUTDIR/check.txt" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
cpu, gpu = rows[0], rows[1]
ok = True
for k in ("contacts_per_particle_end", "ke_end_J"):
    a, b = float(cpu[k]), float(gpu[k])
    rel = abs(a - b) / max(abs(a), 1e-30)
    # each build deposits its own bed (floating-point order differs by device): a statistical match is expected
    good = rel < 0.05 if k.startswith("contacts") else rel < 0.5
    ok &= good
    print(f"{k}: cpu {a:.6g} ({cpu['space']}), gpu {b:.6g} ({gpu['space']}), difference {100 * rel:.2f} % {'OK' if good else 'MISMATCH'}")
print("check:", "OK" if ok else "FAILED")
PY
cat "$OUTDIR/check.txt"

# ---- 4. timings: the same scenes on the GPU and on all CPU cores, in this run
log "timing"
scenes="s2d-gravity,s2d-plate,s3d,r20"
sizes="ci"
((QUICK)) || sizes="ci full"
rm -f "$OUTDIR/gpu.tsv"
for size in $sizes; do
    "$GPU" --scene "$scenes" --size "$size" --threads 1 --tsv "$OUTDIR/gpu.tsv" --cache "$OUTDIR/cache-gpu"
    "$CPU" --scene "$scenes" --size "$size" --threads "$JOBS" --tsv "$OUTDIR/gpu.tsv" --cache "$OUTDIR/cache-cpu"
done
python3 - "$OUTDIR/gpu.tsv" >"$OUTDIR/gpu.md" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
print("| scene | size | space | particles | steps | particle-steps/s | ns/particle-step: neighbor, pair, gather, integrate | ratio to CPU |")
print("|---|---|---|---|---|---|---|---|")
cpu = {(r["scene"], r["size"]): float(r["psteps_per_s"]) for r in rows if r["space"] != "cuda" and r["space"] != "hip"}
for r in rows:
    ratio = float(r["psteps_per_s"]) / cpu.get((r["scene"], r["size"]), float("nan"))
    print(f"| {r['scene']} | {r['size']} | {r['space']} ({r['threads']} thr) | {r['particles']} | {r['steps']} | {float(r['psteps_per_s']):.3g} | "
          f"{r['ns_neighbor']}, {r['ns_pair']}, {r['ns_gather']}, {r['ns_integrate']} | {ratio:.2f} |")
PY
cat "$OUTDIR/gpu.md"
echo "gpu.sh: tables in $OUTDIR"
