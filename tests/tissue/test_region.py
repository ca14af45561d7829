"""tissue.region: the packed update equals the update over the model's arrays."""

import numpy as np

from tissue import box_lattice, lattice_node, top_centre_node
from tissue.integrators import sweep_in_place
from tissue.simulation import Simulation


def test_packed_region_steps_like_the_general_kernel():
    shape = (16, 8, 16)  # the regions stay under Simulation's WHOLE_BODY_FRACTION
    model = box_lattice(shape, neighbours=18)
    sim = Simulation(model, depth=4)
    top = top_centre_node(shape)
    sim.add_drag(top, model.node_rest_position[top] + [0.0, 0.003, 0.0])
    sim.add_push(lattice_node(shape, 3, 7, 3), [0.0, -0.01, 0.0])
    sim.advance(0.05)
    assert sim._packed is not None
    reference = sim.state.copy()
    contacts = sim.contacts.kernel()
    order = sim.active_nodes
    steps, dt = 50, 0.5 * sim.max_dt
    packed_energy, general_energy = np.empty(steps), np.empty(steps)
    done = sim._packed.run(
        sim.state.node_position,
        sim.state.node_velocity,
        contacts,
        dt,
        steps,
        np.inf,
        packed_energy,
    )
    sweep_in_place(
        order,
        reference.node_position,
        reference.node_velocity,
        reference.spring_relaxation_force,
        sim._kernel,
        contacts,
        False,
        dt,
        steps,
        np.zeros(0, np.int32),
        np.empty(model.spring_count),
        np.inf,
        general_energy,
    )
    assert done == steps
    np.testing.assert_allclose(sim.state.node_position, reference.node_position, atol=1e-15)
    np.testing.assert_allclose(packed_energy, general_energy, rtol=1e-12)


def test_packed_region_stops_at_the_energy_limit():
    shape = (8, 5, 8)
    model = box_lattice(shape, neighbours=6)
    sim = Simulation(model, depth=3)
    top = top_centre_node(shape)
    sim.add_drag(top, model.node_rest_position[top] + [0.0, 0.003, 0.0])
    sim.advance(0.01)
    energy = np.empty(10)
    done = sim._packed.run(
        sim.state.node_position,
        sim.state.node_velocity,
        sim.contacts.kernel(),
        1e-5,
        10,
        -1.0,
        energy,
    )
    assert done == 0
