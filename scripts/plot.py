#!/usr/bin/env python3
"""Plots of a rollerdem run (PNG), from its HDF5 file (layout: core/io/README.md).

    python3 scripts/plot.py RUN.h5 [--out DIR]      (also: rollerdem plot RUN.h5)
    python3 scripts/plot.py --sweep SUMMARY.csv [--out DIR]

Draws what the file holds, each figure only when its series exist:
  porosity.png    porosity vs time of every [layers] band and every [[measure]] row (mean of its regions),
                  with the roller's position on a second axis
  settlement.png  [settlement] layers' settlement vs pass, and the relative settlement ratio
                  eta_i = (u_final - u_i) / u_final of the surface layer (seed 000 eq. 10)
  machine.png     drum (and frame) height and the drum-soil contact force vs time
  snapshot.png    the last snapshot coloured by displacement since the prepared bed, with the force chains of
                  its contacts (line width by normal force); 3D: a slab across the lane, seen along y
  psd.png         % passing by mass against sieve size (log axis) of every gradation block: the table's
                  (over the kept sizes) and the generated grains'
  cracks.png      (bonds) the polygons at the end in grey and every broken bond as a short line along the edge it
                  held (red: tension, blue: shear), seed 000 Fig. 15's form
  fragments_psd.png  (bonds) % passing by mass against size (log axis) of the grains as meshed and of the fragments
                  at the end, sized by the smallest width (solid) and the equal-area diameter (dashed), with B_g
                  (seed 000 Figs. 16 and 20); one triangle is the smallest fragment
  sweep.png       (--sweep) final porosity per layer (or per value of a second axis) vs the first axis (seed 001
                  Fig. 11), with CMV and k_s beside it when the cases have a vibrating drum's readings
Needs Debian's python3-h5py and python3-matplotlib. Prints the files it wrote.
"""
import argparse
import csv
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402


def series(f, name):
    """Dict column -> array of /series/<name>, or None."""
    path = "/series/" + name
    if path not in f:
        return None
    g = f[path]
    return {k: g[k][:] for k in g.keys()}


def roller_axis(ax, machine):
    if machine is None or "x" not in machine:
        return
    ax2 = ax.twinx()
    ax2.plot(machine["time"], machine["x"], color="0.6", lw=0.8, ls="--")
    ax2.set_ylabel("roller position x (m)", color="0.4")


def plot_porosity(f, out):
    layers, regions, machine = series(f, "layers"), series(f, "regions"), series(f, "machine")
    if layers is None and regions is None:
        return None
    fig, ax = plt.subplots(figsize=(8, 4.5))
    if layers is not None:
        for k in sorted(c for c in layers if c.startswith("band") and c.endswith("_porosity")):
            ax.plot(layers["time"], layers[k], label="layer " + k.split("_")[0][4:] + " (0 = bottom)")
    if regions is not None:
        rows = {}
        for c in regions:
            if c.endswith("_porosity") and not c.endswith("_porosity_3d"):
                rows.setdefault(c.rsplit("_", 2)[0], []).append(regions[c])
        for name, cols in rows.items():
            ax.plot(regions["time"], np.mean(cols, axis=0), ls=":", label=f"{name} (mean of {len(cols)})")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("porosity")
    ax.legend(fontsize=8, loc="best")
    roller_axis(ax, machine)
    ax.set_title("porosity per layer and measurement row")
    return save(fig, out, "porosity.png")


def plot_settlement(f, out):
    s = series(f, "settlement")
    if s is None or len(s["passes"]) < 2:
        return None
    depths = [c for c in s if c.startswith("settlement_")]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for c in depths:
        a.plot(s["passes"], 1e3 * s[c], marker="o", label=c[len("settlement_"):] + " depth")
    a.set_xlabel("passes")
    a.set_ylabel("settlement (mm)")
    a.legend(fontsize=8)
    rsr = series(f, "relative_settlement")  # written by the run at its end (seed 000 eq. 10)
    if rsr is not None:
        b.plot(rsr["passes"], rsr["rsr_" + depths[0][len("settlement_"):]], marker="o")
    b.set_xlabel("passes")
    b.set_ylabel("relative settlement ratio (u_final - u_i) / u_final")
    b.set_title("surface layer (seed 000 eq. 10)")
    return save(fig, out, "settlement.png")


def plot_machine(f, out):
    m = series(f, "machine")
    if m is None:
        return None
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a.plot(m["time"], m["z"], label="drum / module centre")
    if "z_frame" in m and np.any(m["z_frame"] != 0):
        a.plot(m["time"], m["z_frame"], label="frame")
    a.set_ylabel("height (m)")
    a.legend(fontsize=8)
    b.plot(m["time"], 1e-3 * m["contact_force_z"], lw=0.6)
    b.set_xlabel("time (s)")
    b.set_ylabel("contact force, vertical (kN)")
    return save(fig, out, "machine.png")


def plot_snapshot(f, out):
    snaps = f.get("/snapshots")
    if snaps is None or int(snaps.attrs["count"]) == 0:
        return None
    k = int(snaps.attrs["count"]) - 1
    g = snaps[f"{k:06d}"]
    x, r = g["position"][:], g["radius"][:]
    dim = x.shape[1]
    u = g["displacement"][:] if "displacement" in g else np.zeros_like(x)
    umag = np.linalg.norm(u, axis=1)
    keep = np.ones(len(r), bool)
    lines, fn = None, None
    if dim == 3:  # a slab across the middle of the lane, 2 largest radii thick, seen along y
        ymid = 0.5 * (x[:, 1].min() + x[:, 1].max())
        keep = np.abs(x[:, 1] - ymid) < 2 * r.max()
    cg = f.get(f"/contacts/{k:06d}")
    if cg is not None and int(cg.attrs["n_contacts"]) > 0:
        ends = cg["endpoints"][:].reshape(-1, 2, dim)
        fn = cg["normal_force"][:]
        if dim == 3:
            ends_keep = np.all(np.abs(ends[:, :, 1] - ymid) < 2 * r.max(), axis=1)
            ends, fn = ends[ends_keep], fn[ends_keep]
        lines = ends[:, :, [0, dim - 1]]
    fig, ax = plt.subplots(figsize=(10, 5))
    pc = PatchCollection([Circle((a, b), rr) for a, b, rr in zip(x[keep, 0], x[keep, dim - 1], r[keep])], cmap="viridis")
    pc.set_array(1e3 * umag[keep])
    pc.set_edgecolor("none")
    ax.add_collection(pc)
    fig.colorbar(pc, ax=ax, shrink=0.7, label="displacement since the prepared bed (mm)")
    if lines is not None and len(fn) > 0:
        w = np.clip(fn, 0, None)
        w = 2.5 * np.clip(w / max(np.percentile(w, 98), 1e-300), 0, 1)  # the 2 % strongest at full width
        ax.add_collection(LineCollection(lines, linewidths=w, colors="crimson", alpha=0.8))
    ax.set_xlim(x[keep, 0].min() - r.max(), x[keep, 0].max() + r.max())
    ax.set_ylim(x[keep, dim - 1].min() - r.max(), x[keep, dim - 1].max() + r.max())
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)" if dim == 3 else "y (m)")
    ax.set_title(f"t = {g.attrs['time']:.3f} s" + (", slab across the lane" if dim == 3 else "") + ", force chains in red")
    return save(fig, out, "snapshot.png")


def plot_sweep(path, out):
    """summary.csv of `rollerdem sweep`: columns case, status, the axes, then the results (from `result` on).

    Final porosity against the first axis: per [layers] band, or with a second axis of several values (a preset's
    grid, e.g. seed 003's frequency x rubber fraction) the bands' mean per value of it; beside it, when the cases
    have a vibrating drum's readings, CMV and k_s against the first axis, so that a frequency sweep shows how they
    track porosity."""
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        header = reader.fieldnames or []
    if not rows or len(header) < 3:
        return None
    axes = header[2:header.index("result")] if "result" in header else header[2:3]
    param = axes[0]
    cols = [c for c in header if c.startswith("final_band") and c.endswith("_porosity")]
    ok = [r for r in rows if r["status"] == "complete"]
    if not ok or not cols:
        return None

    def number(v):
        try:
            return float(v)
        except (TypeError, ValueError):
            return float("nan")

    xs = np.array([number(r[param]) for r in ok])
    if np.isnan(xs).any():
        xs = np.arange(len(ok), dtype=float)
    group = next((a for a in axes[1:] if len({r[a] for r in ok}) > 1), None)
    groups = sorted({r[group] for r in ok}, key=number) if group else [None]
    readings = "cmv" in header and any(r.get("cmv") for r in ok)
    fig, axs = plt.subplots(1, 3 if readings else 1, figsize=(15 if readings else 7, 4.5), squeeze=False)
    ax = axs[0][0]
    for g in groups:
        sel = [k for k, r in enumerate(ok) if g is None or r[group] == g]
        order = sorted(sel, key=lambda k: xs[k])
        if g is None:
            for c in cols:
                ax.plot(xs[order], [number(ok[k][c]) for k in order], marker="o",
                        label="layer " + c[len("final_band"):-len("_porosity")] + " (0 = bottom)")
        else:
            ax.plot(xs[order], [np.mean([number(ok[k][c]) for c in cols]) for k in order], marker="o", label=f"{group} = {g}")
        if readings:
            lab = f"{group} = {g}" if g is not None else None
            axs[0][1].plot(xs[order], [number(ok[k]["cmv"]) for k in order], marker="o", label=lab)
            axs[0][2].plot(xs[order], [1e-6 * number(ok[k]["k_s"]) for k in order], marker="o", label=lab)
    ax.set_xlabel(param)
    ax.set_ylabel("final porosity" + (" (mean of the layers)" if group else ""))
    ax.legend(fontsize=8)
    ax.set_title("final porosity" + (" per layer (seed 001 Fig. 11)" if not group else f" per {group}"))
    if readings:
        axs[0][1].set_xlabel(param)
        axs[0][1].set_ylabel("CMV = 300 A_2f / A_f (last pass)")
        axs[0][1].set_title("compaction meter value")
        axs[0][2].set_xlabel(param)
        axs[0][2].set_ylabel("k_s (MN/m; 2D: per m of width)")
        axs[0][2].set_title("roller-measured stiffness (last pass)")
        if group:
            axs[0][1].legend(fontsize=8)
    fig.tight_layout()
    return save(fig, out, "sweep.png")


def plot_psd(f, out):
    s = series(f, "psd")
    if s is None or len(s["size"]) == 0:
        return None
    fig, ax = plt.subplots(figsize=(6, 4))
    for b in np.unique(s["block"]):
        m = s["block"] == b
        size = s["size"][m] * 1e3
        ax.semilogx(size, s["target"][m], "k-o", ms=4, label=f"block {int(b)}: table (kept sizes)")
        ax.semilogx(size, s["generated"][m], "r--s", ms=4, label=f"block {int(b)}: rollerdem")
    ax.set_xlabel("sieve size (grain diameter), mm")
    ax.set_ylabel("passing by mass, %")
    ax.set_ylim(0, 100)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("particle size distribution")
    return save(fig, out, "psd.png")


def plot_cracks(f, out):
    c = series(f, "cracks")
    if c is None or "/polygons" not in f:
        return None
    groups = sorted(f["/polygons"].keys())
    if not groups:
        return None
    g = f["/polygons/" + groups[-1]]
    verts, cells = g["vertices"][:], g["cells"][:]
    fig, ax = plt.subplots(figsize=(9, 5))
    polys, k = [], 0
    while k < len(cells):  # XDMF Mixed: 3, vertex count, indices
        nv = int(cells[k + 1])
        polys.append(verts[cells[k + 2:k + 2 + nv]])
        k += 2 + nv
    from matplotlib.collections import PolyCollection
    ax.add_collection(PolyCollection(polys, facecolor="0.85", edgecolor="0.6", linewidth=0.2))
    if len(c["time"]) > 0:
        tx, ty = -c["normal_y"] * c["half_width"], c["normal_x"] * c["half_width"]
        segs = np.stack([np.stack([c["x"] - tx, c["y"] - ty], axis=1), np.stack([c["x"] + tx, c["y"] + ty], axis=1)], axis=1)
        colours = np.where(c["mode"] == 0, "red", "blue")
        ax.add_collection(LineCollection(segs, colors=colours, linewidths=1.2))
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    nt, ns = int(np.sum(c["mode"] == 0)), int(np.sum(c["mode"] == 1))
    ax.set_title(f"cracks: {nt} in tension (red), {ns} in shear (blue), at t = {g.attrs['time']:.3g} s")
    return save(fig, out, "cracks.png")


def plot_fragments(f, out):
    s = series(f, "fragments")
    if s is None or len(s["stage"]) == 0:
        return None
    attrs = f["/series/fragments"].attrs
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for stage, colour, name in ((0, "k", "grains as meshed"), (1, "r", "fragments at the end")):
        m = s["stage"] == stage
        for key, ls, what in (("feret_min", "-", "smallest width"), ("d_area", "--", "equal-area diameter")):
            order = np.argsort(s[key][m])
            size, mass = s[key][m][order] * 1e3, s["mass"][m][order]
            ax.semilogx(size, 100.0 * np.cumsum(mass) / np.sum(mass), colour + ls, lw=1.2, label=f"{name}, {what}")
    ax.set_xlabel("fragment size, mm")
    ax.set_ylabel("passing by mass, %")
    ax.set_ylim(0, 100)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    bg, bga = float(attrs.get("breakage_ratio", -1)), float(attrs.get("breakage_ratio_area", -1))
    ax.set_title(f"PSD before and after: B_g = {bg:.2f} % (smallest width), {bga:.2f} % (equal area)", fontsize=9)
    return save(fig, out, "fragments_psd.png")


def plot_plan(csv_path, out):
    """The planner's settings (rollerdem plan): run time against error, |difference| + 2 SE, with the tolerance and
    the Pareto front of the accepted settings."""
    rows = list(csv.DictReader(open(csv_path)))
    if not rows:
        return None
    fig, ax = plt.subplots(figsize=(7, 4.5))
    colour = {"reference": "k", "accepted": "tab:green", "rejected": "tab:red", "undecided": "tab:orange"}
    for r in rows:
        t, b, se = float(r["time_vs_default"]), float(r["bound"]), float(r["std_error"])
        ax.errorbar([t], [abs(float(r["difference"]))], yerr=[[min(2 * se, abs(float(r["difference"])))], [2 * se]], fmt="o",
                    color=colour.get(r["verdict"], "gray"), capsize=3)
        ax.annotate(r["setting"], (t, abs(float(r["difference"]))), textcoords="offset points", xytext=(5, 4), fontsize=7)
    ok = sorted((float(r["time_vs_default"]), float(r["bound"])) for r in rows if r["verdict"] in ("accepted", "reference"))
    front, best = [], float("inf")
    for t, b in ok:
        if b < best:
            front.append((t, b))
            best = b
    if front:
        ax.step([f[0] for f in front], [f[1] for f in front], where="post", color="tab:green", alpha=0.5, label="Pareto front (accepted, |diff| + 2 SE)")
    ax.axhline(float(rows[0]["tolerance"]), color="tab:blue", ls="--", label="tolerance T")
    ax.set_xlabel("run time / default's")
    ax.set_ylabel("|mean - reference mean| (error bars: 2 SE), quantity's units")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("error budget: settings against the reference ensemble")
    return save(fig, out, "plan.png")


def save(fig, out, name):
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, name)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("h5", nargs="?", help="run output (.h5)")
    p.add_argument("--sweep", help="sweep summary table (.csv)")
    p.add_argument("--plan", help="planner table (plan.csv of rollerdem plan)")
    p.add_argument("--out", help="folder for the PNGs (default: beside the input)")
    a = p.parse_args(argv)
    if not a.h5 and not a.sweep and not a.plan:
        p.error("give RUN.h5, --sweep SUMMARY.csv or --plan PLAN.csv")
    written = []
    if a.plan:
        written.append(plot_plan(a.plan, a.out or os.path.dirname(os.path.abspath(a.plan))))
    if a.sweep:
        written.append(plot_sweep(a.sweep, a.out or os.path.dirname(os.path.abspath(a.sweep))))
    if a.h5:
        out = a.out or os.path.dirname(os.path.abspath(a.h5))
        with h5py.File(a.h5, "r") as f:
            for fn in (plot_porosity, plot_settlement, plot_machine, plot_snapshot, plot_psd, plot_cracks, plot_fragments):
                written.append(fn(f, out))
    for w in written:
        if w:
            print(w)
    return 0


if __name__ == "__main__":
    sys.exit(main())
