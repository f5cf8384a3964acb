#!/usr/bin/env bash
# Clump bed against LAMMPS (issue 14 "Speed"): rollerdem's S2D-clumps bed at CI size (perf/scenes/s2d_clumps.toml,
# 628 clumps of 3080 pebbles), prepared and timed by rollerdem_bench with the peers' physics (--peer), then the same
# settled bed in LAMMPS as rigid bodies (fix rigid/small molecule, intra-body pairs excluded, fix enforce2d;
# lammps/s2d_clumps_run.in), 2 and 1 ranks against 2 and 1 threads, 10,000 steps each, one after the other.
# usage: perf/peers/clumps.sh       env: ROLLERDEM_PEERS_CACHE (default /tmp/rollerdem-peers), ROLLERDEM_BENCH,
# ROLLERDEM_BINARY (default build/perf/rollerdem_bench, build/apps/rollerdem). Needs Debian's lammps, python3-h5py.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/../.."
CACHE=${ROLLERDEM_PEERS_CACHE:-/tmp/rollerdem-peers}/clumps
BENCH=${ROLLERDEM_BENCH:-build/perf/rollerdem_bench}
BIN=${ROLLERDEM_BINARY:-build/apps/rollerdem}
STEPS=10000
PY=/usr/bin/python3   # Debian's, with python3-h5py (a python3 earlier on PATH may lack it)
mkdir -p "$CACHE/logs"
command -v lmp >/dev/null && $PY -c 'import h5py' 2>/dev/null || apt-get install -y lammps python3-h5py

# (a) rollerdem: prepare the bed once (cached), time 2 and 1 threads
for t in 2 1; do
  OMP_NUM_THREADS=$t "$BENCH" --scene s2d-clumps --size ci --peer --steps $STEPS --threads $t --tsv "$CACHE/rollerdem.tsv" \
    --cache "$CACHE/bench-cache" > "$CACHE/logs/rollerdem_t$t.log" 2>&1
  grep "particle-steps/s" "$CACHE/logs/rollerdem_t$t.log"
done

# (b) the same settled bed for LAMMPS: the bench's scene from its prepared state, first snapshot
"$BENCH" --scene s2d-clumps --size ci --peer --steps $STEPS --threads 1 --cache "$CACHE/bench-cache" --write-scene "$CACHE/s2d_clumps.toml" >/dev/null
state=$(ls -t "$CACHE"/bench-cache/s2d-clumps-ci-*.state | head -1)
"$BIN" run "$CACHE/s2d_clumps.toml" --load-prepared "$state" --out "$CACHE/bed" --quiet --threads 2 >/dev/null
$PY "$here/h5clumps2lmp.py" "$CACHE/bed/bench_s2d_clumps.h5" "$CACHE/s2d_clumps.data" 0

# (c) LAMMPS, 2 and 1 ranks
for np in 2 1; do
  (cd "$here/lammps" && OMP_NUM_THREADS=1 mpirun --allow-run-as-root -np $np lmp -in s2d_clumps_run.in -v in "$CACHE/s2d_clumps.data" \
     -v nsteps $STEPS -log none > "$CACHE/logs/lammps_np$np.log" 2>&1)
  grep "Loop time" "$CACHE/logs/lammps_np$np.log" | tail -2 | head -1
done

# (d) the table: pebble-steps/s, contacts per pebble at the end, ratio
python3 - "$CACHE" $STEPS <<'PY'
import re, sys
cache, steps = sys.argv[1], int(sys.argv[2])
rows = [l.rstrip('\n').split('\t') for l in open(cache + '/rollerdem.tsv')]
head, rows = rows[0], rows[1:]
rd = {}
for r in rows:
    d = dict(zip(head, r))
    rd[int(d['threads'])] = (float(d['psteps_per_s']), float(d['contacts_per_particle_end']), int(d['particles']))
print('| n | rollerdem pebble-steps/s | LAMMPS atom-steps/s | rollerdem/LAMMPS | contacts per pebble: rollerdem, LAMMPS |')
print('|---|---|---|---|---|')
for n in (2, 1):
    txt = open('%s/logs/lammps_np%d.log' % (cache, n)).read()
    m = [x for x in re.finditer(r'Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms', txt) if int(x.group(3)) == steps]
    cc = re.findall(r'^\s+\d+\s+\d+\s+[-\d.eE+]+\s+([-\d.eE+]+)\s*$', txt, re.M)
    lmp = int(m[-1].group(4)) * steps / float(m[-1].group(1))
    r = rd.get(n, (float('nan'), float('nan'), 0))
    print('| %d | %.3g | %.3g | %.2f | %.3f, %s |' % (n, r[0], lmp, r[0] / lmp, r[1], cc[-1] if cc else '-'))
PY
