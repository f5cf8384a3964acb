# S3D-clumps timed phase for YADE (issue 14 "Speed"; run headless: yade -n -x -j2 s3d_clumps_run.py).
# Reads rollerdem's settled clump bed as 'x y z r body mass vx vy vz wx wy wz' rows (perf/peers/h5clumps2lmp.py --xyzrb), makes each
# body a YADE clump of its spheres (O.bodies.clump: members of one clump never interact), gives the clump
# rollerdem's body mass (its inertia scaled by the same factor: YADE sums its members' inertia, overlaps twice)
# and rollerdem's velocity and angular velocity (the velocity taken at YADE's centre of mass),
# box WX x WY (5 infinite walls), the S3D contact of s3d_common.py with
# cn = 15884 1/s x the mean body's half mass (LAMMPS's gamma_n times the effective mass of two mean bodies).
# Env: PACK (default /tmp/rollerdem-peers/clumps/s3d_clumps.xyzrb), NSTEPS (default 2000), WX, WY (default 0.1)
import os, sys
sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
from s3d_common import *
pack = os.environ.get('PACK', '/tmp/rollerdem-peers/clumps/s3d_clumps.xyzrb')
nsteps = int(os.environ.get('NSTEPS', '2000'))
wx, wy = float(os.environ.get('WX', '0.1')), float(os.environ.get('WY', '0.1'))
rows = [list(map(float, l.split())) for l in open(pack) if l.strip()]
bodies = {}
for x, y, z, r, b, m, vx, vy, vz, ox, oy, oz in rows:
    bodies.setdefault(int(b) if b >= 0 else -1 - len(bodies), [m, []])[1].append((x, y, z, r, Vector3(vx, vy, vz), Vector3(ox, oy, oz)))
mean_mass = sum(v[0] for v in bodies.values()) / len(bodies)
cn = 15884.0 * 0.5 * mean_mass
mat, nwall = setup(cn, wx, wy)
npeb = 0
for m, pebbles in bodies.values():
    ids = [O.bodies.append(utils.sphere(p[:3], p[3], material=mat)) for p in pebbles]
    npeb += len(ids)
    p0 = pebbles[0]
    if len(ids) == 1:
        st = O.bodies[ids[0]].state
        st.mass, st.vel, st.angVel = m, p0[4], p0[5]
        continue
    c = O.bodies.clump(ids)
    st = O.bodies[c].state
    f = m / st.mass
    st.mass = m
    st.inertia = st.inertia * f
    st.angVel = p0[5]
    # NewtonIntegrator's aspherical rotation integrates the angular momentum: set it to I w as well
    wl = st.ori.conjugate() * p0[5]
    st.angMom = st.ori * Vector3(st.inertia[0] * wl[0], st.inertia[1] * wl[1], st.inertia[2] * wl[2])
    st.vel = p0[4] - p0[5].cross(Vector3(*p0[:3]) - st.pos)

def ke():
    # translational and rotational kinetic energy of the bodies (clumps and free spheres)
    e = 0.0
    for b in O.bodies:
        if b.isClumpMember or b.id < nwall: continue
        s = b.state
        e += 0.5 * s.mass * s.vel.squaredNorm()
        w = s.ori.conjugate() * s.angVel
        e += 0.5 * sum(s.inertia[k] * w[k] ** 2 for k in range(3))
    return e

O.run(1, True)
print("pebbles %d  bodies %d  threads %s  contacts/pebble(start) %.3f  KE %.4g  cn %.4g" %
      (npeb, len(bodies), os.environ.get('OMP_NUM_THREADS', '?'), grain_contacts(nwall, npeb), ke(), cn))
timed(npeb, nsteps)
print("contacts/pebble(end) %.3f  KE_end %.6g" % (grain_contacts(nwall, npeb), ke()))
