# What ParaView really shows of a run (issue 18 item 3), with pvpython: runs a small 2D scene with a drum
# (tests/scenes/restart.toml), draws its last snapshot with scripts/paraview_view.py from a fixed orthographic
# camera and checks the picture against the data:
# - particles only, black on white, a window inside the bed: the share of dark pixels is the bed's solid
#   fraction in that window (the discs' exact coverage, sampled 4 x 4 per pixel) within 0.05;
# - walls only, a window 1.1 drum radii high about the drum: the centroid of the dark pixels (the filled drum) lies within 2 % of
#   the image width of the drum's recorded position (/series/machine x, z at the snapshot's time).
# tests/test_restart.cpp runs it where pvpython (and a display or xvfb-run) is installed:
#   xvfb-run -a pvpython tests/paraview/check_view.py build/apps/rollerdem tests/scenes/restart.toml OUT_DIR
# or on a run made already, such as the main job's: ... check_view.py build/apps/rollerdem out/seed001/seed001.xdmf OUT_DIR
import glob
import os
import subprocess
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
import paraview_view as view  # noqa: E402


def read_png(path):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader

    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    a = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)
    return a[::-1]  # rows from the top


def window(shown, size, box):
    """Pixel rows and columns (from the top left) of the world rectangle box in a picture that shows `shown`."""
    w, h = size
    c0 = int(round((box[0] - shown[0]) / (shown[1] - shown[0]) * w))
    c1 = int(round((box[1] - shown[0]) / (shown[1] - shown[0]) * w))
    r0 = int(round((shown[3] - box[3]) / (shown[3] - shown[2]) * h))
    r1 = int(round((shown[3] - box[2]) / (shown[3] - shown[2]) * h))
    return r0, r1, c0, c1


def disc_coverage(x, r, box, cols, rows, sub=4):
    """Share of the box covered by the discs, sampled at sub x sub points per pixel of a cols x rows window."""
    nx, ny = cols * sub, rows * sub
    xs = box[0] + (np.arange(nx) + 0.5) * (box[1] - box[0]) / nx
    ys = box[2] + (np.arange(ny) + 0.5) * (box[3] - box[2]) / ny
    covered = np.zeros((ny, nx), dtype=bool)
    for (cx, cy), rr in zip(x, r):
        i0, i1 = np.searchsorted(xs, cx - rr), np.searchsorted(xs, cx + rr)
        j0, j1 = np.searchsorted(ys, cy - rr), np.searchsorted(ys, cy + rr)
        if i0 >= i1 or j0 >= j1:
            continue
        gx, gy = np.meshgrid(xs[i0:i1] - cx, ys[j0:j1] - cy)
        covered[j0:j1, i0:i1] |= gx * gx + gy * gy <= rr * rr
    return covered.mean()


def main(exe, scene, out_dir):
    if scene.endswith(".xdmf"):  # a run made already (the main job: bash scripts/run.sh writes out/seed001/seed001.xdmf)
        xdmf = scene
        h5_path = xdmf[:-5] + ".h5"
        os.makedirs(out_dir, exist_ok=True)
    else:
        subprocess.run([exe, "run", scene, "--out", out_dir, "--quiet", "--threads", "1"], check=True)
        h5_path = sorted(glob.glob(os.path.join(out_dir, "*.h5")))[0]
        xdmf = h5_path[:-3] + ".xdmf"
    failures = []
    with h5py.File(h5_path, "r") as f:
        snaps = f["snapshots"]
        last = snaps[sorted(snaps.keys())[-1]]
        t = float(last.attrs["time"])
        x, r = last["position"][:], last["radius"][:]
        m = f["series/machine"]
        k = int(np.argmin(np.abs(m["time"][:] - t)))
        drum_x, drum_z = float(m["x"][k]), float(m["z"][k])
        # the drum's size from its drawn outline (the roller is the last wall), to frame it without the walls
        geo = f["geometry"][sorted(f["geometry"].keys())[-1]]
        cells, wall, pts = geo["cells"][:], geo["wall"][:], geo["points"][:]
        nodes, at = [], 0
        for w in wall:
            n = int(cells[at + 1])
            if w == wall.max():
                nodes.extend(cells[at + 2:at + 2 + n])
            at += 2 + n
        drum_r = float(np.max(np.hypot(pts[nodes, 0] - drum_x, pts[nodes, -1] - drum_z)))
        lo = (float(x[:, 0].min()), float(x[:, 1].min()))
        hi = (float(x[:, 0].max()), float(x[:, 1].max()))
    size = (1200, 600)
    # a window inside the bed: off the side walls and the floor by 2 r_max, below half the lowest column top
    rmax = float(r.max())
    cols = np.linspace(lo[0], hi[0], 11)
    tops = [float((x[(x[:, 0] >= a) & (x[:, 0] < b), 1] + r[(x[:, 0] >= a) & (x[:, 0] < b)]).max()) for a, b in zip(cols[:-1], cols[1:])]
    box = (lo[0] + 2 * rmax, hi[0] - 2 * rmax, 2 * rmax, 0.5 * min(tops))
    png = os.path.join(out_dir, "coverage.png")
    _, shown = view.render(xdmf, -1, png, size=size, box=box, geometry=False, particle_rgb=(0, 0, 0))
    img = read_png(png)
    r0, r1, c0, c1 = window(shown, size, box)
    dark = img[r0:r1, c0:c1, 0] < 128
    coverage = float(dark.mean())
    solid = disc_coverage(x, r, box, c1 - c0, r1 - r0)
    print(f"bed window x {box[0]:.3f}-{box[1]:.3f} m, y {box[2]:.3f}-{box[3]:.3f} m: {dark.size} pixels, covered {coverage:.4f}, "
          f"solid fraction of the discs {solid:.4f} (difference {coverage - solid:+.4f}, allowed 0.05)")
    if not abs(coverage - solid) < 0.05:
        failures.append("particle coverage")
    # the drum: walls only, a window about its recorded centre
    half = 1.1 * drum_r
    box = (drum_x - 2 * half, drum_x + 2 * half, drum_z - half, drum_z + half)
    png = os.path.join(out_dir, "drum.png")
    _, shown = view.render(xdmf, -1, png, size=size, box=box, particles=False, geometry_rgb=(0, 0, 0))
    img = read_png(png)
    # dark pixels within 1.1 radii of the recorded centre along each axis only (not the walls' lines beside)
    r0, r1, c0, c1 = window(shown, size, (drum_x - half, drum_x + half, drum_z - half, drum_z + half))
    mask = np.zeros(img.shape[:2], dtype=bool)
    mask[max(r0, 0):r1, max(c0, 0):c1] = True
    rows, cols_ = np.nonzero((img[:, :, 0] < 128) & mask)
    if rows.size == 0:
        failures.append("drum not drawn")
    else:
        cx = shown[0] + (cols_.mean() + 0.5) / size[0] * (shown[1] - shown[0])
        cz = shown[3] - (rows.mean() + 0.5) / size[1] * (shown[3] - shown[2])
        err = float(np.hypot(cx - drum_x, cz - drum_z) / (shown[1] - shown[0]))
        print(f"drum drawn at ({cx:.4f}, {cz:.4f}) m, recorded ({drum_x:.4f}, {drum_z:.4f}) m at t = {t:.4f} s: {100 * err:.3f} % of the "
              f"image width (allowed 2 %)")
        if not err < 0.02:
            failures.append("drum position")
    if failures:
        print("check_view: FAILED: " + ", ".join(failures))
        sys.exit(1)
    print("check_view: passed")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit("usage: pvpython check_view.py ROLLERDEM SCENE OUT_DIR")
    main(*sys.argv[1:])
