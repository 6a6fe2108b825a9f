"""
The critical radii against the tilt
===================================

Inside the radial critical radius :math:`R_c` of Eq. 7 no radial slope is stable
at every phase of the rotation; inside the azimuthal one, :math:`R_c^\\varphi`,
the frictionless surface leans sideways by more than :math:`\\theta_f` at some
phase. Both are zero for :math:`\\alpha \\le \\theta_f` and are closed forms in
:mod:`sandspin.theory`, vectorised over :math:`\\alpha` (degrees). Radii are
dimensionless, :math:`R = r\\omega^2/g`.
"""

import matplotlib.pyplot as plt
import numpy as np

from sandspin import theory

alpha = np.linspace(0.0, 89.5, 400)  # degrees
fig, ax = plt.subplots(figsize=(6.4, 4.2))
for theta_f, style in ((30.0, "--"), (34.0, "-")):
    ax.plot(alpha, theory.critical_radius(alpha, theta_f), "C0" + style, label=f"$R_c$, θ_f = {theta_f:g}°")
    ax.plot(
        alpha,
        theory.azimuthal_critical_radius(alpha, theta_f),
        "C1" + style,
        label=f"$R_c^φ$, θ_f = {theta_f:g}°",
    )
ax.set_xlabel("tilt α (degrees)")
ax.set_ylabel("critical radius  $r\\,ω^2/g$")
ax.set_ylim(0, 2.5)
ax.legend()
ax.set_title("Eq. 7 and the azimuthal condition")
fig.tight_layout()

# %%
# The paper's sand (θ_f = 34°) at α = 45°:
print(f"R_c     = {float(theory.critical_radius(45, 34)):.4f}")
print(f"R_c^phi = {float(theory.azimuthal_critical_radius(45, 34)):.4f}")
