#!/usr/bin/env pvpython
"""Loads a rollerdem XDMF file in ParaView and renders its last snapshot to PNG (the check that ParaView opens
what we write). Run with ParaView's Python:  pvpython scripts/pvpython_render.py RUN.xdmf OUT.png
Exits non-zero if the file does not load, has no time steps or no points. Debian's ParaView renders through X:
without a DISPLAY (a headless CI machine) it checks the data and skips the picture (rendering would crash)."""
import os
import sys

from paraview.simple import (ColorBy, GetActiveViewOrCreate, Render, SaveScreenshot, Show,
                             UpdatePipeline, XDMFReader)


def main(xdmf, png):
    reader = XDMFReader(FileNames=[xdmf])
    times = list(reader.TimestepValues) if hasattr(reader.TimestepValues, "__len__") else [reader.TimestepValues]
    if not times:
        print("no time steps in", xdmf)
        return 1
    UpdatePipeline(time=times[-1], proxy=reader)
    info = reader.GetDataInformation()
    if info.GetNumberOfPoints() == 0:
        print("no points in the last snapshot of", xdmf)
        return 1
    if not os.environ.get("DISPLAY"):
        print(f"no DISPLAY: {len(times)} time steps, {info.GetNumberOfPoints()} points in the last; not rendered")
        return 0
    view = GetActiveViewOrCreate("RenderView")
    view.ViewTime = times[-1]
    display = Show(reader, view)
    ColorBy(display, ("POINTS", "displacement", "Magnitude"))
    view.ResetCamera()
    Render(view)
    SaveScreenshot(png, view, ImageResolution=[800, 500])
    print(f"{png}: {len(times)} time steps, {info.GetNumberOfPoints()} points in the last")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
