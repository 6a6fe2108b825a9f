"""The paper's figures and ours: the data behind each, and the matplotlib figure.

Each figure has a ``*_data`` function returning an xarray Dataset (or takes a
run's Dataset) and a ``plot_*`` function returning a ``Figure``; models know
nothing of figures. :func:`write_figure` stores PNG, PDF, CSV and NetCDF.

============  ==============================================  ====================
figure        what it shows                                   module
============  ==============================================  ====================
2             r_k and R_k against ω in the beaker              :mod:`.fig2`
3             R_k against α with R_c (Eq. 7)                    :mod:`.fig3`
5             half a rotation of the profile, both preps       :mod:`.fig5`
hysteresis    profiles and kinks after each protocol segment   :mod:`.hysteresis`
============  ==============================================  ====================
"""

from ._write import write_figure
from .fig2 import (
    FIGURE2_ALPHAS,
    FIGURE2_RPMS,
    FIGURE2_SURFACE_RPMS,
    figure2_data,
    figure2_table,
    fit_exponent,
    plot_figure2,
)
from .fig3 import FIGURE3_ALPHAS, figure3_data, figure3_table, plot_figure3
from .fig5 import figure5_data, figure5_table, plot_figure5
from .hysteresis import hysteresis_table, plot_hysteresis

__all__ = [
    "FIGURE2_ALPHAS",
    "FIGURE2_RPMS",
    "FIGURE2_SURFACE_RPMS",
    "FIGURE3_ALPHAS",
    "figure2_data",
    "figure2_table",
    "figure3_data",
    "figure3_table",
    "figure5_data",
    "figure5_table",
    "fit_exponent",
    "hysteresis_table",
    "plot_figure2",
    "plot_figure3",
    "plot_figure5",
    "plot_hysteresis",
    "write_figure",
]
