#!/usr/bin/env python3
"""Run time against error (issue 5): what the time step, the neighbour skin and stiffness softening cost in the
observables users read, judged against the spread of an ensemble of converged reference runs.

    python3 perf/accuracy.py [--scene s2d-drum|roundtrip|all|none] [--seeds 3] [--jobs 2] [--out DIR] [--frequency]
                             [--float-rollerdem BUILD/apps/rollerdem] [--only LABEL,...]

Precision: --float-rollerdem names the rollerdem of a build configured with -DROLLERDEM_PAIR_PRECISION=float (the
per-pair springs, results and losses stored in float; the contact law and all sums in double; positions and
velocities double). It adds the variant "pair data float": the default scene run by that build. --only keeps the
reference, the default and the variants whose labels start with one of the given words (e.g. --only pair).

Scenes: s2d-drum (the harness's S2D with a 25 Hz drum, CI size: 2000 discs, rollerdem_bench --write-scene) and
roundtrip (apps/scenes/seed001_roundtrip_ci.toml). Every variant runs once per random seed (scene.seed: a
different bed), as one `rollerdem sweep` per variant, so beds are deposited once per seed and step and only the
run phase is timed. The reference is half the scene's default step with the default skin and full stiffness (its
distance from the default, in sigma, shows whether the default is converged). For each observable the error of a variant is |mean(variant) - mean(reference)| in units of the
scatter that difference has from seed to seed alone (sigma: the seed-to-seed standard deviation, pooled over all
variants, times sqrt(1/n_variant + 1/n_reference)); below about 2 the variant cannot be told from the reference
with this many seeds. Also in % of the reference mean. Cost is the mean run-phase wall time relative to the scene's
default (and the particle-steps, which do not depend on what else the machine does). The Pareto front is over (cost, worst sigma error). Writes DIR/accuracy.md and DIR/accuracy.csv.
"""
import argparse, csv, math, os, re, statistics, subprocess, sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OBSERVABLES = ["settlement_0mm", "final_band0_porosity", "final_band1_porosity", "drum_amplitude", "sinkage"]


def sweep(bin_, scene, axes, out, jobs):
    cmd = [bin_, "sweep", scene, "--jobs", str(jobs), "--case-threads", "1", "--no-plot", "--out", out]
    for a in axes:
        cmd += ["--axis", a]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        sys.exit("sweep failed: %s\n%s" % (" ".join(cmd), r.stdout[-3000:]))
    return list(csv.DictReader(open(os.path.join(out, "summary.csv"))))


def soften(text, factor):
    """Every stiffness of the scene divided by factor (kn, ks in N/m or emod in Pa)."""
    def div(m):
        return "%s = %.6g" % (m.group(1), float(m.group(2)) / factor)
    return re.sub(r"^(kn|ks|emod) = ([0-9.eE+-]+)", div, text, flags=re.M)


def variants(name, base_text):
    """(label, scene text, sweep axes besides the seed) of one scene; the first is the reference, the second the default."""
    if name == "s2d-drum":  # fixed dt in the scene (1e-5 s = 6.8 % of the smallest pair's contact)
        dt = 1e-5
        rmin = 0.0025
        out = [("reference dt/2", base_text, ["run.dt=%g" % (dt / 2)]), ("default dt = 1e-5 s", base_text, [])]
        out += [("dt x 2", base_text, ["run.dt=%g" % (2 * dt)]), ("dt x 3", base_text, ["run.dt=%g" % (3 * dt)])]
        out += [("skin 0.1 r_min", base_text, ["neighbor.skin=%g" % (0.1 * rmin)]), ("skin 1 r_min", base_text, ["neighbor.skin=%g" % rmin])]
        out += [("k / 4, dt x 2", soften(base_text, 4), ["run.dt=%g" % (2 * dt)]), ("k / 16, dt x 4", soften(base_text, 16), ["run.dt=%g" % (4 * dt)])]
        return out
    # roundtrip: dt = safety x the recommended step
    out = [("reference safety 0.25", base_text, ["run.safety=0.25"]), ("default safety 0.5", base_text, [])]
    out += [("safety 0.9", base_text, ["run.safety=0.9"])]
    # (the scene has no [neighbor] table to set a key in: the default skin is 0.2 r_min = 1.6 mm)
    out += [("skin 0.1 r_min", base_text + "\n[neighbor]\nskin = 0.0008\n", []), ("skin 1 r_min", base_text + "\n[neighbor]\nskin = 0.008\n", [])]
    out += [("E* / 4", soften(base_text, 4), []), ("E* / 16", soften(base_text, 16), [])]
    return out


def frequency_sweep(a, seeds):
    """Seed 001's frequency sweep on the CI roundtrip at full and at quarter stiffness: softening by 4 should halve
    the bed's natural frequencies (sqrt(k)), and with them the resonance (largest drum amplitude) and the optimum
    (largest settlement)."""
    base = open(os.path.join(ROOT, "apps/scenes/seed001_roundtrip_ci.toml")).read()
    base += "\n[settlement]\nx = [0.8, 1.2]\ndepths = [0.0, 0.06]\nthickness = 0.03\n"
    freqs = "roller.frequency=8,12,16,20,25,30"
    md = ["\n### frequency sweep (roundtrip, %d seeds per point): mean over seeds\n" % a.seeds,
          "| stiffness | f (Hz) | drum_amplitude (m) | settlement_0mm (m) | sinkage (m) |", "|---|---|---|---|---|"]
    peaks = []
    for label, text in (("E* = 10 MPa", base), ("E* / 4", soften(base, 4))):
        spath = os.path.join(a.out, "freq_%s.toml" % ("k" if text is base else "k4"))
        open(spath, "w").write(text)
        print("frequency sweep: %s ..." % label, flush=True)
        cases = sweep(a.rollerdem, spath, [freqs, seeds], spath[:-5], a.jobs)
        by_f = {}
        for c in cases:
            by_f.setdefault(float(c["roller.frequency"]), []).append(c)
        best = {"drum_amplitude": (0, 0), "settlement_0mm": (0, 0)}
        for f in sorted(by_f):
            m = {o: statistics.mean(float(c[o]) for c in by_f[f]) for o in ("drum_amplitude", "settlement_0mm", "sinkage")}
            md.append("| %s | %g | %.4g | %.4g | %.4g |" % (label, f, m["drum_amplitude"], m["settlement_0mm"], m["sinkage"]))
            for o in best:
                if m[o] > best[o][0]:
                    best[o] = (m[o], f)
        peaks.append((label, best["drum_amplitude"][1], best["settlement_0mm"][1]))
    md.append("")
    for label, fa, fs in peaks:
        md.append("- %s: largest drum amplitude at %g Hz, largest surface settlement at %g Hz" % (label, fa, fs))
    return md


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="all")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="out/accuracy")
    ap.add_argument("--rollerdem", default=os.path.join(ROOT, "build/apps/rollerdem"))
    ap.add_argument("--bench", default=os.path.join(ROOT, "build/perf/rollerdem_bench"))
    ap.add_argument("--frequency", action="store_true", help="also the frequency sweep at full and quarter stiffness")
    ap.add_argument("--float-rollerdem", default="", help="rollerdem of a -DROLLERDEM_PAIR_PRECISION=float build: adds that variant")
    ap.add_argument("--only", default="", help="comma-separated label prefixes of the variants to run besides reference and default")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    scenes = ["s2d-drum", "roundtrip"] if a.scene == "all" else [] if a.scene == "none" else [a.scene]
    seeds = "scene.seed=" + ",".join(str(k + 1) for k in range(a.seeds))
    rows, md = [], []
    for sc in scenes:
        if sc == "s2d-drum":
            path = os.path.join(a.out, "s2d_drum_ci.toml")
            subprocess.run([a.bench, "--scene", "s2d-drum", "--size", "ci", "--write-scene", path, "--threads", "1",
                            "--cache", os.path.join(a.out, "cache")], check=True, stdout=subprocess.DEVNULL)
        else:
            path = os.path.join(ROOT, "apps/scenes/seed001_roundtrip_ci.toml")
        base = open(path).read()
        if sc == "roundtrip":  # the settlement under the lane, as the full scenes record it
            base += "\n[settlement]\nx = [0.8, 1.2]\ndepths = [0.0, 0.06]\nthickness = 0.03\n"
        results = []
        vs = [v + (a.rollerdem,) for v in variants(sc, base)]
        if a.float_rollerdem:
            vs.append(("pair data float", base, [], a.float_rollerdem))
        if a.only:
            keep = tuple(w.strip() for w in a.only.split(","))
            vs = vs[:2] + [v for v in vs[2:] if v[0].startswith(keep)]
        for k, (label, text, axes, bin_) in enumerate(vs):
            spath = os.path.join(a.out, "%s_v%d.toml" % (sc, k))
            open(spath, "w").write(text)
            print("%s: %s ..." % (sc, label), flush=True)
            cases = sweep(bin_, spath, axes + [seeds], os.path.join(a.out, "%s_v%d" % (sc, k)), a.jobs)
            vals = {o: [float(c[o]) for c in cases if c.get(o) not in (None, "")] for o in OBSERVABLES}
            wall = statistics.mean(float(c["wall_seconds"]) for c in cases)
            work = statistics.mean(float(c["steps"]) * float(c["particles"]) for c in cases)
            results.append((label, vals, wall, work))
        ref, dflt = results[0], results[1]
        md.append("\n### %s (%d seeds per variant)\n" % (sc, a.seeds))
        obs = [o for o in OBSERVABLES if ref[1][o]]
        # the ensemble spread of an observable: the seed-to-seed standard deviation pooled over all variants (3 seeds
        # alone give a spread uncertain by a factor of 2); the mean of n seeds then scatters by sd sqrt(1/n), and the
        # difference of two such means by sd sqrt(2/n): the error in sigma is that difference over this scatter
        pooled = {}
        for o in obs:
            var = [statistics.variance(v[1][o]) for v in results if len(v[1][o]) > 1]
            pooled[o] = math.sqrt(statistics.mean(var)) if var else float("nan")
        md.append("ensemble spread (seed-to-seed sd, pooled): " + ", ".join("%s %.3g" % (o, pooled[o]) for o in obs) + "\n")
        md.append("| variant | run time / default | particle-steps / default | worst error (sigma) | " +
                  " | ".join("%s: mean (error %%, sigma)" % o for o in obs) + " | Pareto |")
        md.append("|---" * (len(obs) + 5) + "|")
        table = []
        for label, vals, wall, work in results:
            errs, cells = [], []
            for o in obs:
                m, mr = statistics.mean(vals[o]), statistics.mean(ref[1][o])
                sd = pooled[o]
                scatter = sd * math.sqrt(1.0 / len(vals[o]) + 1.0 / len(ref[1][o]))
                sig = abs(m - mr) / scatter if scatter > 0 else float("inf") if m != mr else 0.0
                pct = 100 * abs(m - mr) / abs(mr) if mr else float("nan")
                errs.append(sig)
                cells.append("%.4g (%.1f %%, %.2f)" % (m, pct, sig))
                rows.append({"scene": sc, "variant": label, "observable": o, "mean": m, "ref_mean": mr, "ref_sd": sd, "error_pct": pct,
                             "error_sigma": sig, "time_ratio": wall / dflt[2]})
            table.append((label, wall / dflt[2], work / dflt[3], max(errs) if errs else 0.0, cells))
        for label, t, wk, e, cells in table:
            pareto = not any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for _, t2, _, e2, _ in table)
            md.append("| %s | %.2f | %.2f | %.2f | %s | %s |" % (label, t, wk, e, " | ".join(cells), "yes" if pareto else ""))
    if rows:
        with open(os.path.join(a.out, "accuracy.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
    if a.frequency:
        md += frequency_sweep(a, seeds)
    open(os.path.join(a.out, "accuracy.md"), "w").write("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
