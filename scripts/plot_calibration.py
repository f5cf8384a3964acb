#!/usr/bin/env python3
"""Curves of a `rollerdem calibrate` run (PNG), from its calibration.h5 (/series/curves, /series/tests).

    python3 scripts/plot_calibration.py OUT/calibration.h5 [--out DIR]

calibration.png: (a) deviator stress sigma_1 - sigma_3 (kPa) and (b) volumetric strain (%, compression positive)
against axial strain (%), one colour per confining pressure: each specimen thin, their mean (row by row, the rows
lie at the same axial strains) thick, as seed 004's Fig. 3 averages its three specimens.
Needs Debian's python3-h5py and python3-matplotlib. Prints the file it wrote.
"""
import argparse
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("h5")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    out = a.out or os.path.dirname(os.path.abspath(a.h5))
    with h5py.File(a.h5, "r") as f:
        c = {k: f["/series/curves/" + k][:] for k in f["/series/curves"].keys()}
        test = f.attrs.get("calibration_test", "")
    if isinstance(test, bytes):
        test = test.decode()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for i, p in enumerate(sorted(set(c["pressure"]))):
        colour = "C%d" % i
        curves = []
        for s in sorted(set(c["specimen"][c["pressure"] == p])):
            m = (c["pressure"] == p) & (c["specimen"] == s)
            ea, q, ev = 100 * c["axial_strain"][m], 1e-3 * c["deviator"][m], 100 * c["volumetric_strain"][m]
            ax1.plot(ea, q, color=colour, lw=0.6, alpha=0.5)
            ax2.plot(ea, ev, color=colour, lw=0.6, alpha=0.5)
            curves.append((ea, q, ev))
        n = min(len(x[0]) for x in curves)
        mean = [np.mean([x[j][:n] for x in curves], axis=0) for j in range(3)]
        label = "%g kPa (%s)" % (1e-3 * p, "mean of %d" % len(curves) if len(curves) > 1 else "1 specimen")
        ax1.plot(mean[0], mean[1], color=colour, lw=2, label=label)
        ax2.plot(mean[0], mean[2], color=colour, lw=2, label=label)
    ax1.set_xlabel("axial strain (%)")
    ax1.set_ylabel("deviator stress $\\sigma_1 - \\sigma_3$ (kPa)")
    ax1.set_title("(a) stress-strain, rollerdem %s test" % test)
    ax2.set_xlabel("axial strain (%)")
    ax2.set_ylabel("volumetric strain (%, compression positive)")
    ax2.set_title("(b) volumetric strain")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(out, "calibration.png")
    fig.savefig(path, dpi=120)
    print(path)


if __name__ == "__main__":
    main()
