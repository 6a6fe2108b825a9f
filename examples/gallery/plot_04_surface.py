"""
The whole surface from above
============================

:class:`~sandspin.params.SurfaceParams` runs the whole-surface (2D) automaton,
``h(x, y)``, through the same :func:`~sandspin.simulate.run`. The kink is a
circle around the axis: :func:`sandspin.figures.fig1.top_view` draws the
relief, the fluid-like region in blue, the fitted kink circle and
:math:`R_c^\\varphi`. A coarse grid (:math:`\\Delta R = 0.1`, a disk of radius 2) and
a few rotations keep it quick; the kink keeps shrinking slowly over tens of
rotations (docs/model.md).
"""

import matplotlib.pyplot as plt

from sandspin.figures.fig1 import top_view
from sandspin.params import SurfaceParams
from sandspin.simulate import run

params = SurfaceParams(alpha=45, dR=0.1, R_max=2, max_rotations=6, dphi_deg=3)
ds = run(params)
print(
    f"kink: {ds.attrs['kink']}, R_k = {float(ds.R_k):.3f}, centre = "
    f"({float(ds.kink_x0):.3f}, {float(ds.kink_y0):.3f}), R_c_phi = {float(ds.R_c_phi):.3f}"
)
print(dict(ds.h.sizes))

fig, ax = plt.subplots(figsize=(6.2, 5.6))
top_view(ds, ax)
fig.tight_layout()
