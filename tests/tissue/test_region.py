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


def _balloon():
    """A closed icosphere shell, 3 cm radius, springs on its edges, its bottom cap fixed, and
    its contents' pressure (tissue.pressure)."""
    import trimesh

    from tissue.builder import build_model
    from tissue.pressure import EnclosedVolume

    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.03)
    position = np.asarray(sphere.vertices, dtype=np.float64)
    triangles = np.asarray(sphere.faces, dtype=np.int64)
    edges = np.unique(
        np.sort(triangles[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1), axis=0
    )
    fixed = position[:, 1] < -0.025
    model = build_model(position, edges, node_mass=2e-4, node_fixed=fixed, spring_stiffness=20.0)
    return model, EnclosedVolume(triangles, fixed, 2e4, position)


def _pull_balloon(model, body_force):
    sim = Simulation(model, depth=3)
    sim.set_body_force(body_force)
    top = int(np.argmax(model.node_rest_position[:, 1]))
    drag = sim.add_drag(top, model.node_rest_position[top] + [0.0, 0.006, 0.0])
    for _ in range(30):
        sim.advance(0.004)
    sim.remove_contact(drag)
    for _ in range(10):
        sim.advance(0.004)
    return sim


def test_a_pressure_in_the_batch_steps_like_one_evaluated_between_steps(monkeypatch):
    from tissue.region import PackedRegion

    model, enclosed = _balloon()
    in_batch = _pull_balloon(model, enclosed)
    assert in_batch._pressure_in_batch() and in_batch._packed is not None
    assert in_batch.active_node_count < model.free_nodes.size  # a region: some surface frozen
    # The same force as a plain function: evaluated between steps, one step per batch.
    between = _pull_balloon(model, lambda x: enclosed(x).copy())
    assert not between._pressure_in_batch()
    moved = np.abs(in_batch.state.node_position - model.node_rest_position).max()
    assert moved > 1e-3
    np.testing.assert_allclose(
        in_batch.state.node_position, between.state.node_position, rtol=0, atol=1e-12
    )
    # A surface the region's plan cannot hold falls back to evaluating it between the steps.
    monkeypatch.setattr(PackedRegion, "pressure_plan", lambda self, enclosed: None)
    fallback = _pull_balloon(model, enclosed)
    np.testing.assert_allclose(
        fallback.state.node_position, between.state.node_position, rtol=0, atol=1e-12
    )
