"""tissue.stability: the bound's shape and the guard's budget."""

import math

from spectra import exact_omega2

from tissue import VISCOELASTIC, Material, box_lattice, top_centre_node
from tissue.contacts import Contacts
from tissue.stability import EnergyBudget, node_bounds, stable_time_step, stiffness_bounds

SHAPE = (6, 4, 6)


def test_stiffer_springs_and_explicit_drag_couplings_shorten_the_step():
    soft = box_lattice(SHAPE, neighbours=18)
    stiff = box_lattice(SHAPE, neighbours=18, material=Material(stiffness=(40, 40, 40)))
    assert stable_time_step(stiff) < 0.6 * stable_time_step(soft)
    contacts = Contacts(soft)
    contacts.add_drag(top_centre_node(SHAPE), [0, 0, 0], stiffness=1e4)
    coupled = contacts.kernel()
    for method in ("velocity_verlet", "propagation"):  # they take the coupling explicitly
        assert stable_time_step(soft, coupled, method) < stable_time_step(soft, None, method)
    # Symplectic Euler takes it implicitly (forces.implicit_coupling): the springs' step.
    assert stable_time_step(soft, coupled) == stable_time_step(soft)


def test_scalar_rows_bound_the_exact_omega_and_beat_the_block_bound():
    for neighbours in (6, 18, 26):
        model = box_lattice(SHAPE, neighbours=neighbours)
        rows = node_bounds(model)
        by_axis, _, _ = stiffness_bounds(model, rows=rows, by="axis")
        by_block, _, _ = stiffness_bounds(model, rows=rows, by="block")
        exact = exact_omega2(model)
        assert exact <= by_axis * (1 + 1e-9) and by_axis < by_block, neighbours
    # 6 neighbours: the rows are exact to the lattice's finite size (a checkerboard mode).
    model = box_lattice((10, 10, 10), neighbours=6)
    assert exact_omega2(model) > 0.95 * stiffness_bounds(model, by="axis")[0]


def test_maxwell_arm_counts_as_instantaneous_stiffness():
    elastic = box_lattice(SHAPE, neighbours=18)
    visco = box_lattice(SHAPE, neighbours=18, material=VISCOELASTIC)
    assert stable_time_step(visco) < stable_time_step(elastic)


def test_implicit_is_unconditional_and_undamped_explicit_has_no_stable_step():
    model = box_lattice(SHAPE, neighbours=6, node_damping=0.0)
    assert stable_time_step(model, method="implicit_euler") == math.inf
    assert stable_time_step(model, method="explicit_euler") == 0.0
    assert stable_time_step(model, method="propagation") < stable_time_step(model)


def test_budget_limits_growth_and_rejects_non_finite():
    budget = EnergyBudget()
    assert budget.accepts(1e30)  # no budget yet
    budget.reset(1.0, scale=0.5)
    assert budget.accepts(1.9) and not budget.accepts(2.5)
    assert not budget.accepts(math.nan) and not budget.accepts(math.inf)
    budget.reset(None)
    assert budget.accepts(1e30)


def test_heavy_damping_still_gives_a_positive_step():
    # −γ + √(γ² + 4ω²) cancelled to 0.0 for γ ≫ ω, and a room divided by the step (issue 16).
    model = box_lattice(SHAPE, material=Material(retardation_time=1e6))
    step = stable_time_step(model)
    assert 0.0 < step < stable_time_step(box_lattice(SHAPE))
