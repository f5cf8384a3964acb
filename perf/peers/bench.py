#!/usr/bin/env python3
"""Time one peer case once and append a row to CACHE/peers.tsv (log in CACHE/logs/CASE_npN.log).
usage: bench.py CASE NPAR CACHE
CASE: lmp_s2d_plate lmp_s2d_grav lmp_s3d lig_s3d lig_s2d_grav lig_s2d_plate yade_s3d
NPAR = MPI ranks (LAMMPS, LIGGGHTS) or OpenMP threads (YADE).
wall_s = LAMMPS/LIGGGHTS 'Loop time' of the timed run; YADE time.time() around O.run(N, True).
Contacts/particle: particle pairs only (walls excluded), from the 'run 0' before and after the timed run.
ke_end_J: translational kinetic energy after the timed run (thermo 'ke', norm no; YADE sum 0.5 m v^2)."""
import os, re, socket, subprocess, sys, time
HERE = os.path.dirname(os.path.abspath(__file__))
case, npar, cache = sys.argv[1], int(sys.argv[2]), sys.argv[3]
NS = {'lmp_s2d_plate': 10000, 'lmp_s2d_grav': 10000, 'lig_s2d_grav': 10000, 'lig_s2d_plate': 10000,
      'lmp_s3d': 5000, 'lig_s3d': 5000, 'yade_s3d': 1000}[case]
scene = 's3d' if case.endswith('s3d') else 's2d'
mpi = ['mpirun', '--allow-run-as-root', '-np', str(npar)]
env = dict(os.environ, OMP_NUM_THREADS='1')      # MPI codes: one thread per rank
if case.startswith('lmp'):
    cmd = mpi + ['lmp', '-in', scene + '_run.in', '-v', 'in', '%s/%s_settled.data' % (cache, scene)]
    cwd = HERE + '/lammps'
elif case.startswith('lig'):
    # stdbuf: otherwise LIGGGHTS loses its error message when stdout is not a terminal
    cmd = ['stdbuf', '-o0'] + mpi + ['liggghts', '-in', scene + '_run.in', '-v', 'in', '%s/%s_settled_lig.data' % (cache, scene)]
    cwd = HERE + '/liggghts'
else:
    cmd = ['yade', '-n', '-x', '-j%d' % npar, 's3d_run.py']
    env.update(NSTEPS=str(NS), OMP_NUM_THREADS=str(npar), PACK='%s/s3d_settled.xyzr' % cache)
    cwd = HERE + '/yade'
if not case.startswith('yade'):
    cmd += ['-v', 'nsteps', str(NS), '-log', 'none']
    if case.endswith('s2d_grav'): cmd += ['-v', 'plate', '0']
def busy_s():
    # CPU seconds the whole machine has spent busy (not idle/iowait), from /proc/stat
    v = [int(x) for x in open('/proc/stat').readline().split()[1:]]
    return (sum(v[:8]) - v[3] - v[4]) / os.sysconf('SC_CLK_TCK')
load1 = os.getloadavg()[0]
b0, t0, c0 = busy_s(), time.time(), os.times()
log = '%s/logs/%s_np%d.log' % (cache, case, npar)
with open(log, 'w') as f:
    f.write('# ' + ' '.join(cmd) + '\n'); f.flush()
    r = subprocess.run(cmd, cwd=cwd, env=env, stdout=f, stderr=subprocess.STDOUT)
c1 = os.times()
# cores kept busy by *other* processes during the case (machine busy time minus the case's own CPU time):
# ~0 on a quiet machine; the 1-minute load average also counts the previous case, so it is only a hint
other = max(0.0, (busy_s() - b0) - (c1.children_user - c0.children_user + c1.children_system - c0.children_system)) / (time.time() - t0)
txt = open(log, errors='replace').read()
wall = parts = cstart = cend = ke = None
if case.startswith('yade'):
    m = re.search(r'YADE_TIMING spheres=(\d+) steps=(\d+) wall_s=([\d.]+)', txt)
    if m: parts, wall = int(m.group(1)), float(m.group(3))
    m = re.search(r'contacts/particle\(start\) ([\d.]+)', txt); cstart = m and m.group(1)
    m = re.search(r'contacts/particle\(end\) ([\d.]+)', txt); cend = m and m.group(1)
    m = re.search(r'KE_trans_end ([-\d.eE+]+)', txt); ke = m and m.group(1)
else:
    for m in re.finditer(r'Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms', txt):
        if int(m.group(3)) == NS: wall, parts = float(m.group(1)), int(m.group(4))
    # thermo rows 'step atoms ke top ccavg [mass]': first = 'run 0' before, last = 'run 0' after the timed run
    rows = re.findall(r'^\s+(\d+)\s+(\d+)\s+([-\d.eE+]+)\s+([-\d.eE+]+)\s+([-\d.eE+]+)(?:\s+([-\d.eE+]+))?\s*$', txt, re.M)
    if rows and wall:
        cstart, cend, ke = rows[0][4], rows[-1][4], rows[-1][2]
row = [case, npar, parts, NS, '%.2f' % wall if wall else 'FAIL', '%.4g' % (parts * NS / wall) if wall else '-',
       cstart, cend, ke, time.strftime('%Y-%m-%dT%H:%M:%S'), socket.gethostname(), os.cpu_count(),
       '%.2f' % load1, '%.2f' % other, r.returncode]
tsv = cache + '/peers.tsv'
with open(tsv, 'a') as f:
    if f.tell() == 0:
        f.write('case\tranks\tparticles\tsteps\twall_s\tpsteps_per_s\tcontacts_per_particle_start\t'
                'contacts_per_particle_end\tke_end_J\tdate\thost\tnproc\tload1_start\tother_cores\trc\n')
    f.write('\t'.join('-' if v is None else str(v) for v in row) + '\n')
print('\t'.join('-' if v is None else str(v) for v in row))
