#!/usr/bin/env python3
"""Open a granflow-gpu run folder with pyvista (pip install pyvista) and print what it holds.

    python3 scripts/inspect_run.py runs/column            # collections, frames, arrays
    python3 scripts/inspect_run.py runs/column --png last.png   # and a picture of the last frame

For each collection (grains.pvd, fluid.pvd) it lists the frames with their times, reads the
last one (a .vtu / .vti, or a .pvtu / .pvti with its pieces) and prints its arrays with
their ranges, the field data (units, cell_type legend) and the summary. The picture is
rendered off screen: the grains as points coloured by speed, the lattice as the
fill = 0.5 surface (or its cells of liquid) coloured by speed.

meshio cannot read the .vti image files (it has no image-data reader); pyvista and vtk read
every file this program writes, and so does ParaView (open the .pvd).
"""
import argparse
import json
import os
import sys

try:
    import numpy as np
    import pyvista as pv
except ImportError:  # pragma: no cover
    sys.exit("this script needs pyvista: pip install pyvista")


def frames(folder, collection):
    reader = pv.get_reader(os.path.join(folder, collection))
    return reader, list(reader.time_values)


def last_frame(folder, collection):
    reader, times = frames(folder, collection)
    reader.set_active_time_value(times[-1])
    data = reader.read()
    return times, data[0] if isinstance(data, pv.MultiBlock) else data


def describe(name, mesh):
    print(f"  last frame: {type(mesh).__name__}, {mesh.n_points} points, {mesh.n_cells} cells, bounds [m] {np.round(mesh.bounds, 4).tolist()}")
    for where, arrays in (("point", mesh.point_data), ("cell", mesh.cell_data)):
        for k in arrays.keys():
            a = np.asarray(arrays[k])
            print(f"    {where:5s} {k:18s} {str(a.dtype):8s} {str(a.shape):14s} min {a.min():.4g} max {a.max():.4g}")
    for k in mesh.field_data.keys():
        v = mesh.field_data[k]
        shown = "; ".join(str(x) for x in v[:8])
        print(f"    field {k}: {shown}")


def picture(folder, png):
    pv.OFF_SCREEN = True
    plotter = pv.Plotter(off_screen=True, window_size=(1000, 600))
    shown = False
    if os.path.exists(os.path.join(folder, "grains.pvd")):
        _, g = last_frame(folder, "grains.pvd")
        speed = np.linalg.norm(np.asarray(g.point_data["velocity"]), axis=1) if "velocity" in g.point_data else None
        plotter.add_points(g, scalars=speed, render_points_as_spheres=True, point_size=3, cmap="viridis", scalar_bar_args={"title": "speed [m/s]"})
        shown = True
    if os.path.exists(os.path.join(folder, "fluid.pvd")):
        _, f = last_frame(folder, "fluid.pvd")
        f = f.cell_data_to_point_data()
        if min(f.dimensions) > 2:
            surface = f.contour([0.5], scalars="fill")
            surface["speed"] = np.linalg.norm(np.asarray(surface.point_data["velocity"]), axis=1)
            plotter.add_mesh(surface, scalars="speed", cmap="viridis", scalar_bar_args={"title": "speed [m/s]"})
        else:
            solid = f.threshold(0.5, scalars="fill")
            plotter.add_mesh(solid, scalars="fill", cmap="viridis")
        shown = True
    if not shown:
        sys.exit(f"{folder}: no grains.pvd or fluid.pvd")
    plotter.add_axes()
    plotter.camera_position = "iso"
    plotter.screenshot(png)
    print(f"picture: {png}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder", help="run folder (holds summary.json, grains.pvd or fluid.pvd)")
    ap.add_argument("--png", help="render the last frame off screen into this PNG")
    a = ap.parse_args()
    summary = os.path.join(a.folder, "summary.json")
    if os.path.exists(summary):
        s = json.load(open(summary))
        keys = [k for k in ("solver", "backend", "grains", "nodes", "steps", "t_end", "H_f", "L_f", "wall_s", "stopped") if k in s]
        print("summary: " + ", ".join(f"{k} = {s[k]}" for k in keys))
    for collection in ("grains.pvd", "fluid.pvd"):
        if not os.path.exists(os.path.join(a.folder, collection)):
            continue
        times, mesh = last_frame(a.folder, collection)
        print(f"{collection}: {len(times)} frames, t = {times[0]:.4g} ... {times[-1]:.4g} s")
        describe(collection, mesh)
    if a.png:
        picture(a.folder, a.png)


if __name__ == "__main__":
    main()
