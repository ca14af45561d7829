"""The indentation problem on the continuum: a block pressed by a tool's square patch.

The block is the lattice box of ``softroom study continuum`` as a continuum: the box of
``shape`` nodes at ``SPACING`` (bottom face clamped), a dead downward traction over the
square of PATCH_CELLS × PATCH_CELLS lattice cells centred on the top face (the cells around
the lattice's 3×3 loaded nodes: each node's share of the surface). Only a quarter is meshed
(the load and the block are symmetric about x = 0 and z = 0): u_x = 0 on x = 0, u_z = 0 on
z = 0. The mesh is a tensor grid of tetrahedra graded towards the patch: ``cells`` cells across
the patch's half-width, each further cell ``growth`` times larger (:func:`graded_axis`).

The profile is u_y on the top face's centre line (z = 0) and down the vertical line under the
patch centre, at the lattice's node positions: the refinement study refines until it changes by
less than PROFILE_TOLERANCE of its peak (docs/studies/README.md, "The continuum
reference").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .continuum import PHASES, Elastic, MixedElasticity, Solution, prolong

SPACING = 0.004
#: The patch's side in lattice cells (3: the 3×3 loaded nodes' share of the top face).
PATCH_CELLS = 3
#: The refinement stops when the profile changes by less than this fraction of its peak.
PROFILE_TOLERANCE = 0.005


@dataclass(frozen=True)
class Block:
    """The lattice box of ``shape`` nodes as a quarter continuum (module docstring), m."""

    shape: tuple[int, int, int]
    spacing: float = SPACING

    def __post_init__(self) -> None:
        nx, ny, nz = self.shape
        if nx != nz or nx % 2 == 0 or nx < PATCH_CELLS + 2 or ny < 2:
            raise ValueError(f"shape: expected (n, m, n) with odd n >= 5, m >= 2, got {self.shape}")

    @property
    def half_width(self) -> float:
        return (self.shape[0] - 1) / 2 * self.spacing

    @property
    def height(self) -> float:
        return (self.shape[1] - 1) * self.spacing

    @property
    def patch_half(self) -> float:
        return PATCH_CELLS / 2 * self.spacing

    def lattice_points(self) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) m: every lattice node in quarter coordinates (|x − centre|, y, |z − centre|),
        lattice order; and (N, 3) the sign that maps the quarter's u back to the node."""
        nx, ny, nz = self.shape
        grid = np.stack(
            np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), axis=-1
        ).reshape(-1, 3)
        offset = (grid - np.array([nx // 2, 0, nz // 2])) * self.spacing
        sign = np.where(offset < 0.0, -1.0, 1.0)
        sign[:, 1] = 1.0
        return np.abs(offset), sign

    def quarter_nodes(self) -> np.ndarray:
        """(Q,) int: the lattice nodes with x, z at or past the centre, lattice order."""
        nx, ny, nz = self.shape
        grid = np.arange(nx * ny * nz).reshape(nx, ny, nz)
        return grid[nx // 2 :, :, nz // 2 :].ravel()

    def mirror(self) -> tuple[np.ndarray, np.ndarray]:
        """(N,) each node's position in :meth:`quarter_nodes`, and (N, 3) its sign."""
        nx, ny, nz = self.shape
        ix, iy, iz = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
        qx, qz = np.abs(ix - nx // 2), np.abs(iz - nz // 2)
        partner = (qx * ny + iy) * (nz // 2 + 1) + qz
        return partner.ravel(), self.lattice_points()[1]

    def profile_points(self) -> np.ndarray:
        """(P, 3) m: the top centre line (x outward) then the line down under the patch."""
        nx, ny, _ = self.shape
        top = [(ix * self.spacing, self.height, 0.0) for ix in range(nx // 2 + 1)]
        down = [(0.0, iy * self.spacing, 0.0) for iy in range(ny - 1, -1, -1)]
        return np.array(top + down)


def graded_axis(length: float, patch: float, cells: int, growth: float) -> np.ndarray:
    """Points 0 … ``length``: ``cells`` equal cells over [0, patch], then each cell ``growth``
    times the last (the final one absorbs the remainder, or merges if under half a cell)."""
    if cells < 1 or growth < 1.0 or not 0.0 < patch < length:
        raise ValueError(f"graded_axis: bad cells={cells}, growth={growth}, patch={patch}")
    points = list(np.linspace(0.0, patch, cells + 1))
    step = patch / cells
    while points[-1] < length:
        step *= growth
        points.append(min(points[-1] + step, length))
    if len(points) > cells + 2 and points[-1] - points[-2] < 0.5 * step:
        points.pop(-2)
    return np.array(points)


def quarter_mesh(block: Block, cells: int, growth: float):
    """The graded tetrahedral quarter mesh (module docstring)."""
    from skfem import MeshTet

    across = graded_axis(block.half_width, block.patch_half, cells, growth)
    depth = graded_axis(block.height, block.patch_half, cells, growth)
    return MeshTet.init_tensor(across, block.height - depth[::-1], across)


@dataclass
class Indentation:
    """One solve of the indentation problem and what the studies read from it."""

    solution: Solution
    unknowns: int
    newton_iterations: int
    #: MINRES iterations of each linear solve (empty for a direct solve).
    minres_iterations: list[int]
    #: Wall seconds per phase (studies.continuum.PHASES).
    seconds: dict[str, float]

    def profile(self, block: Block) -> np.ndarray:
        """(P,) m: u_y at :meth:`Block.profile_points`."""
        return self.solution.displacement_at(block.profile_points())[:, 1]

    def lattice_field(self, block: Block) -> np.ndarray:
        """(N, 3) m: the displacement at every lattice node (the quarter mirrored)."""
        points, sign = block.lattice_points()
        return self.solution.displacement_at(points) * sign


def indent(
    block: Block,
    material: Elastic,
    force: float,
    *,
    law: str,
    cells: int,
    growth: float,
    steps: int = 4,
    solver: str = "direct",
    start: Solution | None = None,
) -> Indentation:
    """Solve the block under a total downward ``force`` (N) on the whole patch: from rest over
    ``steps`` load steps, or from ``start`` (a solution on another mesh, prolonged) at once."""
    mesh = quarter_mesh(block, cells, growth)
    problem = MixedElasticity(mesh, material)
    tiny = 1e-9 * block.spacing
    fixed = np.concatenate(
        [
            problem.dofs(lambda x: x[1] < tiny),
            problem.dofs(lambda x: x[0] < tiny, (0,)),
            problem.dofs(lambda x: x[2] < tiny, (2,)),
        ]
    )
    edge = block.patch_half + tiny
    patch = mesh.facets_satisfying(
        lambda x: (x[1] > block.height - tiny) & (x[0] < edge) & (x[2] < edge),
        boundaries_only=True,
    )
    pressure = force / (2.0 * block.patch_half) ** 2
    load = problem.traction_load(patch, np.array([0.0, -pressure, 0.0]))
    initial = None if start is None else prolong(start, problem)
    solution = problem.solve(
        load,
        np.unique(fixed),
        law=law,
        steps=steps if start is None else 1,
        solver=solver,
        start=initial,
    )
    seconds = {phase: problem.seconds[phase] for phase in PHASES}
    return Indentation(
        solution, problem.size, solution.newton_iterations, problem.minres_iterations, seconds
    )
