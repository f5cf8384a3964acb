#!/usr/bin/env bash
# Peer benchmark: times LAMMPS, LIGGGHTS and YADE on the same settled beds, then rollerdem_bench on the
# same beds, and prints the ratios (compare.py). Idempotent: the (slow) settled beds are cached.
# usage: perf/peers/run.sh [--quick]     (--quick: 2 ranks/threads only, no 1-rank runs)
# env:   ROLLERDEM_PEERS_CACHE (default /tmp/rollerdem-peers), ROLLERDEM_BENCH (default build/perf/rollerdem_bench),
#        ROLLERDEM_FLOOR (default rollerdem_floor beside the bench), ROLLERDEM_FLOOR_BATCHES (default "1 2": the
#        floor's scalar pair kernel and its packed SSE2 one, perf/floor.cpp --batch)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/../.."                                   # repo root, so a relative ROLLERDEM_BENCH works
quick=0; [[ ${1:-} == --quick ]] && quick=1
CACHE=${ROLLERDEM_PEERS_CACHE:-/tmp/rollerdem-peers}
BENCH=${ROLLERDEM_BENCH:-build/perf/rollerdem_bench}
mkdir -p "$CACHE/logs"
NPS="2"; [[ $quick == 1 ]] || NPS="2 1"

# timings are only worth keeping on a quiet machine: warn if other processes keep cores busy
python3 -c '
import time
def busy():
    v = [int(x) for x in open("/proc/stat").readline().split()[1:]]
    return sum(v[:8]) - v[3] - v[4], sum(v[:8])
b0, t0 = busy(); time.sleep(3); b1, t1 = busy()
cores = (b1 - b0) / (t1 - t0) * len([l for l in open("/proc/stat") if l[:3] == "cpu" and l[3].isdigit()])
if cores > 0.1: print("WARNING: other processes keep %.1f cores busy: timings will be noisy" % cores)'

# (a) peer codes (Debian 12 packages)
if ! command -v lmp >/dev/null; then
  apt-get update && apt-get install -y lammps liggghts yade
fi

# (b) settle each bed once with LAMMPS, 2 ranks (untimed; ~1.2 min S2D, ~8 min S3D).
# Written to a temporary name first so an interrupted settle is not mistaken for a finished one.
for s in s2d s3d; do
  d=$CACHE/${s}_settled.data
  if [[ ! -s $d ]]; then
    echo "settling $s with LAMMPS (2 ranks), log $CACHE/logs/${s}_settle.log"
    (cd "$here/lammps" && OMP_NUM_THREADS=1 mpirun --allow-run-as-root -np 2 \
       lmp -in ${s}_settle.in -v out "$d.tmp" -log "$CACHE/logs/${s}_settle.log" -screen none)
    mv "$d.tmp" "$d"
  fi
done

# (c) the same beds as text for YADE and rollerdem (2D: x y r; 3D: x y z r) and for LIGGGHTS
python3 "$here/lmpdata2xyzr.py" --2d "$CACHE/s2d_settled.data" "$CACHE/s2d_settled.xyzr" "$CACHE/s2d_settled_lig.data"
python3 "$here/lmpdata2xyzr.py" "$CACHE/s3d_settled.data" "$CACHE/s3d_settled.xyzr" "$CACHE/s3d_settled_lig.data"

# (d) peers, each case once, sequentially (rows appended to $CACHE/peers.tsv).
# lig_s2d_plate is not run: LIGGGHTS aborts with a moving mesh plate in 2D (README).
for np in $NPS; do
  for c in lmp_s2d_plate lmp_s2d_grav lmp_s3d lig_s3d lig_s2d_grav yade_s3d; do
    python3 "$here/bench.py" $c $np "$CACHE"
  done
done

# (e) rollerdem on the same beds (--cache: its generated scene files go to the cache, not into the repo)
if [[ -x $BENCH ]]; then
  for t in $NPS; do
    for sc in "s2d-plate s2d 10000" "s2d-gravity s2d 10000" "s3d s3d 5000"; do
      set -- $sc
      log=$CACHE/logs/rollerdem_$1_t$t.log
      echo "rollerdem $1, $t threads, log $log"
      OMP_NUM_THREADS=$t "$BENCH" --scene $1 --size full --bed "$CACHE/$2_settled.xyzr" --peer --steps $3 \
        --threads $t --tsv "$CACHE/rollerdem.tsv" --cache "$CACHE/rollerdem-cache" >"$log" 2>&1 \
        || echo "  FAILED (rc $?), see $log"
    done
  done
else
  echo "no executable $BENCH: rollerdem not run"
fi
# ... and the floor kernel (perf/floor.cpp) on the same beds and steps
FLOOR=${ROLLERDEM_FLOOR:-$(dirname "$BENCH")/rollerdem_floor}
if [[ -x $FLOOR ]]; then
  for t in $NPS; do
    for sc in "s2d-plate s2d 10000" "s2d-gravity s2d 10000" "s3d s3d 5000"; do
      set -- $sc
      for w in ${ROLLERDEM_FLOOR_BATCHES:-1 2}; do
        echo "floor $1, $t threads, batch $w"
        OMP_NUM_THREADS=$t "$FLOOR" --scene $1 --bed "$CACHE/$2_settled.xyzr" --steps $3 --threads $t --batch $w \
          --tsv "$CACHE/floor.tsv" >>"$CACHE/logs/floor.log" 2>&1 || echo "  FAILED (rc $?), see $CACHE/logs/floor.log"
      done
    done
  done
fi

# (f) the table
python3 "$here/compare.py" "$CACHE" | tee "$CACHE/compare.md"
