"""
A schedule in centimetres and rpm
=================================

An :class:`~sandspin.params.ExperimentParams` is a bucket in physical units (the
paper's beaker: 5.25 cm radius, sand); a :class:`~sandspin.protocols.Schedule`
says what it does. Here: tilt to 45°, spin at 230 rpm until the kink is steady,
then raise ω to 300 rpm (:func:`sandspin.protocols.omega_steps`). The kink in cm
moves in, while :math:`R_k = r_k\\omega^2/g` stays near the same number.
A 1 mm grid and 3° steps keep it quick.
"""

import matplotlib.pyplot as plt

from sandspin.params import ExperimentParams
from sandspin.protocols import omega_steps
from sandspin.simulate import kink_list, run

bucket = ExperimentParams(radius_cm=5.25, material="sand", dr_mm=1.0, dphi_deg=3.0)
schedule = omega_steps([230, 300], alpha=45, rotations=30)
for i, seg in enumerate(schedule.segments, start=1):
    print(f"segment {i}: {seg.change}, rpm -> {seg.rpm}, up to {seg.rotations:g} rotations, until steady")

ds = run(bucket, schedule)

# %%
# The kink after each rotation, in cm, and the rate of that rotation.
fig, (ax, bx) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 4.8))
ax.plot(ds.rotation, ds.kink_history * 100, "o-")
ax.set_ylabel("kink radius r_k (cm)")
bx.step(ds.rotation, ds.rotation_rpm, where="mid", color="C1")
bx.set_ylabel("ω (rpm)")
bx.set_xlabel("rotation")
ax.set_title("tilt 45°, spin at 230 rpm, then 300 rpm")
fig.tight_layout()

# %%
# The kinks at the end of each segment, outermost first (radii in cm):
for segment in ds.segment.values:
    rpm = float(ds.segment_rpm.sel(segment=segment))
    kinks = kink_list(ds, int(segment))
    print(
        f"segment {segment} ({rpm:g} rpm): "
        + ", ".join(f"{k['r_cm']:.2f} cm (R = {k['R']:.2f}, {k['kind']})" for k in kinks)
    )
