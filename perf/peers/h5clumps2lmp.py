#!/usr/bin/env python3
"""Write the last snapshot of a 2D rollerdem run with clumps (HDF5, core/io/README.md) as a LAMMPS data file for
atom_style hybrid sphere molecular: one atom per pebble, its clump's body id + 1 as the molecule id (free
particles: a molecule each), and OUT.data.masses, LAMMPS `set atom` commands that give each pebble its area's share
of its body's mass, so that each LAMMPS body (whose mass is its pebbles' sum) weighs what rollerdem's does.
usage: h5clumps2lmp.py RUN.h5 OUT.data [SNAPSHOT] (default: the last)"""
import sys
import h5py
import numpy as np

f = h5py.File(sys.argv[1], 'r')
snaps = sorted(k for k in f['snapshots'].keys() if k.isdigit())
pick = snaps[int(sys.argv[3])] if len(sys.argv) > 3 else snaps[-1]
s = f['snapshots'][pick]
x, r, body = s['position'][...], s['radius'][...], s['body_id'][...].astype(np.int64)
mass = s['mass'][...]  # a pebble's row holds its body's mass
free = body < 0
body[free] = body.max() + 1 + np.arange(free.sum())
lo, hi = x.min(axis=0) - 2 * r.max(), x.max(axis=0) + 2 * r.max()
lines = ['rollerdem clump bed %s snapshot %s' % (sys.argv[1], pick), '', '%d atoms' % len(r), '1 atom types', '',
         '%.9g %.9g xlo xhi' % (min(lo[0], 0.0), hi[0]), '%.9g %.9g ylo yhi' % (min(lo[1], 0.0), hi[1] + 0.1), '-0.5 0.5 zlo zhi', '',
         'Atoms # hybrid sphere molecular', '']
for i in range(len(r)):
    lines.append('%d 1 %.12g %.12g 0.0 %.12g 2230.0 %d' % (i + 1, x[i, 0], x[i, 1], 2 * r[i], body[i] + 1))
open(sys.argv[2], 'w').write('\n'.join(lines) + '\n')
area = np.pi * r * r
share = mass * area / np.bincount(body, weights=area)[body]
open(sys.argv[2] + '.masses', 'w').write(''.join('set atom %d mass %.12g\n' % (i + 1, share[i]) for i in range(len(r))))
print(sys.argv[2], len(r), 'pebbles in', len(np.unique(body)), 'bodies')
