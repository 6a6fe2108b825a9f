"""The materials registry and a bucket's material."""

import re

import pytest

from sandspin.materials import MATERIALS, Material, material
from sandspin.params import ExperimentParams


def test_the_papers_materials():
    assert (material("sand").theta_f, material("sand").density) == (34.0, 1.52)
    assert (material("silica-gel").theta_f, material("silica-gel").density) == (30.0, 0.35)
    assert material("sugar").theta_f is None
    with pytest.raises(TypeError):
        MATERIALS["glass"] = Material("glass", 24.0)  # the registry is read-only


def test_sugar_needs_an_angle_of_friction():
    with pytest.raises(ValueError, match="theta_f is required for material 'sugar'"):
        ExperimentParams(material="sugar")
    assert ExperimentParams(material="sugar", theta_f=38.0).theta_f == 38.0


def test_user_defined_material_round_trips_through_attributes():
    beads = Material("glass beads", theta_f=24.0, density=1.5, grain_mm=0.5)
    e = ExperimentParams(material=beads)
    assert e.theta_f == 24.0 and e.material is beads
    assert ExperimentParams.from_attrs(e.as_attrs()) == e


def test_a_new_material_brings_its_own_angle_unless_one_is_given():
    e = ExperimentParams()
    assert e.replace(material="silica-gel").theta_f == 30.0
    assert e.replace(theta_f=31.0).replace(material="silica-gel").theta_f == 31.0


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"name": "x", "theta_f": 95}, "theta_f = 95 is out of range"),
        ({"name": "x", "density": -1}, "density = -1 is out of range"),
        ({"name": ""}, "material name = '' is not allowed"),
    ],
)
def test_bad_material(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Material(**kwargs)


def test_unknown_material():
    with pytest.raises(ValueError, match="material = 'glass' is not allowed: choose one of sand, silica-gel, sugar"):
        ExperimentParams(material="glass")


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"radius_cm": 0}, "radius_cm = 0 is out of range: allowed 0 < radius_cm (cm)"),
        ({"dr_mm": 0}, "dr_mm = 0 is out of range"),
        ({"dr_mm": 100, "radius_cm": 5}, "dr_mm = 100 is out of range"),
        ({"g": -9.81}, "g = -9.81 is out of range"),
    ],
)
def test_bad_bucket(kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ExperimentParams(**kwargs)
