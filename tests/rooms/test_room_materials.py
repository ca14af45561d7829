"""rooms.materials: the engine's material and the wire's convert both ways, within the bounds of
codes.json, and a value out of them is refused naming its field. (Named apart from
tests/tissue/test_materials.py: test modules share one namespace.)"""

import dataclasses

import numpy as np
import pytest

import tissue
import wire
from rooms.materials import MATERIAL_BOUNDS, material_from_wire, material_to_wire
from tissue.materials import ISOTROPIC, TRANSVERSELY_ISOTROPIC, VISCOELASTIC

GOOD = wire.Material(stiffness_n_per_m=(10.0, 1.0, 10.0), retardation_time_s=0.05,
                     relaxation_ratio=0.5, relaxation_time_s=0.1, stiffening=0.0)  # fmt: skip


@pytest.mark.parametrize("material", [ISOTROPIC, TRANSVERSELY_ISOTROPIC, VISCOELASTIC])
def test_a_material_comes_back_from_the_wire_unchanged(material):
    sent = material_to_wire(material)
    assert sent.stiffness_n_per_m == material.stiffness
    assert material_from_wire(sent) == material


def test_the_wire_form_is_plain_floats_whatever_the_engine_held():
    material = tissue.Material(stiffness=tuple(np.float32([10, 1, 10])), relaxation_time=0.2)
    sent = material_to_wire(material)
    assert all(type(k) is float for k in sent.stiffness_n_per_m)
    assert wire.decode_control(wire.encode_control(wire.SetMaterial(seq=1, material=sent)))


def test_a_decoded_set_material_converts_field_by_field():
    text = wire.encode_control(wire.SetMaterial(seq=3, material=GOOD))
    material = material_from_wire(wire.decode_control(text).material)
    assert material == tissue.Material(stiffness=(10.0, 1.0, 10.0), retardation_time=0.05,
                                       relaxation_ratio=0.5, relaxation_time=0.1)  # fmt: skip


def test_the_bounds_are_the_protocols():
    stiffness = MATERIAL_BOUNDS["stiffness_n_per_m"]
    assert (stiffness.minimum, stiffness.exclusive_minimum) == (0, True)
    assert stiffness.maximum == wire.LIMITS["max_stiffness_n_per_m"]
    assert MATERIAL_BOUNDS["relaxation_time_s"].exclusive_minimum
    assert MATERIAL_BOUNDS["relaxation_ratio"].maximum == wire.LIMITS["max_ratio"]
    assert set(MATERIAL_BOUNDS) == {f.name for f in dataclasses.fields(wire.Material)}


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"stiffness_n_per_m": (10.0, 0.0, 10.0)}, "stiffness_n_per_m"),
        ({"stiffness_n_per_m": (1e9, 10.0, 10.0)}, "stiffness_n_per_m"),
        ({"retardation_time_s": -0.1}, "retardation_time_s"),
        ({"relaxation_time_s": 0.0}, "relaxation_time_s"),
        ({"relaxation_ratio": 2e6}, "relaxation_ratio"),
        ({"stiffening": float("nan")}, "stiffening"),
    ],
)
def test_a_wire_material_out_of_bounds_is_refused_naming_the_field(change, field):
    with pytest.raises(wire.ProtocolError, match=rf"material\.{field}") as caught:
        material_from_wire(dataclasses.replace(GOOD, **change))
    assert caught.value.code in ("bad_value", "not_finite")


def test_an_engine_material_the_wire_cannot_carry_is_refused_naming_the_field():
    stiff = tissue.Material(stiffness=(10.0, 1e9, 10.0))  # the engine takes it
    with pytest.raises(wire.ProtocolError, match=r"material\.stiffness_n_per_m.* above") as caught:
        material_to_wire(stiff)
    assert caught.value.code == "bad_value"
