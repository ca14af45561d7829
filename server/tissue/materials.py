"""Materials: how a spring's force depends on its extension and its history.

A :class:`Material` is geometry-free. Applied to a model (:func:`tissue.builder.apply_material`),
each spring s of unit rest direction u and weight w_s gets

    k_s  = w_s · (kx·ux² + ky·uy² + kz·uz²)            long-term stiffness, N/m
    c_s  = k_s · retardation_time                       Kelvin–Voigt dashpot, N·s/m
    k1_s = k_s · relaxation_ratio                       Maxwell arm (standard linear solid), N/m
    τ_s  = relaxation_time                              its time constant, s
    β_s  = stiffening                                   cubic stiffening, dimensionless

The direction rule gives an axis spring exactly its axis stiffness, so the paper's transversely
isotropic material (ky = 1, kx = kz = 10, Fig. 3) is ``Material(stiffness=(10, 1, 10))``; for a
diagonal spring it interpolates by the squared direction cosines, which is the stiffness of an
orthotropic continuum along that direction to first order. The weight w is 1 on a lattice and
comes from the element geometry on meshes.

Viscoelastic models (docs/design.md §1, Fig. 4):
* Kelvin–Voigt: f = k·e + c·ė. Creeps towards k·e = F with retardation time c/k; no relaxation.
* Standard linear solid (Zener): f = k·e + q, with the Maxwell arm q' = k1·ė − q/τ. Under a step
  strain the force relaxes from (k + k1)·e to k·e; under a step force the strain creeps from
  F/(k + k1) to F/k; cyclic loading traces a hysteresis loop. Integrated exactly for a strain
  rate constant over the step (see :func:`tissue.forces.update_relaxation`).
* Stiffening: f = k·e·(1 + β·(e/l)²): soft tissue stiffens as it stretches (J-shaped curve).
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import InvalidArgumentError, check_non_negative, check_positive


@dataclass(frozen=True)
class Material:
    """Spring material, geometry-free. See the module docstring for how it maps to springs.

    What it cannot express: a lattice of central pair springs obeys the Cauchy relation
    C12 = C44, so an isotropic one has Poisson's ratio ν = 1/4 whatever the stiffness, and
    nearly incompressible tissue (ν 0.45–0.499) cannot be modelled by a Material
    (docs/studies/README.md, "Against the continuum"). ``stiffness`` is the springs' along
    each axis, not the body's Young's modulus along it: on the 18-neighbour lattice the face
    diagonals mix the axes, so ``Material(stiffness=(10, 1, 10))`` gives E_y/E_x = 0.50, not
    the 0.1 it asks for, and the x–z plane is 1.18× stiffer at 45° (issue 23's audit).

    Attributes:
        stiffness: (kx, ky, kz), N/m. Stiffness of a unit-weight spring along each axis.
        retardation_time: s, >= 0. Kelvin–Voigt dashpot c = k · retardation_time.
        relaxation_ratio: dimensionless, >= 0. Maxwell arm stiffness k1 = k · relaxation_ratio.
        relaxation_time: s, > 0. Maxwell arm time constant τ.
        stiffening: dimensionless, >= 0. Cubic stiffening β.
    """

    stiffness: tuple[float, float, float] = (10.0, 10.0, 10.0)
    retardation_time: float = 0.0
    relaxation_ratio: float = 0.0
    relaxation_time: float = 0.1
    stiffening: float = 0.0

    def __post_init__(self) -> None:
        if len(self.stiffness) != 3:
            raise InvalidArgumentError("stiffness", self.stiffness, "three values (kx, ky, kz)")
        for axis, value in zip("xyz", self.stiffness, strict=True):
            check_positive(f"stiffness k{axis}", value)
        check_non_negative("retardation_time", self.retardation_time)
        check_non_negative("relaxation_ratio", self.relaxation_ratio)
        check_positive("relaxation_time", self.relaxation_time)
        check_non_negative("stiffening", self.stiffening)

    @property
    def is_viscoelastic(self) -> bool:
        return self.retardation_time > 0.0 or self.relaxation_ratio > 0.0


#: The paper's isotropic material, kx = ky = kz = 10 (Fig. 3, left).
ISOTROPIC = Material(stiffness=(10.0, 10.0, 10.0))
#: The paper's transversely isotropic material, ky = 1, kx = kz = 10 (Fig. 3, right).
TRANSVERSELY_ISOTROPIC = Material(stiffness=(10.0, 1.0, 10.0))
#: A standard linear solid for Fig. 4's hysteresis and creep: the Maxwell arm doubles the
#: instantaneous stiffness and relaxes in 0.2 s.
VISCOELASTIC = Material(stiffness=(10.0, 10.0, 10.0), relaxation_ratio=1.0, relaxation_time=0.2)
