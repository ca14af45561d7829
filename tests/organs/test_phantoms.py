import numpy as np
import pytest

from organs.phantoms import PHANTOMS, liver, phantom, phantom_names, stomach


def test_every_phantom_has_a_name_kind_size_attachment_and_material():
    assert phantom_names() == ["paper-box", "liver", "stomach"]
    for name in phantom_names():
        organ = phantom(name)
        assert organ.name == name and organ.kind == PHANTOMS[name][0].kind
        size = organ.summary()["size_m"]
        assert 0.04 < max(size) < 0.4, (name, size)  # organ-sized, in metres
        fixed = organ.model.node_fixed.sum()
        assert 0 < fixed < organ.model.node_count / 5
        assert organ.surface.triangle_count > 0
    assert phantom("stomach").shell.closed
    with pytest.raises(ValueError, match="phantom"):
        phantom("spleen")


def test_phantoms_are_deterministic():
    a, b = liver(), liver()
    np.testing.assert_array_equal(a.model.node_rest_position, b.model.node_rest_position)
    np.testing.assert_array_equal(a.model.spring_node, b.model.spring_node)
    c, d = stomach(), stomach()
    np.testing.assert_array_equal(c.model.spring_stiffness, d.model.spring_stiffness)


def test_paper_box_surface_is_its_boundary():
    organ = phantom("paper-box")
    nx, ny, nz = 30, 15, 30
    assert organ.surface.vertex_count == nx * ny * nz - (nx - 2) * (ny - 2) * (nz - 2)
    assert organ.surface.triangle_count == 4 * (
        (nx - 1) * (ny - 1) + (nx - 1) * (nz - 1) + (ny - 1) * (nz - 1)
    )


@pytest.mark.parametrize("name", ["liver", "stomach"])
def test_a_pulled_phantom_dents_locally_and_returns_to_rest(name, stepper):
    from organs.volume import volume_preserving_forces

    organ = phantom(name)
    model = organ.model
    rest = model.node_rest_position
    surface_nodes = organ.render_vertex_node
    free = surface_nodes[~model.node_fixed[surface_nodes]]
    node = int(free[np.argmin(rest[free, 1])])  # the lowest free surface node
    pull = 0.01
    target = rest[node] + np.array([0.0, -pull, 0.0])
    extra = (lambda x: volume_preserving_forces(organ, x)) if organ.shell else None
    position, velocity = rest.copy(), np.zeros_like(rest)
    # Held 0.07 s: a stiffer organ carries the pull further in the same time (the liver's face
    # springs, organs.solid, made it about twice as stiff: at 0.1 s the far field had moved a
    # third of the near one's mean; at 0.07 s a quarter).
    stepper(model, position, velocity, duration=0.07, pinned={node: target}, extra=extra)
    moved = np.linalg.norm(position - rest, axis=1)
    distance = np.linalg.norm(rest - rest[node], axis=1)
    assert moved[node] == pytest.approx(pull)
    near = (distance > 0) & (distance < 0.015)
    far = distance > 0.06
    assert moved[near].max() > 0.2 * pull  # the neighbourhood follows the pull
    # Far away the organ barely moves (full-body stepping lets the whole free body sway a little,
    # so the median, not the maximum, is bounded; depth-limited propagation would hold it still).
    assert np.median(moved[far]) < 0.1 * pull
    assert moved[near].mean() > 3 * moved[far].mean()
    stepper(model, position, velocity, duration=0.5, extra=extra)
    # Stated tolerance after 0.5 s released: every node within 25 % of the pull of its rest
    # position, and on average within 15 % (the free body's slowest, overdamped mode decays last).
    residual = np.linalg.norm(position - rest, axis=1)
    assert residual.max() < 0.25 * pull
    assert residual.mean() < 0.15 * pull


@pytest.mark.parametrize("name", ["paper-box", "liver", "stomach"])
def test_a_phantom_pulled_with_the_engine_dents_locally_and_settles_back_exactly(name):
    from organs.volume import pressure_body_force
    from tissue.simulation import Simulation

    organ = phantom(name)
    model = organ.model
    rest = model.node_rest_position
    surface_nodes = organ.render_vertex_node
    free = surface_nodes[~model.node_fixed[surface_nodes]]
    node = int(free[np.argmax(rest[free, 1])])  # the highest free surface node
    sim = Simulation(model, depth=6)
    pressure = None
    if organ.shell is not None and organ.shell.closed:
        pressure = pressure_body_force(organ)
        sim.set_body_force(pressure)
    drag = sim.add_drag(node, rest[node] + [0.0, 0.005, 0.0])
    for _ in range(6):
        sim.advance(1 / 30)
        if pressure is not None:  # stated bound: the contents keep the volume within 1 %
            volume = pressure.volume(sim.state.node_position)
            assert abs(volume - pressure.rest_volume) < 0.01 * pressure.rest_volume
    moved = np.linalg.norm(sim.state.node_position - rest, axis=1)
    assert moved[node] > 0.002
    assert np.count_nonzero(moved) <= sim.active_node_count < model.node_count
    sim.remove_contact(drag)
    for _ in range(600):
        sim.advance(1 / 30)
        if sim.is_settled:
            break
    assert sim.is_settled
    np.testing.assert_array_equal(sim.state.node_position, rest)
