#!/usr/bin/env python3
"""Convert a LAMMPS atom_style sphere data file (write_data) to plain text, one particle a line:
'x y z r' (3D) or, with --2d, 'x y r'. Optionally also write a copy without the '# sphere' comment on the
Atoms line, which LIGGGHTS-PUBLIC 3.8 does not accept, and without the Velocities section, so that LIGGGHTS
starts at rest as the other codes do (its `set` has no omega keyword to zero the spins).
usage: lmpdata2xyzr.py [--2d] in.data out.xyzr [out_liggghts.data]"""
import sys
args = sys.argv[1:]
two_d = '--2d' in args
args = [a for a in args if a != '--2d']
src = open(args[0]).read().splitlines()
if len(args) > 2:
    lig, skip = [], False
    for l in src:
        if l.startswith("Velocities"):
            skip = True
        elif skip and l.strip() and l.split()[0].isalpha():
            skip = False  # the next section
        if not skip:
            lig.append("Atoms" if l.startswith("Atoms") else l)
    open(args[2], 'w').write("\n".join(lig) + "\n")
i = next(k for k, l in enumerate(src) if l.startswith("Atoms")) + 2
out = []
while i < len(src) and src[i].strip():
    f = src[i].split()            # id type diameter density x y z [ix iy iz]
    xyz = f[4:6] if two_d else f[4:7]
    out.append(" ".join(xyz + ["%.9g" % (0.5 * float(f[2]))]))
    i += 1
open(args[1], 'w').write("\n".join(out) + "\n")
print(args[1], len(out), "particles")
