# The S3D setup that the YADE scripts share (s3d_run.py: spheres; s3d_clumps_run.py: clumps): the linear
# spring-dashpot contact as ViscElMat/ViscElPhys with explicit constants, kn = ks = 1.86e6 N/m, cs = 0, mu = 0.306
# (ViscElMat values combine in series, so each material gets 2x the contact value), five infinite walls (floor and
# four sides of a WX x WY box), gravity, no damping, dt = 6.5e-6 s, and the timed run with its YADE_TIMING line.
import math, time
from yade import *
from yade import utils

KN, MU, DT = 1.86e6, 0.306, 6.5e-6


def setup(cn, wx, wy):
    """Contact material with normal damping cn (N s/m, the contact's), the walls and the engines; returns
    (material id, number of walls)."""
    mat = O.materials.append(ViscElMat(density=2200.0, kn=2 * KN, ks=2 * KN, cn=2 * cn, cs=0.0, frictionAngle=math.atan(MU)))
    for w in [((0, 0, 0), 2), ((0, 0, 0), 0), ((wx, 0, 0), 0), ((0, 0, 0), 1), ((0, wy, 0), 1)]:
        O.bodies.append(utils.wall(w[0], axis=w[1], material=mat))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()], verletDist=0.001),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                        [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                        [Law2_ScGeom_ViscElPhys_Basic()]),
        NewtonIntegrator(damping=0.0, gravity=(0, 0, -9.81)),
    ]
    O.dt = DT
    return mat, len(O.bodies)


def grain_contacts(nwall, count):
    """Contacts between grains (walls left out) per grain, 2 x pairs / count."""
    return 2.0 * sum(1 for i in O.interactions if i.isReal and i.id1 >= nwall and i.id2 >= nwall) / count


def timed(count, nsteps):
    """Runs nsteps and prints the YADE_TIMING line (count particles); returns the wall time in s."""
    t0 = time.time()
    O.run(nsteps, True)
    dt = time.time() - t0
    print("YADE_TIMING spheres=%d steps=%d wall_s=%.3f ms_per_step=%.3f particle_steps_per_s=%.4g" %
          (count, nsteps, dt, 1e3 * dt / nsteps, count * nsteps / dt))
    return dt
