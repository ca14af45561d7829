"""The neo-Hookean displacement tangent (studies.continuum) assembled over all elements at once.

scikit-fem evaluates a bilinear form once per pair of local basis functions (900 pairs for the
vector P2 tetrahedron), each on every element, which made this block most of a Newton step's
time (docs/studies/continuum.md, "The refinement study"). A vector basis function is one scalar
function φ_n along one axis e_c, so the form μ ∇δu : ∇v + (μ − p) (F⁻ᵀ ∇δuᵀ F⁻ᵀ) : ∇v reduces,
for the test function (n, c) and the trial function (m, d), to

    μ δ_cd ∇φ_n · ∇φ_m + (μ − p) (F⁻ᵀ ∇φ_m)_c (F⁻ᵀ ∇φ_n)_d,

summed here over quadrature points for every element at once, into a sparsity pattern found
once per mesh.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse

DIM = 3


class DisplacementTangent:
    """The form above on ``basis_u`` (skfem's vector P2 basis): call it with F⁻ᵀ (3, 3, E, Q)
    and the pressure (E, Q) at the quadrature points for the (N_u, N_u) CSR matrix."""

    def __init__(self, basis_u) -> None:
        self.size = basis_u.N
        self.functions = basis_u.Nbfun
        scalars = self.functions // DIM
        # local function 3n + c is the scalar function n along axis c (skfem's ElementVector)
        self.gradients = np.stack([basis_u.basis[DIM * n][0].grad[0] for n in range(scalars)])
        self.weight = np.asarray(basis_u.dx)
        dofs = basis_u.element_dofs.T.astype(np.int64)  # (E, local)
        keys = (dofs[:, :, None] * self.size + dofs[:, None, :]).ravel()
        unique, self.position = np.unique(keys, return_inverse=True)
        rows = unique // self.size
        self.indices = (unique % self.size).astype(np.int32)
        self.indptr = np.searchsorted(rows, np.arange(self.size + 1)).astype(np.int32)

    def __call__(self, inverse_t: np.ndarray, mu: float, pressure: np.ndarray):
        elements, quadrature = self.weight.shape
        gradients, n = self.gradients, self.functions
        turned = np.einsum("ijeq,njeq->enqi", inverse_t, gradients)  # (E, scalar, Q, axis)
        shear = mu * np.einsum("njeq,mjeq,eq->enm", gradients, gradients, self.weight)
        stretched = (turned * ((mu - pressure) * self.weight)[:, None, :, None]).transpose(
            0, 1, 3, 2
        )  # (E, m, c, Q)
        # local[e, (m, c), (n, d)] = Σ_q w (F⁻ᵀ∇φ_m)_c (F⁻ᵀ∇φ_n)_d
        local = np.matmul(
            stretched.reshape(elements, n, quadrature),
            turned.transpose(0, 1, 3, 2).reshape(elements, n, quadrature).transpose(0, 2, 1),
        ).reshape(elements, n // DIM, DIM, n // DIM, DIM)
        # reorder to rows (n, c), columns (m, d): the entry (F⁻ᵀ∇φ_m)_c (F⁻ᵀ∇φ_n)_d
        local = local.transpose(0, 3, 2, 1, 4)
        for axis in range(DIM):
            local[:, :, axis, :, axis] += shear
        data = np.bincount(self.position, weights=local.ravel(), minlength=len(self.indices))
        return scipy.sparse.csr_matrix(
            (data, self.indices, self.indptr), shape=(self.size, self.size)
        )
