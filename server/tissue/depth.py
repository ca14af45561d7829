"""Penetration depth policies, and the calibration that makes depth adaptive (docs/design.md §1,
Fig. 5).

The paper observes that displacement profiles at increasing depth stop changing visibly beyond
an optimum, and that the optimum grows with the force; so force → optimal depth can be
calibrated once per material and the depth chosen per force at run time: "model no more than a
scene needs".

Calibration (:func:`calibrate_depth`): for each force magnitude F, solve the static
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
from .model import Model
from .propagation import MAX_DEPTH, PropagationSearch
from .static import solve_static

#: Default calibration tolerance, m: 0.1 mm, under a pixel for an organ filling the screen.
CALIBRATION_TOLERANCE = 1e-4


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
    """

    forces: tuple[float, ...]
    depths: tuple[int, ...]
    tolerance: float = CALIBRATION_TOLERANCE
    curves: dict = field(default_factory=dict, compare=False, repr=False)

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
        return {
            "forces_n": list(self.forces),
            "depths": list(self.depths),
            "tolerance_m": self.tolerance,
        }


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
