"""tissue.statehash: the digest changes with what changes the future, and only then."""

from tissue import Material, box_lattice, top_centre_node
from tissue.simulation import Simulation


def test_the_hash_sees_what_changes_the_future():
    model = box_lattice((8, 5, 8), neighbours=18)
    sim = Simulation(model, depth=3)
    top = top_centre_node((8, 5, 8))
    drag = sim.add_drag(top, model.node_rest_position[top] + [0.0, 0.002, 0.0])
    sim.advance_ticks(3, 1e-3)
    seen = {sim.state_hash()}
    assert sim.state_hash() in seen  # reading it changes nothing
    sim.move_drag(drag, model.node_rest_position[top] + [0.0, 0.0021, 0.0])
    seen.add(sim.state_hash())
    sim.set_material(Material(stiffness=(12.0, 12.0, 12.0)))
    seen.add(sim.state_hash())
    sim.advance_ticks(1, 1e-3)
    seen.add(sim.state_hash())
    assert len(seen) == 4


def test_equal_simulations_have_equal_hashes_and_a_reset_forgets_the_past():
    model = box_lattice((8, 5, 8), neighbours=18)
    top = top_centre_node((8, 5, 8))
    one, two = Simulation(model, depth=3), Simulation(model, depth=3)
    assert one.state_hash() == two.state_hash()
    one.add_drag(top, model.node_rest_position[top] + [0.0, 0.002, 0.0])
    one.advance_ticks(5, 1e-3)
    one.reset()
    two.add_drag(top, model.node_rest_position[top])  # the same next contact id as one's
    two.reset()
    assert one.state_hash() == two.state_hash()
