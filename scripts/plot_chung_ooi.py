#!/usr/bin/env python3
"""Plots of `rollerdem verify chung-ooi`'s chung_ooi.csv, one PNG per test as Chung & Ooi (2011) describe them:
tests 1-2 the maximum overlap, force and contact time against Hertz's (linear law: its own solution); test 3 the
restitution obtained against the one set, per dashpot mode; tests 4-8 the rebound quantities against the swept input,
the engine's points over the rigid-body curve (exact while the contact slides throughout; below the transition,
marked, the rigid body rolls off and the compliant contact has no closed form). Prints the PNGs written.

usage: plot_chung_ooi.py chung_ooi.csv [--out DIR]"""
import argparse
import csv
import math
import os
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("test", "dim"):
            r[k] = int(r[k])
        for k in ("x", "measured", "reference", "tolerance"):
            r[k] = float(r[k])
    return rows


def label(r):
    return f"{r['law'].replace('_', '-')} {r['dim']}D"


def normal_tests(rows, test, out):
    sel = [r for r in rows if r["test"] == test]
    quantities = ["max overlap (m)", "max force (N)", "contact time (s)"]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, q in zip(axes, quantities):
        rs = [r for r in sel if r["quantity"] == q]
        names = [f"{r['setting']}\n{label(r)}" for r in rs]
        xs = range(len(rs))
        ax.bar(xs, [r["measured"] for r in rs], color="tab:blue", label="rollerdem")
        ax.plot(xs, [r["reference"] for r in rs], "k_", markersize=22, mew=2, label="analytic")
        ax.set_xticks(list(xs))
        ax.set_xticklabels(names, rotation=60, fontsize=7)
        ax.set_ylabel(q)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    axes[0].legend()
    what = "two identical spheres" if test == 1 else "a sphere on a rigid plane"
    fig.suptitle(f"Chung & Ooi test {test}: elastic normal impact of {what}")
    fig.tight_layout()
    return save(fig, out, f"chung_ooi_test{test}.png")


def restitution(rows, out):
    sel = [r for r in rows if r["test"] == 3 and r["quantity"] == "restitution"]
    groups = defaultdict(list)
    for r in sel:
        groups[(r["law"], r["setting"].split(", ")[-1])].append(r)
    fig, ax = plt.subplots(figsize=(6, 5))
    for (law, mode), rs in sorted(groups.items()):
        rs.sort(key=lambda r: r["x"])
        ax.plot([r["x"] for r in rs], [r["measured"] for r in rs], "o-" if law == "linear" else "s--", ms=4, label=f"{law.replace('_', '-')}, {mode}")
    ax.plot([0, 1], [0, 1], "k:", label="e obtained = e set")
    ax.set_xlabel("restitution set (beta = -ln e / sqrt(pi^2 + ln^2 e))")
    ax.set_ylabel("restitution obtained")
    ax.set_title("Chung & Ooi test 3: normal impact on a plane, 3.9 m/s")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return save(fig, out, "chung_ooi_test3.png")


def family(rows, test, out):
    sel = [r for r in rows if r["test"] == test]
    quantities = [q for q in dict.fromkeys(r["quantity"] for r in sel) if not q.startswith("transition")]
    transitions = [r for r in sel if r["quantity"].startswith("transition")]
    fig, axes = plt.subplots(1, len(quantities), figsize=(4.3 * len(quantities), 4))
    for ax, q in zip(axes, quantities):
        by_law = defaultdict(list)
        for r in sel:
            if r["quantity"] == q:
                by_law[label(r)].append(r)
        drawn = set()
        for i, (name, rs) in enumerate(sorted(by_law.items())):
            rs.sort(key=lambda r: r["x"])
            ax.plot([r["x"] for r in rs], [r["measured"] for r in rs], "osd"[i % 3], ms=5, mfc="none", label=f"rollerdem, {name}")
            dim = rs[0]["dim"]
            if dim not in drawn:  # the rigid body's curve depends on the inertia only: one per sphere / disc
                drawn.add(dim)
                ax.plot([r["x"] for r in rs], [r["reference"] for r in rs], "k-" if dim == 3 else "k--", lw=1,
                        label="rigid body, " + ("sphere" if dim == 3 else "disc"))
        for t in transitions:
            ax.axvline(t["x"], color="grey", ls=":", lw=1)
        ax.set_xlabel(sel[0]["x_name"])
        ax.set_ylabel(q)
    axes[0].legend(fontsize=7)
    setting = sel[0]["setting"]
    fig.suptitle(f"Chung & Ooi test {test}: {setting} (dotted: the transition to sliding throughout, measured)")
    fig.tight_layout()
    return save(fig, out, f"chung_ooi_test{test}.png")


def save(fig, out, name):
    path = os.path.join(out, name)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    out = a.out or os.path.dirname(os.path.abspath(a.csv))
    os.makedirs(out, exist_ok=True)
    rows = load(a.csv)
    tests = sorted({r["test"] for r in rows})
    written = []
    for t in tests:
        if t in (1, 2):
            written.append(normal_tests(rows, t, out))
        elif t == 3:
            written.append(restitution(rows, out))
        else:
            written.append(family(rows, t, out))
    for p in written:
        print(p)
    if any(math.isnan(r["measured"]) for r in rows):
        raise SystemExit("a measured value is NaN")


if __name__ == "__main__":
    main()
