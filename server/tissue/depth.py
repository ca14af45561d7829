"""Penetration depth policies, and the calibration that makes depth adaptive (docs/design.md §1,
Fig. 5).

The paper observes that displacement profiles at increasing depth stop changing visibly beyond
an optimum, and that the optimum grows with the force; so force → optimal depth can be
calibrated once per material and the depth chosen per force at run time: "model no more than a
scene needs".

Two calibrations. By a field budget (:func:`depth_errors`, :meth:`DepthErrors.policy`; issue 23
item 1's metric): for each force F, the static equilibrium of the whole body and of the region
cut at depth n = 0, 1, 2, ..., and the field's relative L2 error of each depth against the
whole body; the policy takes the smallest depth within the budget. On a nearly linear body that
error hardly depends on F (the field scales with it), so a budget relative to each force's own
field gives every force the same depth: the policy is then a fixed depth found per body (figures
in docs/decisions/adaptive-depth.md). A budget over the largest force's field (an absolute
error across the room's range) does give small forces shallower regions.

By a layer's change (:func:`calibrate_depth`): for each force magnitude F, solve the static
equilibrium (tissue.static) of a push of F on the contact node with the region cut at depth n,
for n = 0, 1, 2, ...; the optimal depth is the smallest n whose displacement field differs from
the depth-(n+1) field by less than ``tolerance`` metres at every node. The tolerance is
absolute on purpose: a relative one would give every force the same depth on a linear body
(displacements scale with F), while what a trainee can see is an absolute displacement.

The tolerance bounds the change that one more layer makes, not the error left against the
whole body: the changes of further layers add up (measured on the 30×15×30 box by the
calibration study, docs/studies/: at 0.1 mm the chosen depths left up to 6.8 % error against
the full model, at 0.01 mm 0.7 %). Choose it for what a scene can show.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .contacts import Contacts, check_vector
from .errors import InvalidArgumentError, check_positive
from .model import Model, State
from .propagation import MAX_DEPTH, PropagationSearch
from .static import solve_static

#: Default calibration tolerance, m: 0.1 mm, under a pixel for an organ filling the screen.
CALIBRATION_TOLERANCE = 1e-4
#: Default field budget: the depth-n field's relative L2 error against the whole body's.
FIELD_BUDGET = 0.02
#: Deepest depth depth_errors solves when no shallower region holds every free node.
MAX_CALIBRATION_DEPTH = 60


class DepthPolicy:
    """Chooses the penetration depth (springs) of a contact from its force magnitude (N)."""

    def depth_for(self, force_magnitude: float) -> int:
        raise NotImplementedError


@dataclass(frozen=True)
class FixedDepth(DepthPolicy):
    """The same depth n for every force."""

    depth: int

    def __post_init__(self) -> None:
        if isinstance(self.depth, bool) or not isinstance(self.depth, int | np.integer):
            raise InvalidArgumentError("depth", self.depth, "an integer number of springs")
        if not 0 <= int(self.depth) <= MAX_DEPTH:
            raise InvalidArgumentError("depth", self.depth, f"an integer in [0, {MAX_DEPTH}]")

    def depth_for(self, force_magnitude: float) -> int:
        return int(self.depth)


@dataclass(frozen=True)
class AdaptiveDepth(DepthPolicy):
    """Depth from a calibration table: the depth of the smallest calibrated force >= |F|.

    Attributes:
        forces: (K,) ascending force magnitudes, N.
        depths: (K,) non-decreasing depths, springs.
        tolerance: m, the calibration's tolerance (for reports).
        budget: the field budget it was calibrated to (DepthErrors.policy), None if by
            tolerance.
    """

    forces: tuple[float, ...]
    depths: tuple[int, ...]
    tolerance: float = CALIBRATION_TOLERANCE
    curves: dict = field(default_factory=dict, compare=False, repr=False)
    # For reports only, as the curves: a checkpoint's settings key is the policy's repr.
    budget: float | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if len(self.forces) == 0 or len(self.forces) != len(self.depths):
            raise InvalidArgumentError(
                "depths", len(self.depths), f"one depth per force ({len(self.forces)})"
            )
        if np.any(np.diff(self.forces) <= 0):
            raise InvalidArgumentError("forces", self.forces, "strictly ascending magnitudes")
        for d in self.depths:
            FixedDepth(d)

    def depth_for(self, force_magnitude: float) -> int:
        index = int(np.searchsorted(np.asarray(self.forces), float(force_magnitude)))
        return int(self.depths[min(index, len(self.depths) - 1)])

    def as_dict(self) -> dict:
        saved = {
            "forces_n": list(self.forces),
            "depths": list(self.depths),
            "tolerance_m": self.tolerance,
        }
        return saved if self.budget is None else {**saved, "field_budget": self.budget}


def displacement_at_depth(
    model: Model, node: int, force: np.ndarray, depth: int, search: PropagationSearch | None = None
) -> np.ndarray:
    """(N, 3) m: static displacement under a push ``force`` (N) on ``node``, region cut at depth."""
    search = search or PropagationSearch(model)
    contacts = Contacts(model, max_force=max(1.0, 2.0 * float(np.linalg.norm(force))))
    contacts.add_push(node, force)
    region = search.search(np.array([node]), np.array([depth]))
    result = solve_static(model, contacts.kernel(), region.order)
    return result.state.node_position - model.node_rest_position


def optimal_depth(
    model: Model,
    node: int,
    force: np.ndarray,
    *,
    tolerance: float = CALIBRATION_TOLERANCE,
    max_depth: int = 30,
) -> tuple[int, list[float]]:
    """The smallest depth whose profile changes by < tolerance (m) when a layer is added.

    Returns (depth, changes) where changes[n] is max_i |u_n − u_(n+1)|, m, for the depths tried.
    If no depth up to max_depth qualifies, returns max_depth.
    """
    search = PropagationSearch(model)
    previous = displacement_at_depth(model, node, force, 0, search)
    changes: list[float] = []
    for depth in range(max_depth):
        deeper = displacement_at_depth(model, node, force, depth + 1, search)
        change = float(np.max(np.linalg.norm(deeper - previous, axis=1)))
        changes.append(change)
        if change < tolerance:
            return depth, changes
        previous = deeper
    return max_depth, changes


def calibrate_depth(
    model: Model,
    node: int,
    direction,
    forces,
    *,
    tolerance: float = CALIBRATION_TOLERANCE,
    max_depth: int = 30,
) -> AdaptiveDepth:
    """Calibrate force magnitude → optimal depth for pushes along ``direction`` on ``node``.

    Args:
        model: the body (its material is what is calibrated).
        node: a representative surface node.
        direction: the push direction (normalised here).
        forces: force magnitudes, N, ascending.
        tolerance: m, see the module docstring.
        max_depth: deepest depth tried, springs.
    """
    node = model.check_node("node", node)
    unit = check_vector("direction", direction)
    length = float(np.linalg.norm(unit))
    if length == 0.0:
        raise InvalidArgumentError("direction", unit.tolist(), "a non-zero vector")
    unit = unit / length
    magnitudes = [check_positive("forces", f) for f in forces]
    depths, curves = [], {}
    best = 0
    for magnitude in magnitudes:
        depth, changes = optimal_depth(
            model, node, magnitude * unit, tolerance=tolerance, max_depth=max_depth
        )
        best = max(best, depth)  # a larger force never needs a shallower region
        depths.append(best)
        curves[magnitude] = changes
    return AdaptiveDepth(tuple(magnitudes), tuple(depths), tolerance, curves)


def field_rel_l2(model: Model, u: np.ndarray, reference: np.ndarray) -> float:
    """√(Σ m_i |u_i − u*_i|² / Σ m_i |u*_i|²) over every node: the field's relative L2 error
    (studies.common.ErrorNorms' rel_l2); 0 for a zero reference."""
    mass = model.node_mass
    scale = float(np.sum(mass * np.sum(reference**2, axis=1)))
    if scale == 0.0:
        return 0.0
    return float(np.sqrt(np.sum(mass * np.sum((u - reference) ** 2, axis=1)) / scale))


@dataclass(frozen=True)
class DepthErrors:
    """The field error of every depth against the whole body, per force (:func:`depth_errors`).

    Attributes:
        forces: (K,) ascending force magnitudes, N.
        nodes: (D+1,) the region's node count at depth 0..D; depth D holds every free node.
        rel_l2: (K, D+1) the field's relative L2 error at each force and depth.
        field_norm: (K,) the whole body's mass-weighted field norm √(Σ m_i |u*_i|²), m·√kg.
        tip: (K, 3) the whole body's displacement at the loaded node, m.
        converged: (K, D+2) whether each static solve converged (the last column: the whole
            body's).
    """

    forces: tuple[float, ...]
    nodes: tuple[int, ...]
    rel_l2: np.ndarray
    field_norm: np.ndarray
    tip: np.ndarray
    converged: np.ndarray

    def policy(self, budget: float = FIELD_BUDGET, *, over_largest: bool = False) -> AdaptiveDepth:
        """Each force's smallest depth within ``budget`` (a fraction); a larger force never
        gets a shallower one. ``over_largest``: the error is the L2 over the largest force's
        field, not the force's own (an absolute budget across the range of forces)."""
        budget = check_positive("budget", budget)
        errors = self.rel_l2
        if over_largest:
            errors = errors * (self.field_norm / self.field_norm[-1])[:, None]
        last = len(self.nodes) - 1  # the deepest depth studied, if none is within the budget
        depths = [next((d for d, e in enumerate(row) if e <= budget), last) for row in errors]
        return AdaptiveDepth(
            self.forces, tuple(int(d) for d in np.maximum.accumulate(depths)), budget=budget
        )


def depth_errors(
    model: Model,
    node: int,
    direction,
    forces,
    *,
    max_depth: int = MAX_CALIBRATION_DEPTH,
    search: PropagationSearch | None = None,
) -> DepthErrors:
    """:class:`DepthErrors` of pushes of ``forces`` (N, ascending) along ``direction`` on
    ``node``, depths 0 up to the first that holds every free node (at most ``max_depth``,
    where the error left is what it is)."""
    node = model.check_node("node", node)
    unit = check_vector("direction", direction)
    if float(np.linalg.norm(unit)) == 0.0:
        raise InvalidArgumentError("direction", unit.tolist(), "a non-zero vector")
    unit = unit / float(np.linalg.norm(unit))
    magnitudes = tuple(check_positive("forces", f) for f in forces)
    if len(magnitudes) == 0 or np.any(np.diff(magnitudes) <= 0):
        raise InvalidArgumentError("forces", magnitudes, "strictly ascending magnitudes")
    search = search or PropagationSearch(model)
    regions = []
    for depth in range(max_depth + 1):
        regions.append(search.search(np.array([node]), np.array([depth])).order)
        if regions[-1].size >= model.free_nodes.size:
            break
    rows, norms, tips, converged = [], [], [], []
    for magnitude in magnitudes:
        whole = _push(model, node, magnitude * unit, None, None)
        reference = whole.state.node_position - model.node_rest_position
        row, solved, u = [], [], None
        for nodes in regions:
            result = _push(model, node, magnitude * unit, nodes, u)
            u = result.state.node_position - model.node_rest_position
            row.append(field_rel_l2(model, u, reference))
            solved.append(result.converged)
        rows.append(row)
        norms.append(float(np.sqrt(np.sum(model.node_mass * np.sum(reference**2, axis=1)))))
        tips.append(reference[node])
        converged.append([*solved, whole.converged])
    return DepthErrors(
        magnitudes,
        tuple(int(r.size) for r in regions),
        np.array(rows),
        np.array(norms),
        np.array(tips),
        np.array(converged),
    )


def _push(model: Model, node: int, force: np.ndarray, nodes, guess):
    """The static push of ``force`` on ``node`` over ``nodes`` (None: the whole free body),
    Newton started from the displacement ``guess`` (the depth before: half the iterations)."""
    contacts = Contacts(model, max_force=max(1.0, 2.0 * float(np.linalg.norm(force))))
    contacts.add_push(node, force)
    initial = None
    if guess is not None:
        initial = State.at_rest(model)
        initial.node_position[nodes] += guess[nodes]
    return solve_static(model, contacts.kernel(), nodes, initial=initial)
