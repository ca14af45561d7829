"""tissue.steppers: the one Stepper contract, and which path choose_stepper picks."""

import numpy as np
import pytest

from tissue import Material, box_lattice, top_centre_node
from tissue.bands import spring_bands
from tissue.contacts import Contacts
from tissue.integrators import incident_springs
from tissue.model import State
from tissue.pressure import EnclosedVolume
from tissue.propagation import PropagationSearch
from tissue.steppers import (
    BandedStepper,
    BodyForceStepper,
    IntegratorStepper,
    PackedStepper,
    SweepStepper,
    choose_stepper,
)

SHAPE = (8, 5, 8)


def _scene(material=None):
    model = box_lattice(SHAPE, neighbours=18, material=material)
    contacts = Contacts(model)
    top = top_centre_node(SHAPE)
    contacts.add_drag(top, model.node_rest_position[top] + [0.0, 0.003, 0.0])
    order = PropagationSearch(model).search(np.array([top], np.int32), np.array([3])).order
    return model, contacts, order


def _choose(model, contacts, order, *, whole=False, integrator="symplectic_euler", **options):
    springs = incident_springs(model, order) if not model.is_elastic else np.zeros(0, np.int32)
    scratch = np.empty(spring_bands(model).scratch_shape) if whole else None
    options = {"ordered": False, "body_force": None, **options}
    return choose_stepper(
        model, order, springs, contacts.kernel(), banded_scratch=scratch, integrator=integrator,
        guard=True, apply_body_force=lambda: None, **options,
    )  # fmt: skip


def test_each_path_is_chosen_where_it_applies():
    model, contacts, order = _scene()
    assert isinstance(_choose(model, contacts, model.free_nodes, whole=True), BandedStepper)
    assert isinstance(_choose(model, contacts, order), PackedStepper)
    assert isinstance(_choose(model, contacts, order, ordered=True), SweepStepper)
    chosen = _choose(model, contacts, order, integrator="velocity_verlet")
    assert isinstance(chosen, IntegratorStepper)
    viscous = _scene(Material(relaxation_ratio=0.5))
    assert isinstance(_choose(*viscous), SweepStepper)
    wrapped = _choose(model, contacts, order, body_force=lambda x: np.zeros_like(x))
    assert isinstance(wrapped, BodyForceStepper) and isinstance(wrapped.inner, PackedStepper)


def test_an_enclosed_volume_the_region_holds_is_evaluated_in_the_batch():
    model, contacts, order = _scene()
    surface = np.array([[order[0], order[2], order[1]]])  # one triangle inside the region
    enclosed = EnclosedVolume(surface, model.node_fixed, 1e3, model.node_rest_position)
    chosen = _choose(model, contacts, order, body_force=enclosed)
    assert isinstance(chosen, PackedStepper) and chosen.pressure is not None


@pytest.mark.parametrize(
    "kind", ["banded", "packed", "sweep", "ordered", "velocity_verlet", "explicit_euler"]
)
def test_every_path_keeps_the_contract(kind):
    """Steps in place on the active nodes, one energy per step, and a stop at the limit."""
    model, contacts, order = _scene()
    options = {
        "banded": {"whole": True},
        "ordered": {"ordered": True},
        "velocity_verlet": {"integrator": "velocity_verlet"},
        "explicit_euler": {"integrator": "explicit_euler"},
    }.get(kind, {})
    nodes = model.free_nodes if kind == "banded" else order
    stepper = _choose(model, contacts, nodes, **options)
    state = State.at_rest(model)
    energies = np.full(6, np.nan)
    assert stepper.run(state, contacts.kernel(), 1e-4, 6, np.inf, energies) == 6
    assert np.all(np.isfinite(energies)) and np.any(state.node_position != model.node_rest_position)
    outside = np.ones(model.node_count, bool)
    outside[nodes] = False
    np.testing.assert_array_equal(state.node_position[outside], model.node_rest_position[outside])
    stopped = np.full(6, np.nan)
    assert stepper.run(state, contacts.kernel(), 1e-4, 6, -1.0, stopped) == 0
    assert np.isfinite(stopped[0])  # the failing step's energy is reported


def test_the_body_force_is_evaluated_before_every_step():
    model, contacts, order = _scene()
    calls = []
    inner = _choose(model, contacts, order)
    stepper = BodyForceStepper(inner, lambda: calls.append(len(calls)))
    state = State.at_rest(model)
    assert stepper.run(state, contacts.kernel(), 1e-4, 5, np.inf, np.empty(5)) == 5
    assert len(calls) == 5
