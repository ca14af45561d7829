"""What a call that advances a Simulation did (StepReport)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class StepReport:
    """What one call that advanced a Simulation (advance_ticks, advance, step, run_steps) did.

    Attributes:
        steps: time steps taken (after any guard substepping).
        dt: the step used, s.
        active_nodes: nodes simulated in the last step.
        regions: connected regions among them.
        rejected: batches the guard discarded and redid.
        substep_factor: the guard's current substep multiplier (1 when all is well).
        fell_back: whether the guard had to use implicit Euler.
        held: whether even that failed and the region was held still at its last good state.
        energy: the last step's energy estimate, J.
        batches: runs of the stepping kernel (advance_ticks runs the ticks between two checks
            as one; the guard's retries add theirs).
    """

    steps: int = 0
    dt: float = 0.0
    active_nodes: int = 0
    regions: int = 0
    rejected: int = 0
    substep_factor: int = 1
    fell_back: bool = False
    held: bool = False
    energy: float = 0.0
    batches: int = 0


def add_report(total: StepReport, part: StepReport) -> None:
    total.steps += part.steps
    total.dt = part.dt
    total.rejected += part.rejected
    total.batches += part.batches
    total.fell_back |= part.fell_back
    total.held |= part.held
    total.energy = part.energy
    total.active_nodes, total.regions = part.active_nodes, part.regions
    total.substep_factor = part.substep_factor
