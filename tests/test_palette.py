"""Figures a colour-blind reader can read: Figure 3's series keep their colours apart under simulated protanopia
and deuteranopia (Machado, Oliveira and Fernandes, IEEE TVCG 15, 1291 (2009), severity 1), and differ in line
style or marker besides."""

import itertools

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import to_rgb

from sandspin.figures import figure3_data, plot_figure3
from sandspin.figures.fig3 import with_surface_series
from sandspin.params import RunParams, SurfaceParams

matplotlib.use("Agg")

#: Machado et al.'s matrices on linear sRGB, severity 1.
VISION = {
    "normal": np.eye(3),
    "protanopia": np.array(
        [[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216], [-0.003882, -0.048116, 1.051998]]
    ),
    "deuteranopia": np.array(
        [[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413], [-0.011820, 0.042940, 0.968881]]
    ),
}

#: The least CIE76 colour difference two series may have: over six times a just-noticeable difference (2.3).
MIN_DELTA_E = 15.0


def _lab(colour, vision):
    """CIELAB (D65) of ``colour`` as a reader with ``vision`` sees it."""
    c = np.asarray(to_rgb(colour))
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    seen = np.clip(VISION[vision] @ linear, 0.0, 1.0)
    xyz = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]) @ seen
    t = xyz / np.array([0.95047, 1.0, 1.08883])
    f = np.where(t > (6 / 29) ** 3, np.cbrt(t), t / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def delta_e(a, b, vision):
    return float(np.linalg.norm(_lab(a, vision) - _lab(b, vision)))


def test_the_measure_tells_the_old_green_and_orange_apart_only_with_normal_vision():
    """The reference case of the issue: matplotlib's tab:green and tab:orange, which Figure 3 used."""
    assert delta_e("tab:green", "tab:orange", "normal") > MIN_DELTA_E
    assert delta_e("tab:green", "tab:orange", "protanopia") < MIN_DELTA_E / 2
    assert delta_e("white", "black", "deuteranopia") == pytest.approx(100.0, abs=0.1)


@pytest.fixture(scope="module")
def figure3():
    params = RunParams(R_max=1.5, dR=0.05, dphi_deg=6.0)
    ds = figure3_data([30.0, 45.0, 60.0], params, pair=(38.0, 34.0))
    # a whole-surface series to draw (its values do not matter here)
    ds = with_surface_series(ds, [45.0, 60.0], [1.1, 1.4], SurfaceParams(dR=0.25, R_max=2.0, max_rotations=2))
    return plot_figure3(ds)


def test_figure3_series_stay_apart_for_colour_blind_readers(figure3):
    lines = [line for line in figure3.axes[0].get_lines() if not line.get_label().startswith("_")]
    assert len(lines) == 6  # R_c, R_c^phi, the automaton, the closed form, two angles, the whole surface
    coloured = {line.get_label(): line.get_color() for line in lines if to_rgb(line.get_color()) != (0, 0, 0)}
    assert len(coloured) == 4
    for (a, ca), (b, cb) in itertools.combinations(coloured.items(), 2):
        for vision in VISION:
            assert delta_e(ca, cb, vision) >= MIN_DELTA_E, (a, b, vision)
    styles = [(str(line.get_linestyle()), line.get_marker()) for line in lines]
    assert len(set(styles)) == len(styles), styles  # no series told by its colour alone
