# A run's XDMF in ParaView as users expect it: particles drawn at their radius (glyphs scaled by the `radius`
# array: spheres, seen as discs in 2D), polygons as cells, the walls, drum and module as the `geometry`
# block (moving with the snapshots), the contact network loaded but hidden unless asked for. Run it with pvpython
# (Debian: paraview, python3-paraview):
#
#   pvpython scripts/paraview_view.py OUT/run.xdmf [--time last|INDEX] [--color ARRAY] [--contacts] [--out view.png]
#            [--size 1600x900] [--box XMIN XMAX YMIN YMAX]
#
# Without --out it opens nothing and only saves nothing: give --out to write the picture. --color takes any
# particle array (contact_force, coordination, contact_count, velocity, displacement, radius, material, ...;
# vectors by magnitude); without it the particles are one colour. --box frames that rectangle (m) of the
# (x, vertical) plane with an orthographic camera looking along the third axis, else the whole domain.
# In the GUI: open the .xdmf with the "XDMF Reader" (it names the blocks particles, contacts, polygons, geometry,
# fields, bodies); apply a Glyph filter to `particles` (Sphere of radius 0.5; scale array radius, factor 2),
# and untick `contacts` in the multiblock inspector. tests/paraview/check_view.py checks what this script draws.
import argparse
import sys

from paraview import simple as pv


def load(xdmf):
    """The reader and its snapshot times."""
    reader = pv.XDMFReader(FileNames=[xdmf])
    reader.UpdatePipelineInformation()
    return reader, list(reader.TimestepValues)


def solid(display, rgb):
    """One colour, no array (ColorBy(display, None) fails where no array was ever chosen)."""
    display.ColorArrayName = ["POINTS", ""]
    display.AmbientColor = display.DiffuseColor = list(rgb)


def block(reader, name):
    return pv.ExtractBlock(Input=reader, Selectors=["/Root/" + name])


def block_names(reader, time):
    """The blocks of the file at `time` that hold data."""
    from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet

    reader.UpdatePipeline(time)
    data = pv.servermanager.Fetch(reader)
    names = []
    for i in range(data.GetNumberOfBlocks()):
        md = data.GetMetaData(i)
        if md is not None and md.Has(vtkCompositeDataSet.NAME()) and data.GetBlock(i) is not None:
            names.append(md.Get(vtkCompositeDataSet.NAME()))
    return names


def dimension(reader, time):
    """2 or 3, from the particles' z extent (2D files have XY geometry: z = 0 everywhere)."""
    p = block(reader, "particles")
    p.UpdatePipeline(time)
    lo, hi = p.GetDataInformation().GetBounds()[4:6]
    pv.Delete(p)
    return 2 if lo == hi == 0.0 else 3


def render(xdmf, time_index=-1, out=None, color=None, contacts=False, size=(1600, 900), box=None, particles=True, geometry=True,
           particle_rgb=(0.85, 0.78, 0.62), geometry_rgb=(0.45, 0.45, 0.5), background=(1.0, 1.0, 1.0)):
    """Draws one snapshot; returns the view and the world rectangle (x0, x1, y0, y1) the picture shows."""
    reader, times = load(xdmf)
    if not times:
        raise SystemExit(f"{xdmf}: no snapshot times")
    t = times[time_index]
    names = block_names(reader, t)
    dim = dimension(reader, t)
    view = pv.CreateView("RenderView")
    view.ViewSize = list(size)
    view.ViewTime = t
    view.Background = list(background)
    try:  # ParaView 5.10+: the background is the view's own unless a palette is chosen
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    view.OrientationAxesVisibility = 0
    if particles and "particles" in names:
        parts = block(reader, "particles")
        if "polygons" in names:  # the discs only: the polygons are drawn from their own block
            parts = pv.Threshold(Input=parts, Scalars=["POINTS", "nvert"])
            try:  # ParaView 5.10+
                parts.LowerThreshold, parts.UpperThreshold = -0.5, 0.5
            except AttributeError:
                parts.ThresholdRange = [-0.5, 0.5]
        # spheres in 2D too: seen along z with flat shading they are discs of the exact radius (the 2D Glyph's
        # circle has 8 sides, 10 % short of the disc's area)
        glyph = pv.Glyph(Input=parts, GlyphType="Sphere")
        glyph.GlyphType.Radius = 0.5
        glyph.GlyphType.ThetaResolution = 64 if dim == 2 else 24
        glyph.GlyphType.PhiResolution = 32 if dim == 2 else 12
        glyph.ScaleArray = ["POINTS", "radius"]
        glyph.ScaleFactor = 2.0  # the glyph's unit diameter times the radius twice
        glyph.OrientationArray = ["POINTS", "No orientation array"]
        glyph.GlyphMode = "All Points"
        d = pv.Show(glyph, view)
        d.Interpolation = "Flat"
        d.Ambient, d.Diffuse = (1.0, 0.0) if dim == 2 else (0.2, 0.8)
        if color:
            pv.ColorBy(d, ("POINTS", color, "Magnitude"))
            d.RescaleTransferFunctionToDataRange(True, False)
            d.SetScalarBarVisibility(view, True)
        else:
            solid(d, particle_rgb)
    if particles and "polygons" in names:
        d = pv.Show(block(reader, "polygons"), view)
        d.Ambient, d.Diffuse = 1.0, 0.0
        solid(d, particle_rgb)
    if geometry and "geometry" in names:
        geo = block(reader, "geometry")
        if dim == 3:  # the planes as outlines (a face-on side wall would hide the bed), drum and module solid
            planes = pv.Threshold(Input=geo, Scalars=["CELLS", "kind"])
            bodies = pv.Threshold(Input=geo, Scalars=["CELLS", "kind"])
            for part, lo, hi in ((planes, -0.5, 1.5), (bodies, 1.5, 3.5)):
                try:  # ParaView 5.10+
                    part.LowerThreshold, part.UpperThreshold = lo, hi
                except AttributeError:
                    part.ThresholdRange = [lo, hi]
            d = pv.Show(planes, view)
            d.SetRepresentationType("Wireframe")
            solid(d, geometry_rgb)
            d.LineWidth = 2.0
            geo = bodies
        d = pv.Show(geo, view)
        d.Ambient, d.Diffuse = (1.0, 0.0) if dim == 2 else (0.2, 0.8)
        solid(d, geometry_rgb)
        d.LineWidth = 3.0
    if contacts and "contacts" in names:
        d = pv.Show(block(reader, "contacts"), view)
        d.LineWidth = 2.0
        arrays = block(reader, "contacts").CellData.keys()
        if "force" in arrays:
            pv.ColorBy(d, ("CELLS", "force", "Magnitude"))
    # the camera: orthographic, along the third axis (2D: z; 3D: y, the lane's width), framing box
    if box is None:  # everything, with a margin of 3 %
        reader.UpdatePipeline(t)
        b = reader.GetDataInformation().GetBounds()
        x0, x1, y0, y1 = (b[0], b[1], b[2], b[3]) if dim == 2 else (b[0], b[1], b[4], b[5])
        mx, my = 0.03 * (x1 - x0), 0.03 * (y1 - y0)
        box = (x0 - mx, x1 + mx, y0 - my, y1 + my)
    x0, x1, y0, y1 = box
    aspect = size[0] / size[1]
    half_h = max(0.5 * (y1 - y0), 0.5 * (x1 - x0) / aspect)
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    view.CameraParallelProjection = 1
    if dim == 2:
        view.CameraPosition = [cx, cy, 10.0]
        view.CameraFocalPoint = [cx, cy, 0.0]
        view.CameraViewUp = [0.0, 1.0, 0.0]
    else:
        view.CameraPosition = [cx, -10.0, cy]
        view.CameraFocalPoint = [cx, 0.0, cy]
        view.CameraViewUp = [0.0, 0.0, 1.0]
    view.CameraParallelScale = half_h
    shown = (cx - half_h * aspect, cx + half_h * aspect, cy - half_h, cy + half_h)
    if out:
        pv.SaveScreenshot(out, view, ImageResolution=list(size), TransparentBackground=0)
    return view, shown


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("xdmf")
    ap.add_argument("--time", default="last", help="snapshot index, or 'last'")
    ap.add_argument("--color", default=None, help="particle array to colour by")
    ap.add_argument("--contacts", action="store_true", help="draw the contact network (hidden by default)")
    ap.add_argument("--out", default=None, help="PNG to write")
    ap.add_argument("--size", default="1600x900")
    ap.add_argument("--box", nargs=4, type=float, default=None, metavar=("XMIN", "XMAX", "YMIN", "YMAX"))
    a = ap.parse_args(argv)
    w, h = (int(v) for v in a.size.lower().split("x"))
    index = -1 if a.time == "last" else int(a.time)
    _, shown = render(a.xdmf, index, a.out, a.color, a.contacts, (w, h), a.box)
    print(f"view: x {shown[0]:.4g} to {shown[1]:.4g} m, vertical {shown[2]:.4g} to {shown[3]:.4g} m" + (f"; wrote {a.out}" if a.out else ""))


if __name__ == "__main__":
    main(sys.argv[1:])
