"""The volume term: the bulk stiffness a spring lattice lacks (issue 23 item 3).

A pair-spring lattice obeys the Cauchy relation (λ = μ, ν = 1/4), so it cannot keep its volume
the way nearly incompressible tissue does. The volume term adds, per volume element e (a set of
tetrahedra: one tet of a tet mesh, or the six Kuhn tets of a lattice cell), the energy

    W_e = ½ κ_e V0_e (ΔV_e / V0_e)²,   ΔV_e = V_e − V0_e,   V_e = Σ_{tets t ∈ e} V_t,

and the force on node i −κ_e (ΔV_e / V0_e) ∂V_e/∂x_i. Under a uniform strain ε, ΔV/V0 = tr ε to
first order, so the term adds κ to the Lamé λ and nothing to μ: a lattice whose springs give
λ_s = μ_s = μ reaches any ν >= 1/4 with κ = λ − μ (tissue.materials.Material). A lattice cell
is one element, not six: one volume constraint per cell (about one node) avoids the locking of
one constraint per tet at ν → ½ (docs/decisions/lattice-volume-term.md).

Its elements and their geometry are here; the kernels that evaluate it where the body steps
are in tissue.volume_kernels. A model without elements (``Model.volume`` None, the default)
runs no volume arithmetic, so its results are bit for bit unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from itertools import permutations

import numpy as np

from .errors import InvalidArgumentError, InvalidMeshError

#: The six Kuhn tetrahedra of a unit cell, as corner offsets (dx, dy, dz): each a path from
#: (0, 0, 0) to (1, 1, 1) along the axes. Neighbouring cells split their shared face along the
#: same diagonal, so the tets tile the box without gaps or overlaps.
KUHN_TETS = tuple(
    (
        (0, 0, 0),
        tuple(int(a == p[0]) for a in range(3)),
        tuple(int(a in (p[0], p[1])) for a in range(3)),
        (1, 1, 1),
    )
    for p in permutations(range(3))
)
#: Elements per cell: "cell" (one element of six tets) or "tet" (each tet its own element).
GROUPINGS = ("cell", "tet")


@dataclass(frozen=True, eq=False)
class VolumeElements:
    """Volume elements as the kernels read them (module docstring).

    Attributes:
        tet_node: (T, 4) int32, each tet's corners, positively oriented at rest.
        tet_offset: (E + 1,) int64, element e's tets are tet_offset[e] .. tet_offset[e + 1] − 1.
        rest_volume: (E,) float64, V0_e, m³ (> 0).
        modulus: (E,) float64, κ_e, Pa (>= 0).
        node_share: (E,) float64, 1 / the element's node count (each node's share of W_e).
        free_share: (E,) float64, the element's free nodes over its nodes (the share of W_e
            the kernels count, as springs count half per free end).
        min_node: (E,) int64, each element's smallest node; elements are sorted by it.
        reach: int, the largest node index difference within one element.
        node_offset, node_element: CSR from each node to the elements it belongs to.
        cell_node: (E, 8) int32, each element's corners (dx·4 + dy·2 + dz) when every element
            is a lattice cell of the Kuhn tets (the kernels' cell path), else (0, 8).
    """

    tet_node: np.ndarray
    tet_offset: np.ndarray
    rest_volume: np.ndarray
    modulus: np.ndarray
    node_share: np.ndarray
    free_share: np.ndarray
    min_node: np.ndarray
    reach: int
    node_offset: np.ndarray
    node_element: np.ndarray
    cell_node: np.ndarray = field(default_factory=lambda: np.zeros((0, 8), np.int32))

    @property
    def element_count(self) -> int:
        return int(self.rest_volume.size)

    @property
    def is_active(self) -> bool:
        return bool(np.any(self.modulus > 0.0))


def tet_volumes(position: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """(T,) signed volumes, m³, of ``tets`` (T, 4) at ``position`` (N, 3)."""
    a, b, c, d = (position[tets[:, q]] for q in range(4))
    return np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)) / 6.0


def volume_elements(
    rest_position: np.ndarray,
    tets: np.ndarray,
    tet_element: np.ndarray,
    modulus: float | np.ndarray,
    node_fixed: np.ndarray,
) -> VolumeElements:
    """Elements from ``tets`` (T, 4) grouped by ``tet_element`` (T,), with κ ``modulus`` (Pa,
    scalar or per element). Tets are reoriented to positive volume; a degenerate tet raises."""
    tets = np.array(tets, np.int64).reshape(-1, 4)
    node_count = rest_position.shape[0]
    if tets.size and (tets.min() < 0 or tets.max() >= node_count):
        raise InvalidMeshError(f"tets: node indices must lie in [0, {node_count})")
    volume = tet_volumes(rest_position, tets)
    scale = np.abs(volume).max() if volume.size else 1.0
    flat = np.flatnonzero(np.abs(volume) <= 1e-9 * scale)
    if flat.size:
        raise InvalidMeshError(f"tets: tet {int(flat[0])} has no volume at rest")
    tets[volume < 0] = tets[volume < 0][:, [0, 2, 1, 3]]
    element = np.asarray(tet_element, np.int64)
    element_count = int(element.max()) + 1 if element.size else 0
    low = np.full(element_count, node_count, np.int64)
    high = np.zeros(element_count, np.int64)
    np.minimum.at(low, element, tets.min(axis=1))
    np.maximum.at(high, element, tets.max(axis=1))
    order = np.argsort(low, kind="stable")  # elements by smallest node (tissue.bands' blocks)
    rank = np.empty(element_count, np.int64)
    rank[order] = np.arange(element_count)
    element = rank[element]
    by_element = np.argsort(element, kind="stable")
    tets, element = tets[by_element], element[by_element]
    tet_offset = np.searchsorted(element, np.arange(element_count + 1)).astype(np.int64)
    rest_volume = np.bincount(element, np.abs(volume[by_element]), element_count)
    kappa = np.broadcast_to(np.asarray(modulus, np.float64), (element_count,))
    if np.any(~np.isfinite(kappa)) or np.any(kappa < 0.0):
        raise InvalidArgumentError("modulus", modulus, "volume moduli >= 0, Pa")
    # np.unique's rows (axis=0) as one int64 key each, in the same (element, node) order: a
    # row sort holds the interpreter lock for seconds on a 64³ body, an int64 sort does not;
    # nor np.unique of them, which numpy ≥ 2.3 finds with a hash table holding the lock (a
    # material change's stall of the event loop: docs/performance/abuse.md, session 33).
    keys = np.sort(np.repeat(element, 4) * node_count + tets.ravel())
    keys = keys[np.concatenate([keys[:1] == keys[:1], keys[1:] != keys[:-1]])]
    pairs = np.stack([keys // node_count, keys % node_count], axis=1)
    nodes_per = np.bincount(pairs[:, 0], minlength=element_count)
    free_per = np.bincount(pairs[:, 0], ~node_fixed[pairs[:, 1]], element_count)
    by_node = np.argsort(pairs[:, 1], kind="stable")
    node_offset = np.searchsorted(pairs[by_node, 1], np.arange(node_count + 1)).astype(np.int64)
    return VolumeElements(
        tet_node=np.ascontiguousarray(tets, np.int32),
        tet_offset=tet_offset,
        rest_volume=rest_volume,
        modulus=np.array(kappa),
        node_share=1.0 / np.maximum(nodes_per, 1),
        free_share=free_per / np.maximum(nodes_per, 1),
        min_node=low[order],
        reach=int((high - low).max()) if element_count else 0,
        node_offset=node_offset,
        node_element=np.ascontiguousarray(pairs[by_node, 0], np.int64),
    )


def lattice_tets(shape) -> tuple[np.ndarray, np.ndarray]:
    """The Kuhn tets of every cell of a box lattice of ``shape`` (tissue.lattice numbering):
    ((T, 4) node indices, (T,) the cell of each)."""
    nx, ny, nz = (int(n) for n in shape)
    cx, cy, cz = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), np.arange(nz - 1), indexing="ij")
    cell_corner = np.stack([cx.ravel(), cy.ravel(), cz.ravel()], axis=1)
    tets = []
    for corners in KUHN_TETS:
        grid = cell_corner[:, None, :] + np.array(corners)[None, :, :]
        tets.append((grid[..., 0] * ny + grid[..., 1]) * nz + grid[..., 2])
    tet = np.stack(tets, axis=1).reshape(-1, 4)
    cell = np.repeat(np.arange(cell_corner.shape[0]), len(KUHN_TETS))
    return tet, cell


def lattice_volume(model, modulus: float, grouping: str = "cell") -> VolumeElements:
    """The volume elements of a box lattice model (its ``lattice_shape`` metadata)."""
    if grouping not in GROUPINGS:
        raise InvalidArgumentError("grouping", grouping, " or ".join(GROUPINGS))
    shape = model.metadata.get("lattice_shape")
    if shape is None:
        raise InvalidArgumentError("model", model.name, "a box lattice (tissue.lattice)")
    tets, cell = lattice_tets(shape)
    element = cell if grouping == "cell" else np.arange(cell.size)
    volume = volume_elements(model.node_rest_position, tets, element, modulus, model.node_fixed)
    if grouping == "tet":
        return volume
    ny, nz = int(shape[1]), int(shape[2])
    corner = np.array(
        [dx * ny * nz + dy * nz + dz for dx in (0, 1) for dy in (0, 1) for dz in (0, 1)]
    )
    # Cells keep their order (their smallest node, corner 0, grows with the cell index).
    cell_node = (tets[:: len(KUHN_TETS), 0][:, None] + corner[None, :]).astype(np.int32)
    assert np.array_equal(cell_node[:, 0], volume.min_node)
    return replace(volume, cell_node=cell_node)


def with_volume(model, volume: VolumeElements | None):
    """A copy of ``model`` with ``volume`` (None: none), its metadata its own."""
    return replace(model, volume=volume, metadata=dict(model.metadata))


def element_gradients(position: np.ndarray, volume: VolumeElements):
    """(E,) volumes, m³, and (T, 4, 3) ∂V_t/∂x of each tet's corners, m², at ``position``."""
    tets = volume.tet_node
    a, b, c, d = (position[tets[:, q]] for q in range(4))
    gb = np.cross(c - a, d - a) / 6.0
    gc = np.cross(d - a, b - a) / 6.0
    gd = np.cross(b - a, c - a) / 6.0
    gradient = np.stack([-(gb + gc + gd), gb, gc, gd], axis=1)
    tet_volume = np.einsum("ij,ij->i", b - a, gb)
    element = np.repeat(np.arange(volume.element_count), np.diff(volume.tet_offset))
    return np.bincount(element, tet_volume, volume.element_count), gradient, element


def volume_change(model, position: np.ndarray) -> float:
    """The body's relative volume change Σ ΔV / Σ V0 at ``position`` over its lattice cells
    (or its volume elements), dimensionless."""
    volume = model.volume if model.volume is not None else lattice_volume(model, 0.0)
    total = float(tet_volumes(position, volume.tet_node).sum())
    rest = float(volume.rest_volume.sum())
    return total / rest - 1.0


def spring_cell_share(model) -> np.ndarray:
    """(S,) each spring's share of the cells it could border on a box lattice: the cells that
    hold it over the most an interior spring of its direction has (1 inside, ½ on a face,
    ¼ on an edge for an axis spring)."""
    shape = np.asarray(model.metadata["lattice_shape"], np.int64)
    ny, nz = int(shape[1]), int(shape[2])
    index = model.spring_node.astype(np.int64)
    grid = np.stack([index // (ny * nz), (index // nz) % ny, index % nz], axis=-1)  # (S, 2, 3)
    low = grid.min(axis=1)
    same = grid[:, 0, :] == grid[:, 1, :]
    # Along an axis where both ends agree, the cells at low − 1 and low hold it; else low.
    holding = np.where(
        same, (low >= 1).astype(np.int64) + (low <= shape - 2), (low <= shape - 2).astype(np.int64)
    )
    return holding.prod(axis=1) / np.where(same, 2, 1).prod(axis=1)


def continuum_springs(model, material) -> tuple[np.ndarray, VolumeElements | None]:
    """The springs' stiffness (S,) N/m and the volume elements that give ``model`` the
    material's (E, ν) (tissue.materials.Material). On the 18-neighbour box lattice k = μh ×
    cell share (λ_s = μ_s = k/h) and κ = λ − μ per cell (docs/decisions/lattice-volume-term.md);
    a model that carries its own rule (metadata ``continuum_rule``: a solid organ's,
    organs.continuum; docs/decisions/mesh-continuum.md) gets that rule's."""
    rule = model.metadata.get("continuum_rule")
    if rule is not None:
        return rule.springs(model, material)  # type: ignore[no-any-return]
    if model.metadata.get("neighbours") != 18 or "spacing" not in model.metadata:
        given = f"E {material.young_modulus:g} Pa, nu {material.poisson_ratio:g}"
        raise InvalidArgumentError(
            "material", given,
            "springs by stiffness: (E, nu) is calibrated on the 18-neighbour box lattice and on "
            "solid (tetrahedral) organs only",
        )  # fmt: skip
    spacing = float(model.metadata["spacing"])
    stiffness = material.shear_modulus * spacing * spring_cell_share(model)
    kappa = material.volume_modulus
    return stiffness, (lattice_volume(model, kappa) if kappa > 0.0 else None)


def unique_inverse(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(key, return_inverse=True)`` of a 1-D integer ``key``: the same arrays, by
    steps that release the interpreter lock. np.unique's own counts a bool mask, which holds
    it, on a thread preparing a material change: the event loop waits (docs/performance/
    abuse.md, session 33)."""
    order = np.argsort(key)
    ordered = key[order]
    starts = np.empty(key.size, bool)  # where a new value starts, in sorted order
    starts[:1] = True
    np.not_equal(ordered[1:], ordered[:-1], out=starts[1:])
    inverse = np.empty(key.size, np.intp)
    inverse[order] = np.cumsum(starts.astype(np.intp)) - 1
    return ordered[starts], inverse


def element_node_gradients(position: np.ndarray, volume: VolumeElements):
    """Per (element, node) pair: (P,) element, (P,) node, (P, 3) ∂V_e/∂x_node, m², at
    ``position`` (the tets' corner gradients summed within each element)."""
    _, gradient, tet_element = element_gradients(position, volume)
    element = np.repeat(tet_element, 4)
    node = volume.tet_node.ravel().astype(np.int64)
    key = element * position.shape[0] + node
    unique, inverse = unique_inverse(key)
    summed = np.zeros((unique.size, 3))
    np.add.at(summed, inverse, gradient.reshape(-1, 3))
    return unique // position.shape[0], unique % position.shape[0], summed


def subset_node_gradients(position: np.ndarray, volume: VolumeElements, elements: np.ndarray):
    """:func:`element_node_gradients` over ``elements`` only (E', sorted): (P,) pair offsets
    per element (E' + 1,), (P,) node, (P, 3) ∂V_e/∂x_node, m², pairs grouped by element."""
    elements = np.asarray(elements, np.int64)
    first, count = volume.tet_offset[elements], np.diff(volume.tet_offset)[elements]
    start = np.cumsum(count) - count
    tet = np.repeat(first - start, count) + np.arange(int(count.sum()))
    tets = volume.tet_node[tet]
    a, b, c, d = (position[tets[:, q]] for q in range(4))
    gb, gc, gd = np.cross(c - a, d - a), np.cross(d - a, b - a), np.cross(b - a, c - a)
    gradient = np.stack([-(gb + gc + gd), gb, gc, gd], axis=1) / 6.0
    label = np.repeat(np.repeat(np.arange(elements.size), count), 4)
    key = label * position.shape[0] + tets.ravel().astype(np.int64)
    unique, inverse = unique_inverse(key)
    summed = np.zeros((unique.size, 3))
    np.add.at(summed, inverse, gradient.reshape(-1, 3))
    offset = np.searchsorted(unique // position.shape[0], np.arange(elements.size + 1))
    return offset.astype(np.int64), unique % position.shape[0], summed


def volume_rows(model) -> tuple[np.ndarray, np.ndarray]:
    """The volume term's Gershgorin rows at rest (tissue.stability): its Hessian there is
    (κ/V0)·g gᵀ per element, g = ∂V/∂x, so node i's block rows sum to Σ_e (κ/V0)|g_i|·Σ_j|g_j|
    and its scalar row along axis a to Σ_e (κ/V0)|g_ia|·Σ_j‖g_j‖₁: ((N,) block, (N, 3) axis),
    N/m. Zeros without an active volume term."""
    block = np.zeros(model.node_count)
    axis = np.zeros((model.node_count, 3))
    volume = model.volume
    if volume is None or not volume.is_active:
        return block, axis
    element, node, gradient = element_node_gradients(model.node_rest_position, volume)
    weight = (volume.modulus / volume.rest_volume)[element]
    norm = np.linalg.norm(gradient, axis=1)
    norm1 = np.abs(gradient).sum(axis=1)
    total = np.bincount(element, norm, volume.element_count)[element]
    total1 = np.bincount(element, norm1, volume.element_count)[element]
    block += np.bincount(node, weight * norm * total, model.node_count)
    for a in range(3):
        axis[:, a] += np.bincount(node, weight * np.abs(gradient[:, a]) * total1, model.node_count)
    return block, axis


def volume_reach(model) -> int:
    """The largest node index difference within an active element (0 without the term)."""
    volume = model.volume
    return volume.reach if volume is not None and volume.is_active else 0
