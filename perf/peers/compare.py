#!/usr/bin/env python3
"""Markdown comparison of rollerdem against LAMMPS, LIGGGHTS and YADE on the same settled beds.
usage: compare.py CACHE     (reads CACHE/peers.tsv from bench.py and CACHE/rollerdem.tsv from rollerdem_bench)
The latest row per (case, ranks) and per (scene, threads) is used; rows are appended in time order.
Columns are found by header name, so extra rollerdem columns (e.g. 'mode') do not matter."""
import math, os, sys

CT, KT, KE_REST = 3.0, 5.0, 1e-3          # contacts within 3 %; KE within 5 %, or both below 1e-3 J / 1000 particles
SCENES = [('S2D plate', 's2d-plate', ['lmp_s2d_plate', 'lig_s2d_plate']),
          ('S2D gravity', 's2d-gravity', ['lmp_s2d_grav', 'lig_s2d_grav']),
          ('S3D', 's3d', ['lmp_s3d', 'lig_s3d', 'yade_s3d'])]
CODES = ['LAMMPS', 'LIGGGHTS', 'YADE']
CODE = {'lmp': 'LAMMPS', 'lig': 'LIGGGHTS', 'yade': 'YADE'}


def read(path, key):
    """Latest row per key, as dicts by header name ({} if the file is missing)."""
    if not os.path.exists(path):
        return {}
    lines = [l.rstrip('\n').split('\t') for l in open(path) if l.strip()]
    head, out = lines[0], {}
    for l in lines[1:]:
        if l[0] == head[0]:                 # a header written again by a later append (columns may have changed)
            head = l
            continue
        r = dict(zip(head, l))
        # full-size beds only ('full' or 'full-bed'); rollerdem rows from --peer runs only
        if r.get('size', 'full').startswith('full') and r.get('mode', 'peer') == 'peer':
            out[key(r)] = r
    return out


def num(r, k):
    try:
        v = float(r[k])
        return v if math.isfinite(v) else None
    except (KeyError, TypeError, ValueError):
        return None


def g(v, f='%.3g'):
    return '-' if v is None else f % v


def pct(a, b):
    return None if a is None or not b else 100.0 * (a - b) / abs(b)


cache = sys.argv[1]
peers = read(cache + '/peers.tsv', lambda r: (r['case'], int(r['ranks'])))
rd = read(cache + '/rollerdem.tsv', lambda r: (r['scene'], int(r['threads'])))
# the floor kernel (perf/floor.cpp): the least a step on these beds costs, timed in the same run
# (rows before the floor had --batch are its scalar kernel, batch 1)
floor = read(cache + '/floor.tsv', lambda r: (r['scene'], int(r['threads']), int(r.get('batch', 1))))
ns = sorted({n for _, n in peers} | {n for _, n in rd})

print('## Speed: particle-steps/s (ratio = rollerdem / peer; > 1: rollerdem faster)\n')
print('n = OpenMP threads for rollerdem and YADE, MPI ranks for LAMMPS and LIGGGHTS. Source: `%s`.\n' % cache)
print('| scene | n | rollerdem | ' + ' | '.join('%s | rollerdem/%s' % (c, c) for c in CODES) + ' | floor | rollerdem/floor | floor SIMD | floor SIMD/LAMMPS |')
print('|---|---|---|' + '---|---|' * (len(CODES) + 2))
for name, scene, cases in SCENES:
    for n in ns:
        r = rd.get((scene, n))
        mine = num(r, 'psteps_per_s') if r else None
        cells = []
        for code in CODES:
            case = next((c for c in cases if CODE[c.split('_')[0]] == code), None)
            p = peers.get((case, n))
            if case is None:
                cells += ['n/a', '']
            elif p is None:
                cells += ['failed (README)' if case == 'lig_s2d_plate' else 'not run', '']
            elif num(p, 'psteps_per_s') is None:
                cells += ['FAILED (rc %s)' % p.get('rc', '?'), '']
            else:
                ps = num(p, 'psteps_per_s')
                cells += [g(ps), g(mine / ps, '%.2f') if mine else '-']
        fr = num(floor.get((scene, n, 1)), 'psteps_per_s') if (scene, n, 1) in floor else None
        cells += [g(fr) if fr else 'not run', g(mine / fr, '%.2f') if mine and fr else '-']
        fv = num(floor.get((scene, n, 2)), 'psteps_per_s') if (scene, n, 2) in floor else None
        lp = peers.get((cases[0], n))
        lr = num(lp, 'psteps_per_s') if lp else None
        cells += [g(fv) if fv else 'not run', g(fv / lr, '%.2f') if fv and lr else '-']
        print('| %s | %d | %s | %s |' % (name, n, g(mine) if r else 'not run', ' | '.join(cells)))

print('\n## Physics check: rollerdem vs LAMMPS after the timed run\n')
print('Rule: OK if contacts/particle at the end agree within %g %% and the translational KE at the end agrees '
      'within %g %%, or both KE are below %g J per 1000 particles (a bed at rest: KE is noise). '
      'Contacts = particle pairs only, walls excluded. The LAMMPS row with the same n is used, else any n.\n'
      % (CT, KT, KE_REST))
print('| scene | n | particles rd / LAMMPS | steps rd / LAMMPS | contacts/p start rd / LAMMPS | contacts/p end rd / LAMMPS '
      '| diff % | KE end rd / LAMMPS (J) | diff % | check |')
print('|---|---|---|---|---|---|---|---|---|---|')
for name, scene, cases in SCENES:
    lmp = {n: p for (c, n), p in peers.items() if c == cases[0] and num(p, 'psteps_per_s')}
    for n in ns:
        r = rd.get((scene, n))
        p = lmp.get(n) or next(iter(lmp.values()), None)
        if r is None or p is None:
            continue
        c1, c0 = num(r, 'contacts_per_particle_end'), num(p, 'contacts_per_particle_end')
        k1, k0 = num(r, 'ke_end_J'), num(p, 'ke_end_J')
        dc, dk = pct(c1, c0), pct(k1, k0)
        rest = KE_REST * num(p, 'particles') / 1000.0
        ok_c = dc is not None and abs(dc) <= CT
        ok_k = (dk is not None and abs(dk) <= KT) or (k1 is not None and k0 is not None and k1 < rest and k0 < rest)
        same = r['particles'] == p['particles'] and r['steps'] == p['steps']
        check = ('OK' if ok_c and ok_k else 'DIFFERS') + ('' if same else ' (particles/steps differ)')
        if int(p['ranks']) != n:
            check += ' (LAMMPS n=%s)' % p['ranks']
        print('| %s | %d | %s / %s | %s / %s | %s / %s | %s / %s | %s | %s / %s | %s | %s |' % (
            name, n, r['particles'], p['particles'], r['steps'], p['steps'],
            g(num(r, 'contacts_per_particle_start'), '%.4f'), g(num(p, 'contacts_per_particle_start'), '%.4f'),
            g(c1, '%.4f'), g(c0, '%.4f'), g(dc, '%+.2f'), g(k1, '%.4g'), g(k0, '%.4g'), g(dk, '%+.1f'), check))

if floor:
    print('\n## The floor kernel against LAMMPS (printed, not checked: the floor is timed, not compared)\n')
    print('The SIMD floor (`--batch 2`) runs the same operations per pair in packed lanes: its contacts and kinetic '
          'energy must equal the scalar floor\'s to every written digit (last column).\n')
    print('| scene | n | contacts/p end floor / LAMMPS | KE end floor / LAMMPS (J) | SIMD floor bitwise the same |')
    print('|---|---|---|---|---|')
    for name, scene, cases in SCENES:
        lmp = {n: p for (c, n), p in peers.items() if c == cases[0] and num(p, 'psteps_per_s')}
        for n in ns:
            f, p = floor.get((scene, n, 1)), lmp.get(n) or next(iter(lmp.values()), None)
            if f is None or p is None:
                continue
            v = floor.get((scene, n, 2))
            keys = ('particles', 'steps', 'contacts_per_particle_end', 'ke_end_J')
            same = 'not run' if v is None else ('yes' if all(v[k] == f[k] for k in keys) else 'NO: %s / %s J' % (v['ke_end_J'], f['ke_end_J']))
            print('| %s | %d | %s / %s | %s / %s | %s |' % (name, n, g(num(f, 'contacts_per_particle_end'), '%.4f'),
                  g(num(p, 'contacts_per_particle_end'), '%.4f'), g(num(f, 'ke_end_J'), '%.4g'), g(num(p, 'ke_end_J'), '%.4g'), same))

print('\n## Rows used\n')
print('| code | case | n | wall s | date | host | note |')
print('|---|---|---|---|---|---|---|')
for (c, n), p in sorted(peers.items(), key=lambda kv: (kv[0][1], kv[0][0])):
    print('| %s | %s | %d | %s | %s | %s (nproc %s) | other processes: %s cores, load avg at start %s, rc %s |' % (
        CODE[c.split('_')[0]], c, n, p['wall_s'], p['date'], p['host'], p['nproc'], p.get('other_cores', '-'),
        p['load1_start'], p['rc']))
for (s, n), r in sorted(rd.items(), key=lambda kv: (kv[0][1], kv[0][0])):
    print('| rollerdem | %s | %d | %s | %s | - | kernel %s, commit %s |' % (
        s, n, r.get('wall_s', '-'), r.get('date', '-'), r.get('kernel', '-'), r.get('commit', '-')))
if not rd:
    print('\n(no full-size --peer rows in %s/rollerdem.tsv: rollerdem not run)' % cache)
