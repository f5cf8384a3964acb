#!/usr/bin/env python3
"""Kinetic energy of a driven bed over time, rollerdem against LAMMPS on the same settled bed (issue 5's physics check
for the S2D plate). A 25 Hz plate makes the bed's kinetic energy swing by a factor of 3 within 400 steps, so the value
at the last step (what compare.py checks) says little; this compares the whole series and its means.

    python3 perf/peers/ke_series.py [--case s2d-plate|s2d-gravity] [--steps 10000] [--every 200] [--np 2]
                                    [--cache /tmp/rollerdem-peers] [--rollerdem build/apps/rollerdem]
                                    [--bench build/perf/rollerdem_bench]

Needs the settled beds of perf/peers/run.sh in the cache. LAMMPS runs perf/peers/lammps/s2d_run.in with its thermo
every --every steps (translational kinetic energy, 'ke'); rollerdem runs the harness's case scene
(rollerdem_bench --write-scene, the peers' physics) with its energy series every --every steps
(/series/energy/kinetic_translation). Prints both series, and the means over the last cycle and over all but the
first 20 % of the run. Both codes start at rest from the same positions; rollerdem's result does not depend on its
thread count, so it runs on one thread."""
import argparse, os, re, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def lammps_series(a, work):
    src = open(os.path.join(HERE, "lammps", "s2d_run.in")).read()
    src = re.sub(r"^thermo +5000$", "thermo          %d" % a.every, src, flags=re.M)
    inp = os.path.join(work, "s2d_run_series.in")
    open(inp, "w").write(src)
    log = os.path.join(work, "lammps.log")
    cmd = ["mpirun", "--allow-run-as-root", "-np", str(a.np), "lmp", "-in", inp, "-v", "in", "%s/s2d_settled.data" % a.cache,
           "-v", "nsteps", str(a.steps), "-log", log]
    if a.case == "s2d-gravity":
        cmd += ["-v", "plate", "0"]
    subprocess.run(cmd, cwd=work, env=dict(os.environ, OMP_NUM_THREADS="1"), check=True, stdout=subprocess.DEVNULL)
    out, timed = {}, False
    for line in open(log):
        words = line.lower().split()
        if words[:1] == ["step"] and "cpu" in words:
            timed = True  # the timed run's thermo header ('step atoms ke c_ytop cpu')
            continue
        r = line.split()
        if timed and len(r) == 5 and r[0].isdigit():
            out[int(r[0])] = float(r[2])
        if timed and line.startswith("Loop time"):
            break
    return out


def rollerdem_series(a, work):
    import h5py  # Debian python3-h5py
    scene = os.path.join(work, "rollerdem_case.toml")
    subprocess.run([a.bench, "--child", "--threads", "1", "--scene", a.case, "--size", "full", "--bed", "%s/s2d_settled.xyzr" % a.cache,
                    "--peer", "--steps", str(a.steps), "--write-scene", scene, "--cache", os.path.join(work, "cache")], check=True,
                   stdout=subprocess.DEVNULL)
    text = open(scene).read()
    dt = float(re.search(r"^dt = ([0-9.eE+-]+)", text, flags=re.M).group(1))
    text = re.sub(r"^\[output\]$", "[output]\nseries_interval = %.17g" % (a.every * dt), text, count=1, flags=re.M)
    open(scene, "w").write(text)
    out_dir = os.path.join(work, "rollerdem")
    subprocess.run([a.rollerdem, "run", scene, "--out", out_dir, "--threads", "1", "--quiet"], check=True)
    h5 = [f for f in os.listdir(out_dir) if f.endswith(".h5")][0]
    e = h5py.File(os.path.join(out_dir, h5), "r")["series/energy"]
    series = {int(round(s)): float(k) for s, k in zip(e["step"][:], e["kinetic_translation"][:])}
    f = re.search(r"^frequency = ([0-9.eE+-]+)", text, flags=re.M)  # the plate's (gravity only: none)
    period = int(round(1.0 / float(f.group(1)) / dt)) if f else a.steps
    return series, period


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default="s2d-plate", choices=["s2d-plate", "s2d-gravity"])
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--every", type=int, default=200)
    ap.add_argument("--np", type=int, default=2, help="LAMMPS MPI ranks")
    ap.add_argument("--cache", default=os.environ.get("ROLLERDEM_PEERS_CACHE", "/tmp/rollerdem-peers"))
    ap.add_argument("--rollerdem", default=os.path.join(ROOT, "build/apps/rollerdem"))
    ap.add_argument("--bench", default=os.path.join(ROOT, "build/perf/rollerdem_bench"))
    a = ap.parse_args()
    work = os.path.join(a.cache, "ke_series_" + a.case)
    os.makedirs(work, exist_ok=True)
    lmp = lammps_series(a, work)
    rd, cycle = rollerdem_series(a, work)
    steps = sorted(s for s in lmp if s in rd)
    if not steps:
        sys.exit("no common steps in the two series")
    print("| step | LAMMPS KE (J) | rollerdem KE (J) | rollerdem / LAMMPS |")
    print("|---|---|---|---|")
    for s in steps:
        print("| %d | %.4g | %.4g | %s |" % (s, lmp[s], rd[s], "%.3f" % (rd[s] / lmp[s]) if lmp[s] > 0 else ""))
    for label, lo in (("last cycle", a.steps - cycle), ("last 80 %", a.steps // 5)):
        sel = [s for s in steps if s >= lo]
        ml, mr = sum(lmp[s] for s in sel) / len(sel), sum(rd[s] for s in sel) / len(sel)
        print("mean KE over the %s (steps %d-%d, %d samples): LAMMPS %.4g J, rollerdem %.4g J, ratio %.3f" % (label, lo, a.steps, len(sel), ml, mr, mr / ml))


if __name__ == "__main__":
    main()
