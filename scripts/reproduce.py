#!/usr/bin/env python3
"""The report of `rollerdem reproduce seedNNN` (apps/reproduce.hpp): reads the reproduction folder's reproduce.json
and its studies' sweep folders, draws the paper's figures (PNG), writes REPORT.md (rollerdem's numbers beside the
paper's, with the spread over beds) and trends.csv (each trend the CI variant must show, and whether it does).

Exit status: 0 when every trend holds, 3 when one does not (a CI variant's failure), 1 on missing data.
The per-seed analyses are in reproduce_seeds.py; this file holds what they share.

Usage: reproduce.py OUT/seedNNN[-ci]
"""
import csv
import glob
import json
import math
import os
import re
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import h5py  # noqa: E402


def number(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


class Case:
    """One case of a study: its axis values, its summary row and its output folder."""

    def __init__(self, row, axes, folder):
        self.row = row
        self.axes = axes
        self.dir = os.path.join(folder, "cases", row["hash"])
        # a case stopped at --max-hours counts with what it ran (its passes so far); the report says so. One whose
        # specimen's preparation stopped there has no results yet (no steps in its row).
        self.stopped = row["status"] == "stopped"
        self.unprepared = self.stopped and math.isnan(number(row.get("steps")))
        self.complete = row["status"] == "complete" or (self.stopped and not self.unprepared)

    def __getitem__(self, key):
        return number(self.row.get(key))

    def value(self, key):
        return self.row.get(key, "")

    def series(self, name):
        """A series of the case's HDF5 output as {column: array}; a resumed run's files (<stem>.resumed-N.h5)
        continue the original's: rows before each file's first time come from the files before it."""
        def order(p):  # the original first, then resumed-1, resumed-2, ..., resumed-10 by number, not by text
            m = re.search(r"\.resumed-(\d+)\.h5$", p)
            return (1, int(m.group(1)), p) if m else (0, 0, p)
        files = sorted(glob.glob(os.path.join(self.dir, "*.h5")), key=order)
        merged = None
        for path in files:
            with h5py.File(path, "r") as f:
                g = f.get("series/" + name)
                if g is None:
                    continue
                part = {k: np.asarray(g[k][()]) for k in g.keys()}
            if merged is None:
                merged = part
                continue
            key = "time" if "time" in part else ("pass" if "pass" in part else None)
            if key is None or len(part[key]) == 0:
                continue
            keep = merged[key] < part[key][0]
            merged = {k: np.concatenate([merged[k][keep], part[k]]) for k in part if k in merged}
        return merged or {}


class Study:
    def __init__(self, root, entry):
        self.name = entry["name"]
        self.about = entry["about"]
        self.scene = entry["scene"]
        self.exit = entry["exit"]
        self.wall = entry["wall_seconds"]
        self.beds = entry.get("beds", "")
        self.folder = os.path.join(root, entry["dir"])
        self.cases = []
        path = os.path.join(self.folder, "summary.csv")
        if os.path.exists(path):
            with open(path) as f:
                rows = list(csv.DictReader(f))
            axes = [k for k in (rows[0].keys() if rows else []) if "." in k]
            self.cases = [Case(r, axes, self.folder) for r in rows]

    def groups(self, *keys):
        """Complete cases grouped by the values of `keys` (the beds, scene.seed, pooled): [(values, [cases])]
        in the order of the sweep."""
        out = {}
        for c in self.cases:
            if not c.complete:
                continue
            out.setdefault(tuple(c.value(k) for k in keys), []).append(c)
        return list(out.items())


def mean_sd(values):
    v = [x for x in values if not math.isnan(x)]
    if not v:
        return math.nan, math.nan, 0
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else math.nan
    return m, sd, len(v)


def fmt_ms(values, scale=1.0, digits=3):
    m, sd, n = mean_sd([scale * x for x in values])
    if n == 0:
        return "n/a"
    if n == 1:
        return f"{m:.{digits}g} (one realization)"
    return f"{m:.{digits}g} ± {sd:.2g} ({n} beds)"


def header_comment(scene):
    """The scene file's leading comment: what it simplifies, in its own words."""
    lines = []
    try:
        with open(scene) as f:
            for line in f:
                if not line.startswith("#"):
                    break
                lines.append(line[1:].strip())
    except OSError:
        pass
    return " ".join(lines)


def harmonic(t, y, f):
    """Least-squares fit y = a + b t + A cos(2 pi f t) + B sin(2 pi f t): (amplitude, phase) with
    y ~ amplitude cos(2 pi f t - phase)."""
    w = 2 * math.pi * f
    M = np.column_stack([np.ones_like(t), t - t.mean(), np.cos(w * t), np.sin(w * t)])
    c, *_ = np.linalg.lstsq(M, y, rcond=None)
    return math.hypot(c[2], c[3]), math.atan2(c[3], c[2])


class Report:
    def __init__(self, root):
        self.root = root
        with open(os.path.join(root, "reproduce.json")) as f:
            self.meta = json.load(f)
        self.ci = self.meta["mode"] == "ci"
        self.studies = {e["name"]: Study(root, e) for e in self.meta["studies"]}
        self.lines = []
        self.trends = []
        self.figures = []
        self.simplifications = []

    def study(self, name):
        return self.studies.get(name)

    def text(self, s=""):
        self.lines.append(s)

    def table(self, header, rows):
        self.lines.append("| " + " | ".join(header) + " |")
        self.lines.append("|" + "---|" * len(header))
        for r in rows:
            self.lines.append("| " + " | ".join(str(x) for x in r) + " |")
        self.lines.append("")

    def trend(self, name, holds, detail):
        self.trends.append((name, bool(holds), detail))

    def figure(self, fig, name, caption):
        path = os.path.join(self.root, name)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        self.figures.append(name)
        self.lines.append(f"![{caption}]({name})")
        self.lines.append("")
        self.lines.append(f"*{caption}*")
        self.lines.append("")

    def simplify(self, s):
        self.simplifications.append(s)

    def write(self, title):
        out = [f"# {title}", ""]
        m = self.meta
        out.append(f"rollerdem {m['version']}; {'CI variant (trends; the paper numbers need the full cases)' if self.ci else 'full cases'}; "
                   "the beds per setting in the table (scene.seed from the scene's own on).")
        out.append("")
        out.append("| study | scene | what | beds | cases complete | wall time (s) |")
        out.append("|---|---|---|---|---|---|")
        for s in self.studies.values():
            done = sum(c.complete and not c.stopped for c in s.cases)
            stopped = sum(c.stopped and not c.unprepared for c in s.cases)
            waiting = sum(c.unprepared for c in s.cases)
            state = f"{done} of {len(s.cases)}" + (f" ({stopped} stopped at --max-hours: rerun to resume)" if stopped else "")
            if waiting:
                state += (f" ({waiting} not run: their specimen's preparation stopped at --max-hours after a stage; rerun to go on "
                          "from it)")
            out.append(f"| {s.name} | {os.path.basename(s.scene)} | {s.about} | {s.beds} | {state} | {s.wall:.0f} |")
        out.append("")
        if self.trends:
            out.append("## Trends")
            out.append("")
            out.append("| trend | holds | measured |")
            out.append("|---|---|---|")
            for name, holds, detail in self.trends:
                out.append(f"| {name} | {'yes' if holds else '**no**'} | {detail} |")
            out.append("")
        out += self.lines
        out.append("## Simplifications")
        out.append("")
        for s in self.simplifications:
            out.append(f"- {s}")
        for s in self.studies.values():
            h = header_comment(s.scene)
            if h:
                out.append(f"- {os.path.basename(s.scene)} (its header): {h}")
        out.append("")
        text = "\n".join(out)
        with open(os.path.join(self.root, "REPORT.md"), "w") as f:
            f.write(text)
        with open(os.path.join(self.root, "trends.csv"), "w") as f:
            w = csv.writer(f)
            w.writerow(["trend", "holds", "measured"])
            for name, holds, detail in self.trends:
                w.writerow([name, int(holds), detail])
        print(text)
        print(f"\nreport: {os.path.join(self.root, 'REPORT.md')}; figures: {', '.join(self.figures) or 'none'}")


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 1
    import reproduce_seeds

    r = Report(sys.argv[1])
    seed = r.meta["seed"]
    analyse = getattr(reproduce_seeds, seed, None)
    if analyse is None:
        print(f"reproduce.py: no analysis for {seed}", file=sys.stderr)
        return 1
    title = analyse(r)
    r.write(title)
    if any(not s.cases or not all(c.complete and not c.stopped for c in s.cases) for s in r.studies.values()):
        print("reproduce.py: some cases did not complete: the report covers what they ran", file=sys.stderr)
    return 0 if all(h for _, h, _ in r.trends) else 3


if __name__ == "__main__":
    sys.dont_write_bytecode = True  # no __pycache__ in the source tree
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    sys.exit(main())
