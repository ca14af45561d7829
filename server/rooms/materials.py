"""The springs' material in the engine's form and in the wire's (SPEC §7.1 settings)."""

from __future__ import annotations

import tissue
import wire


def material_to_wire(material: tissue.Material) -> wire.Material:
    return wire.Material(
        stiffness_n_per_m=tuple(float(k) for k in material.stiffness),
        retardation_time_s=float(material.retardation_time),
        relaxation_ratio=float(material.relaxation_ratio),
        relaxation_time_s=float(material.relaxation_time),
        stiffening=float(material.stiffening),
    )


def material_from_wire(material: wire.Material) -> tissue.Material:
    return tissue.Material(
        stiffness=tuple(material.stiffness_n_per_m),
        retardation_time=material.retardation_time_s,
        relaxation_ratio=material.relaxation_ratio,
        relaxation_time=material.relaxation_time_s,
        stiffening=material.stiffening,
    )
