"""The banded batch's fixed arguments in one numba structref: one object unboxed per call.

tissue.band_kernels.banded_batch takes every array of the KernelModel, the contacts and the
bands, and the scratch and the backup, and numba's dispatcher typed and unboxed each of them at
every call, a cost on the order of the batch's own Python (docs/performance/engine.md, session
33). A :class:`BandPlan` holds them, made once per stepper and again when the contacts' arrays
are rebuilt; :func:`planned_batch` unboxes it as one pointer and calls banded_batch with its
fields, so the steps are the same code on the same arrays (docs/decisions/band-plan.md).
"""

from __future__ import annotations

import numba
from numba.core import types
from numba.experimental import structref

from .band_kernels import banded_batch
from .bands import BLOCK_NODES
from .forces import _JIT


@structref.register
class BandPlanType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(kind)) for name, kind in fields)


class BandPlan(structref.StructRefProxy):
    """``model`` (KernelModel), ``contacts`` (KernelContacts), ``bands`` (SpringBands.
    kernel_arrays()), ``scratch``, ``backup`` and ``order``, as banded_batch takes them."""

    def __new__(cls, model, contacts, bands, scratch, backup, order):
        return _new_plan(model, contacts, bands, scratch, backup, order)


structref.define_proxy(
    BandPlan, BandPlanType, ["model", "contacts", "bands", "scratch", "backup", "order"]
)


# Cached: define_proxy's own constructor is compiled in every process, at the first plan.
@numba.njit(cache=True)
def _new_plan(model, contacts, bands, scratch, backup, order):
    return BandPlan(model, contacts, bands, scratch, backup, order)


@numba.njit(**_JIT)
def planned_batch(plan, position, velocity, dt, steps, energy_out, limit, start, kept_steps,
                  first_kept, kept):  # fmt: skip
    """banded_batch with ``plan``'s arrays (see it for the rest)."""
    b = plan.bands
    return banded_batch(
        position, velocity, plan.model, plan.contacts, b[0], b[1], b[2], b[3], b[4], b[5],
        b[6], b[7], b[8], b[9], b[10], b[11], b[12], plan.scratch, BLOCK_NODES, dt, steps,
        energy_out, limit, start, plan.backup, plan.order, kept_steps, first_kept, kept,
    )  # fmt: skip
