#!/usr/bin/env python3
"""Write a snapshot of a rollerdem run with clumps (HDF5, core/io/README.md), 2D or 3D, as a LAMMPS data file for
atom_style hybrid sphere molecular: one atom per pebble, its clump's body id + 1 as the molecule id (free
particles: a molecule each), and OUT.data.masses, LAMMPS `set atom` commands that give each pebble its area's (3D:
volume's) share of its body's mass, so that each LAMMPS body (whose mass is its pebbles' sum) weighs what
rollerdem's does. The pebbles' velocities and angular velocities (the snapshot's, a rigid motion of each body) go
into the data file's Velocities section, so the peers start from rollerdem's state, not from rest. With --xyzrb
FILE it also writes 'x y z r body mass vx vy vz wx wy wz' rows for YADE (body -1: a free particle; mass: the
body's; the pebble's velocity and its body's angular velocity). OUT.data.bodies is a fix rigid/small `infile`
with rollerdem's bodies (mass, centre of mass, world-frame inertia tensor, velocity, angular momentum), so that
LAMMPS integrates the same bodies rather than its pebble sums (which count overlaps twice).
usage: h5clumps2lmp.py RUN.h5 OUT.data [SNAPSHOT] [--xyzrb FILE] (SNAPSHOT: an index, default the last)"""
import sys
import h5py
import numpy as np

args = [a for a in sys.argv[1:]]
xyzrb = None
if '--xyzrb' in args:
    k = args.index('--xyzrb')
    xyzrb = args[k + 1]
    del args[k:k + 2]
f = h5py.File(args[0], 'r')
snaps = sorted(k for k in f['snapshots'].keys() if k.isdigit())
pick = snaps[int(args[2])] if len(args) > 2 else snaps[-1]
s = f['snapshots'][pick]
x, r, body = s['position'][...], s['radius'][...], s['body_id'][...].astype(np.int64)
mass = s['mass'][...]  # a pebble's row holds its body's mass
v, w = s['velocity'][...], s['angular_velocity'][...]
dim = x.shape[1]
w3 = w if dim == 3 else np.column_stack([np.zeros((len(r), 2)), w.reshape(-1)])
v3 = v if dim == 3 else np.column_stack([v, np.zeros(len(r))])
if xyzrb:
    xyz = x if dim == 3 else np.column_stack([x, np.zeros(len(r))])
    np.savetxt(xyzrb, np.column_stack([xyz, r, body, mass, v3, w3]), fmt=['%.12g'] * 4 + ['%d'] + ['%.12g'] * 7)
free = body < 0
body[free] = body.max() + 1 + np.arange(free.sum())
solid = np.pi * r * r if dim == 2 else 4.0 / 3.0 * np.pi * r ** 3
share = mass * solid / np.bincount(body, weights=solid)[body]
density = share / solid  # the data file's density column, consistent with OUT.data.masses (2D: per unit thickness)
lo, hi = x.min(axis=0) - 2 * r.max(), x.max(axis=0) + 2 * r.max()
box = ['%.9g %.9g xlo xhi' % (min(lo[0], 0.0), hi[0]), '%.9g %.9g ylo yhi' % (min(lo[1], 0.0), hi[1] + (0.1 if dim == 2 else 0.0))]
box.append('-0.5 0.5 zlo zhi' if dim == 2 else '%.9g %.9g zlo zhi' % (min(lo[2], 0.0), hi[2] + 0.1))
lines = ['rollerdem clump bed %s snapshot %s' % (args[0], pick), '', '%d atoms' % len(r), '1 atom types', ''] + box + \
        ['', 'Atoms # hybrid sphere molecular', '']
for i in range(len(r)):
    z = x[i, 2] if dim == 3 else 0.0
    lines.append('%d 1 %.12g %.12g %.12g %.12g %.12g %d' % (i + 1, x[i, 0], x[i, 1], z, 2 * r[i], density[i], body[i] + 1))
lines += ['', 'Velocities', '']
for i in range(len(r)):
    lines.append('%d %s' % (i + 1, ' '.join('%.12g' % c for c in list(v3[i]) + list(w3[i]))))
open(args[1], 'w').write('\n'.join(lines) + '\n')
open(args[1] + '.masses', 'w').write(''.join('set atom %d mass %.12g\n' % (i + 1, share[i]) for i in range(len(r))))

# rollerdem's bodies as a rigid/small infile: ID masstotal xcm ycm zcm ixx iyy izz ixy ixz iyz vxcm vycm vzcm lx ly lz ixcm iycm izcm
B = f['bodies'][pick]
bid, bm, bx, bv, bw, bi = B['id'][...], B['mass'][...], B['position'][...], B['velocity'][...], B['angular_velocity'][...], B['inertia'][...]
rows = []
for k in range(len(bid)):
    if dim == 3:
        w0, qx, qy, qz = B['orientation'][k]
        R = np.array([[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - w0 * qz), 2 * (qx * qz + w0 * qy)],
                      [2 * (qx * qy + w0 * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - w0 * qx)],
                      [2 * (qx * qz - w0 * qy), 2 * (qy * qz + w0 * qx), 1 - 2 * (qx * qx + qy * qy)]])
        I = R @ np.diag(bi[k]) @ R.T
        xc, vc, L = bx[k], bv[k], I @ bw[k]
    else:
        iz = bi[k] if np.ndim(bi[k]) == 0 else bi[k][0]
        I = np.diag([0.5 * iz, 0.5 * iz, iz])   # a lamina's: ixx + iyy = izz (fix enforce2d keeps only z)
        xc, vc = np.append(bx[k], 0.0), np.append(bv[k], 0.0)
        L = np.array([0.0, 0.0, iz * float(np.ravel(bw[k])[-1])])
    vals = [bm[k], *xc, I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2], *vc, *L]
    rows.append('%d %s 0 0 0' % (bid[k] + 1, ' '.join('%.15g' % v for v in vals)))
open(args[1] + '.bodies', 'w').write('# rollerdem bodies of %s snapshot %s\n%d\n' % (args[0], pick, len(rows)) + '\n'.join(rows) + '\n')
print(args[1], len(r), 'pebbles in', len(np.unique(body)), 'bodies')
