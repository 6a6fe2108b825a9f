"""A whole surface for ParaView and other VTK readers: its last surface, fluid map and kink, written with meshio.

The surface is a grid of quadrilaterals over the cells' centres inside the container (each corner a centre, its
height the last surface's), with the run's fields as point data: ``h`` (the last surface), ``h_initial``,
``height_range`` (over the last rotation) and ``fluid`` (fluid-like in every rotation of the kink's window). The
kink is a closed polyline of :data:`KINK_POINTS` points on the fitted circle, laid on the surface (each point at
its nearest cell's height) and marked by the point field ``kink`` = 1; its cells carry the kink's radius as cell
data, ``r_kink`` in the run's length unit and ``R_k`` in g/ω² (nan on the surface's cells). VTU keeps no field
data, so the radius travels as cell data.

Examples
--------
>>> import sandspin, tempfile, os, meshio
>>> from sandspin.params import SurfaceParams
>>> ds = sandspin.run(SurfaceParams(dR=0.25, R_max=2.0, max_rotations=2, dphi_deg=6.0))
>>> with tempfile.TemporaryDirectory() as d:
...     _ = write_vtu(ds, os.path.join(d, "surface.vtu"))
...     mesh = meshio.read(os.path.join(d, "surface.vtu"))
>>> sorted(mesh.point_data), [block.type for block in mesh.cells]
(['fluid', 'h', 'h_initial', 'height_range', 'kink'], ['quad', 'line'])
>>> float(mesh.cell_data["R_k"][1][0]) == float(ds.R_k)
True
"""

import math

import numpy as np

from ._io import atomic_path
from ._validate import ParameterError

#: Points on the kink's circle.
KINK_POINTS = 72

#: The fields of the run that the surface carries, each on the cells inside the container.
FIELDS = ("h", "h_initial", "height_range", "fluid")


def _surface_field(ds, name):
    values = ds[name].values
    return values[-1] if name == "h" else values  # h: the frames of the last rotation, the final one last


def surface_mesh(ds):
    """The :class:`meshio.Mesh` of a whole-surface run ``ds`` (a dataset of ``--model 2d``): see the module."""
    import meshio

    if int(ds.attrs.get("dimensions", 1)) != 2 or "mask" not in ds:
        raise ParameterError(
            "run = a run along the diameter is not allowed: it has no surface; give a run of the whole surface "
            "(--model 2d)",
            "run",
            ds.attrs.get("model"),
            "a run of the whole surface",
        )
    inside = ds.mask.values.astype(bool)
    index = np.full(inside.shape, -1, dtype=np.int64)
    index[inside] = np.arange(inside.sum())
    xs, ys = np.meshgrid(ds.x.values, ds.y.values)
    height = _surface_field(ds, "h")
    points = np.column_stack([xs[inside], ys[inside], height[inside]])
    corners = np.stack([index[:-1, :-1], index[:-1, 1:], index[1:, 1:], index[1:, :-1]], axis=-1)
    quads = corners[(corners >= 0).all(axis=-1)]
    point_data = {name: _surface_field(ds, name)[inside].astype(float) for name in FIELDS}
    point_data["kink"] = np.zeros(len(points))
    cells, cell_data = [("quad", quads)], {}
    physical = ds.attrs.get("length_unit") == "m"
    radius = float(ds.r_k) if physical else float(ds.R_k)
    centre = (float(ds.kink_x0), float(ds.kink_y0))
    if math.isfinite(radius) and radius > 0 and all(map(math.isfinite, centre)):
        phi = np.linspace(0.0, 2.0 * np.pi, KINK_POINTS, endpoint=False)
        cx, cy = centre[0] + radius * np.cos(phi), centre[1] + radius * np.sin(phi)
        near = np.argmin((points[:, 0, None] - cx) ** 2 + (points[:, 1, None] - cy) ** 2, axis=0)
        ring = np.column_stack([cx, cy, points[near, 2]])
        first = len(points)
        points = np.vstack([points, ring])
        for name in FIELDS:
            point_data[name] = np.concatenate([point_data[name], point_data[name][near]])
        point_data["kink"] = np.concatenate([point_data["kink"], np.ones(KINK_POINTS)])
        ids = first + np.arange(KINK_POINTS)
        cells.append(("line", np.column_stack([ids, np.roll(ids, -1)])))
        for name, value in (("r_kink", radius), ("R_k", float(ds.R_k))):
            cell_data[name] = [np.full(len(quads), np.nan), np.full(KINK_POINTS, value)]
    return meshio.Mesh(points, cells, point_data=point_data, cell_data=cell_data)


def write_vtu(ds, path):
    """Write :func:`surface_mesh` of ``ds`` to ``path`` as a VTK unstructured grid (``.vtu``), whole or not at
    all; returns the mesh."""
    mesh = surface_mesh(ds)
    with atomic_path(path) as tmp:
        mesh.write(tmp, file_format="vtu")
    return mesh
