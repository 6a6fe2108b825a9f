"""
One run and its profile
=======================

:func:`sandspin.simulate.run` turns the paper's automaton along a diameter of the
bucket until the kink stops moving and returns an :class:`xarray.Dataset`. Here a
coarse grid (:math:`\\Delta R = 0.05`, 3° a step) at α = 45°: the profile ``h``
over the last rotation, the fluid-like region inside the kink, and the kink radius
``R_k`` beside the critical radius ``R_c`` of Eq. 7.
"""

import matplotlib.pyplot as plt

from sandspin.params import RunParams
from sandspin.simulate import run, summary

params = RunParams(alpha=45, theta_f=34, init="tilt", dR=0.05, R_max=2, dphi_deg=3)
ds = run(params)

R_k, R_c = float(ds.R_k), float(ds.R_c)
print(f"R_k = {R_k:.3f}, R_c = {R_c:.4f}, after {ds.attrs['rotations']} rotations (steady: {bool(ds.attrs['steady'])})")

# %%
# Every step of the last rotation in grey, the last one in brown; the kink is where
# the surface stops moving (``fluid`` is the region that moved during the rotation).
fig, ax = plt.subplots(figsize=(6.4, 4.2))
R = ds.R.values
for step in range(0, ds.sizes["step"], 10):
    ax.plot(R, ds.h.isel(step=step), color="0.75", lw=0.8)
ax.plot(R, ds.h.isel(step=-1), color="saddlebrown", lw=2, label="last step")
ax.fill_between(
    R, ds.h.min("step"), ds.h.max("step"), where=ds.fluid.values, color="tab:blue", alpha=0.3, label="fluid-like"
)
for side in (-1, 1):
    ax.axvline(side * R_k, color="k", ls=":", lw=1)
    ax.axvline(side * R_c, color="tab:red", ls="--", lw=1)
ax.plot([], [], "k:", label=f"kink, R_k = {R_k:.2f}")
ax.plot([], [], "--", color="tab:red", label=f"R_c = {R_c:.2f}")
ax.set_xlabel("R = r ω²/g along the diameter")
ax.set_ylabel("height h  (g/ω²)")
ax.legend(loc="upper center", fontsize=8)
ax.set_title(f"α = {params.alpha:g}°, θ_f = {params.theta_f:g}°, one rotation")
fig.tight_layout()

# %%
# The same numbers as ``sandspin run --json`` prints them:
s = summary(ds)
print({k: s[k] for k in ("R_k", "R_k_left", "R_k_right", "R_c", "R_c_phi", "rotations", "steady")})
