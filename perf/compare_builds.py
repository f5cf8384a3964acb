#!/usr/bin/env python3
"""Speed of two builds, alternating in one run: median ratio new/old of particle-steps/s with the spread.

    python3 perf/compare_builds.py OLD_BENCH NEW_BENCH [--reps 3] [--scene s2d-gravity,s3d] [--size ci]
                                   [--threads 1,2] [--steps 10000] [--out DIR]

OLD_BENCH and NEW_BENCH are rollerdem_bench binaries (copies survive rebuilds). Each repeat runs old then new
(then new then old in the next repeat, so neither always goes first), every scene and thread count, one child
process per case as the harness does. Prints, per (scene, threads), the median of the per-repeat ratios and their
range: the figure an architecture change must keep at >= 0.98 (issue 12).
"""
import argparse
import csv
import os
import statistics
import subprocess
import sys


def run(bench, args, tsv, cache):
    cmd = [bench, "--scene", args.scene, "--size", args.size, "--threads", args.threads, "--steps", str(args.steps),
           "--tsv", tsv, "--cache", cache]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def rates(tsv):
    out = {}
    with open(tsv) as f:
        for row in csv.DictReader(f, delimiter="\t"):
            out.setdefault((row["scene"], int(row["threads"])), []).append(float(row["psteps_per_s"]))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--scene", default="s2d-gravity,s3d")
    ap.add_argument("--size", default="ci")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--out", default="out/compare-builds")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    tsv = {k: os.path.join(args.out, k + ".tsv") for k in ("old", "new")}
    for f in tsv.values():
        if os.path.exists(f):
            os.remove(f)
    # a warm-up run of each prepares (deposits) its bed outside the timed repeats
    for k, b in (("old", args.old), ("new", args.new)):
        run(b, argparse.Namespace(**{**vars(args), "steps": 10}), os.path.join(args.out, k + "-warmup.tsv"), os.path.join(args.out, "cache-" + k))
    for r in range(args.reps):
        order = ("old", "new") if r % 2 == 0 else ("new", "old")
        for k in order:
            run(args.old if k == "old" else args.new, args, tsv[k], os.path.join(args.out, "cache-" + k))
            print(f"repeat {r + 1}/{args.reps}: {k} done", file=sys.stderr)
    old, new = rates(tsv["old"]), rates(tsv["new"])
    print(f"{'scene':<14} {'threads':>7} {'old psteps/s':>13} {'new psteps/s':>13} {'median new/old':>15} {'range':>15}")
    worst = None
    for key in sorted(old):
        ratios = [n / o for o, n in zip(old[key], new[key])]
        med = statistics.median(ratios)
        worst = med if worst is None else min(worst, med)
        print(f"{key[0]:<14} {key[1]:>7} {statistics.median(old[key]):>13.4g} {statistics.median(new[key]):>13.4g} {med:>15.3f} "
              f"{min(ratios):>7.3f}-{max(ratios):.3f}")
    print(f"lowest median ratio: {worst:.3f}")


if __name__ == "__main__":
    main()
