"""Spring, damping and contact forces: the numba kernels every integrator shares.

The force on free node i (Eq. 1 of the paper, with this engine's additions, see tissue.model):

    f_i = Σ_j t_ij · r_ij/|r_ij|  − d_i·v_i  + f_contact,i
    t_ij = k·e·(1 + β·(e/l)²) + c·ė + q_ij,   e = |r_ij| − l,  ė = (v_j − v_i)·r_ij/|r_ij|

where q_ij is the Maxwell arm's tension (standard linear solid, State.spring_relaxation_force).
A contact adds its constant force F (a push) and/or a virtual coupling k_c·(target − x_i) −
c_c·v_i (a drag). Forces are gathered per node over the CSR adjacency, never scattered, so the
full-body loop runs in parallel without atomics, and the propagation sweep can update one node
at a time in queue order.

Energy returned by the kernels is the mechanical energy used by the stability guard:
½Σ m v² + Σ_springs ½k e²(1 + ½β(e/l)²) + Σ_drag ½k_c|target − x|² − Σ_push F·(x − x_rest), J.
Each spring's potential is added half from each end, so a sum over any node set counts the
springs inside it fully and those crossing its edge half.
"""

from __future__ import annotations

import math
import weakref
from typing import NamedTuple

import numba
import numpy as np

from .model import Model
from .volume_kernels import _JIT, volume_force


class KernelModel(NamedTuple):
    """The model's arrays as the kernels read them (see Model for shapes and units)."""

    node_rest_position: np.ndarray
    node_inverse_mass: np.ndarray  # (N,) float64, 1/kg; 0 for fixed nodes
    node_mass: np.ndarray
    node_damping: np.ndarray
    adjacency_offset: np.ndarray
    adjacency_node: np.ndarray
    adjacency_spring: np.ndarray
    adjacency_stiffness: np.ndarray
    adjacency_rest_length: np.ndarray
    spring_node: np.ndarray
    spring_rest_length: np.ndarray
    spring_stiffness: np.ndarray
    spring_damping: np.ndarray
    spring_relaxation_stiffness: np.ndarray
    spring_relaxation_time: np.ndarray
    spring_stiffening: np.ndarray
    # The volume term (tissue.volume.VolumeElements; empty without one).
    volume_tet_offset: np.ndarray
    volume_tet_node: np.ndarray
    volume_rest: np.ndarray
    volume_modulus: np.ndarray
    volume_node_share: np.ndarray
    volume_free_share: np.ndarray
    volume_min_node: np.ndarray
    volume_cell_node: np.ndarray
    node_volume_offset: np.ndarray
    node_volume: np.ndarray


class KernelContacts(NamedTuple):
    """Contacts as the kernels read them; C is the number of contact slots.

    node_contact: (N,) int32, the contact slot acting on each node, or −1.
    contact_force: (C, 3) float64, N. Constant applied force (a push).
    contact_target: (C, 3) float64, m. Drag target (the tool's position).
    contact_stiffness: (C,) float64, N/m. Coupling stiffness k_c, 0 for a pure push.
    contact_damping: (C,) float64, N·s/m. Coupling damping c_c.
    node_load: (N, 3) float64, N. A body force on every node (e.g. a hollow organ's internal
        pressure, tissue.simulation.Simulation.set_body_force); zeros by default.
    contact_node: (C,) int32, the node of each slot, −1 for an unused slot; a slot acts only
        where ``node_contact`` names it (kernels that visit slots rather than nodes check it).
    """

    node_contact: np.ndarray
    contact_force: np.ndarray
    contact_target: np.ndarray
    contact_stiffness: np.ndarray
    contact_damping: np.ndarray
    node_load: np.ndarray
    contact_node: np.ndarray


_kernel_models: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def kernel_model(model: Model) -> KernelModel:
    """The (cached) KernelModel of ``model``."""
    cached = _kernel_models.get(model)
    if cached is None:
        inverse_mass = np.where(model.node_fixed, 0.0, 1.0 / model.node_mass)
        cached = KernelModel(
            model.node_rest_position,
            inverse_mass,
            model.node_mass,
            model.node_damping,
            model.adjacency_offset,
            model.adjacency_node,
            model.adjacency_spring,
            model.adjacency_stiffness,
            model.adjacency_rest_length,
            model.spring_node,
            model.spring_rest_length,
            model.spring_stiffness,
            model.spring_damping,
            model.spring_relaxation_stiffness,
            model.spring_relaxation_time,
            model.spring_stiffening,
            *_volume_arrays(model),
        )
        _kernel_models[model] = cached
    return cached


def _volume_arrays(model: Model) -> tuple:
    volume = model.volume
    if volume is None or not volume.is_active:
        empty = np.zeros(0)
        return (
            np.zeros(1, np.int64), np.zeros((0, 4), np.int32), empty, empty, empty, empty,
            np.zeros(0, np.int64), np.zeros((0, 8), np.int32),
            np.zeros(model.node_count + 1, np.int64), np.zeros(0, np.int64),
        )  # fmt: skip
    return (
        volume.tet_offset, volume.tet_node, volume.rest_volume, volume.modulus,
        volume.node_share, volume.free_share, volume.min_node, volume.cell_node,
        volume.node_offset, volume.node_element,
    )  # fmt: skip


_no_contacts: dict[int, KernelContacts] = {}


def no_contacts(node_count: int) -> KernelContacts:
    """A KernelContacts with no contact on any node (cached per size: treat it as read-only)."""
    cached = _no_contacts.get(node_count)
    if cached is None:
        cached = _no_contacts[node_count] = _empty_contacts(node_count)
    return cached


def _empty_contacts(node_count: int) -> KernelContacts:
    return KernelContacts(
        np.full(node_count, -1, np.int32),
        np.zeros((1, 3)),
        np.zeros((1, 3)),
        np.zeros(1),
        np.zeros(1),
        np.zeros((node_count, 3)),
        np.full(1, -1, np.int32),
    )


@numba.njit(inline="always", **_JIT)
def node_force(i, position, velocity, relaxation_force, M, general):
    """Spring and damping force on node i, N, and its share of the energy, J: (fx, fy, fz, e).

    ``general`` False takes the elastic fast path (no dashpots, Maxwell arms or stiffening);
    callers pass it as a compile-time constant (see tissue.integrators). One flat function, and
    the contact term left to the kernels (:func:`contact_force`): nested helpers made the
    full-body step 5–8× slower (docs/performance/engine.md, kernel structure).
    """
    xi = position[i, 0]
    yi = position[i, 1]
    zi = position[i, 2]
    fx = 0.0
    fy = 0.0
    fz = 0.0
    energy = 0.0
    if general:
        for e in range(M.adjacency_offset[i], M.adjacency_offset[i + 1]):
            j = M.adjacency_node[e]
            s = M.adjacency_spring[e]
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            dz = position[j, 2] - zi
            length = math.sqrt(dx * dx + dy * dy + dz * dz)
            rest = M.adjacency_rest_length[e]
            k = M.adjacency_stiffness[e]
            extension = length - rest
            strain = extension / rest
            beta = M.spring_stiffening[s]
            rate = (
                (velocity[j, 0] - velocity[i, 0]) * dx
                + (velocity[j, 1] - velocity[i, 1]) * dy
                + (velocity[j, 2] - velocity[i, 2]) * dz
            ) / length
            tension = (
                k * extension * (1.0 + beta * strain * strain)
                + relaxation_force[s]
                + M.spring_damping[s] * rate
            )
            energy += 0.25 * k * extension * extension * (1.0 + 0.5 * beta * strain * strain)
            scale = tension / length
            fx += scale * dx
            fy += scale * dy
            fz += scale * dz
    else:
        for e in range(M.adjacency_offset[i], M.adjacency_offset[i + 1]):
            j = M.adjacency_node[e]
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            dz = position[j, 2] - zi
            length = math.sqrt(dx * dx + dy * dy + dz * dz)
            k = M.adjacency_stiffness[e]
            extension = length - M.adjacency_rest_length[e]
            energy += 0.25 * k * extension * extension
            scale = k * extension / length
            fx += scale * dx
            fy += scale * dy
            fz += scale * dz
    for v in range(M.node_volume_offset[i], M.node_volume_offset[i + 1]):
        gx, gy, gz, en = volume_force(i, M.node_volume[v], position, M)
        fx += gx
        fy += gy
        fz += gz
        energy += en
    d = M.node_damping[i]
    fx -= d * velocity[i, 0]
    fy -= d * velocity[i, 1]
    fz -= d * velocity[i, 2]
    return fx, fy, fz, energy


@numba.njit(inline="always", **_JIT)
def coupling_force(i, slot, position, M, C):
    """Force of contact ``slot`` on node i without the coupling's damper, N, and the contact's
    energy, J: (fx, fy, fz, energy). A push's constant force F (potential −F·(x − x_rest)) and
    a drag's spring k_c·(target − x) (potential ½k_c|target − x|²).

    The symplectic kernels take the damper (and the spring's response within the step)
    implicitly, through :func:`implicit_coupling`.
    """
    kc = C.contact_stiffness[slot]
    gx = C.contact_target[slot, 0] - position[i, 0]
    gy = C.contact_target[slot, 1] - position[i, 1]
    gz = C.contact_target[slot, 2] - position[i, 2]
    px = C.contact_force[slot, 0]
    py = C.contact_force[slot, 1]
    pz = C.contact_force[slot, 2]
    energy = 0.5 * kc * (gx * gx + gy * gy + gz * gz) - (
        px * (position[i, 0] - M.node_rest_position[i, 0])
        + py * (position[i, 1] - M.node_rest_position[i, 1])
        + pz * (position[i, 2] - M.node_rest_position[i, 2])
    )
    return px + kc * gx, py + kc * gy, pz + kc * gz, energy


@numba.njit(inline="always", **_JIT)
def contact_force(i, slot, position, velocity, M, C):
    """Force of contact ``slot`` on node i, N, and its energy, J: (fx, fy, fz, energy).

    A push adds its constant force F (potential −F·(x − x_rest)); a drag adds the virtual
    coupling k_c·(target − x) − c_c·v (potential ½k_c|target − x|²). The body force on the node
    is added by the kernels themselves (it is not a contact). Explicit Euler and Verlet use it;
    the symplectic kernels take the coupling implicitly (:func:`implicit_coupling`).
    """
    fx, fy, fz, energy = coupling_force(i, slot, position, M, C)
    cc = C.contact_damping[slot]
    return fx - cc * velocity[i, 0], fy - cc * velocity[i, 1], fz - cc * velocity[i, 2], energy


@numba.njit(inline="always", **_JIT)
def implicit_coupling(fx, fy, fz, vx, vy, vz, slot, h_inv_m, dt, C):
    """The force F′ (N) whose explicit kick v + (h/m)·F′ is the velocity of a drag's coupling
    taken implicitly: F_c = k_c·(target − x′) − c_c·v′ at the step's end, x′ = x + h·v′, so

        v′ = (v + (h/m)·F) / (1 + (h/m)·(c_c + h·k_c)),

    with F (fx, fy, fz) the node's whole force at the step's start, its coupling's spring
    k_c·(target − x) included and its damper not (:func:`coupling_force`); v is (vx, vy, vz),
    h_inv_m = h/m (0 for a fixed node or a step of 0: F is returned as it is).

    Why: the coupling is stiffer than the node's springs (contacts.DRAG_STIFFNESS_FACTOR) and
    damped near critically, so taken explicitly it set the stable step (0.45 ms on the
    30×15×30 box with a drag, three substeps per 1 ms tick); taken implicitly it is stable for
    any k_c and c_c (for one node: the amplification's determinant is 1/(1 + (h/m)(c_c + h·k_c))
    and Jury's trace condition reduces to h²ω_s² < 4 + 2hγ_c + h²ω_c², ω_s the springs' own),
    and the stable step is the springs' (tissue.stability). The virtual coupling of haptics is
    integrated this way for the same reason.
    """
    if h_inv_m == 0.0:
        return fx, fy, fz
    scale = 1.0 / (1.0 + h_inv_m * (C.contact_damping[slot] + dt * C.contact_stiffness[slot]))
    back = (scale - 1.0) / h_inv_m
    return scale * fx + back * vx, scale * fy + back * vy, scale * fz + back * vz


@numba.njit(inline="always", **_JIT)
def implicitly_coupled_force(fx, fy, fz, i, slot, position, velocity, h_inv_m, dt, M, C):
    """Node i's whole force (fx, fy, fz: springs, damping and body force, N) with contact
    ``slot`` added and its coupling taken implicitly, as the symplectic kernels take it:
    (fx′, fy′, fz′, contact energy J); :func:`coupling_force`, then :func:`implicit_coupling`."""
    cx, cy, cz, energy = coupling_force(i, slot, position, M, C)
    fx, fy, fz = implicit_coupling(
        fx + cx, fy + cy, fz + cz, velocity[i, 0], velocity[i, 1], velocity[i, 2], slot,
        h_inv_m, dt, C,
    )  # fmt: skip
    return fx, fy, fz, energy


def _make_compute_forces(general: bool):
    # ``general`` frozen into the code: as a run-time flag it made this loop 5× slower (see
    # node_force).
    def kernel(nodes, position, velocity, relaxation_force, M, C, force_out):
        energy = 0.0
        for idx in range(nodes.size):
            i = nodes[idx]
            fx, fy, fz, en = node_force(i, position, velocity, relaxation_force, M, general)
            fx += C.node_load[i, 0]
            fy += C.node_load[i, 1]
            fz += C.node_load[i, 2]
            slot = C.node_contact[i]
            if slot >= 0:
                cx, cy, cz, contact_energy = contact_force(i, slot, position, velocity, M, C)
                fx += cx
                fy += cy
                fz += cz
                en += contact_energy
            force_out[i, 0] = fx
            force_out[i, 1] = fy
            force_out[i, 2] = fz
            energy += en
        return energy

    return numba.njit(**_JIT)(kernel)


_COMPUTE_FORCES = {general: _make_compute_forces(general) for general in (False, True)}


def compute_forces(nodes, position, velocity, relaxation_force, M, C, general, force_out):
    """force_out[i] = total force on i (N) for i in ``nodes``; returns their energy share, J."""
    return _COMPUTE_FORCES[bool(general)](
        nodes, position, velocity, relaxation_force, M, C, force_out
    )


@numba.njit(**_JIT)
def kinetic_energy(nodes, velocity, M):
    """½ Σ m v² over ``nodes``, J."""
    total = 0.0
    for idx in range(nodes.size):
        i = nodes[idx]
        v2 = velocity[i, 0] ** 2 + velocity[i, 1] ** 2 + velocity[i, 2] ** 2
        total += 0.5 * M.node_mass[i] * v2
    return total


def mechanical_energy(model: Model, state, contacts: KernelContacts, nodes: np.ndarray) -> float:
    """The guard's mechanical energy (module docstring) of ``nodes`` in ``state``, J."""
    M = kernel_model(model)
    scratch = np.empty_like(state.node_position)
    potential = compute_forces(
        nodes,
        state.node_position,
        state.node_velocity,
        state.spring_relaxation_force,
        M,
        contacts,
        not model.is_elastic,
        scratch,
    )
    return float(potential + kinetic_energy(nodes, state.node_velocity, M))


@numba.njit(**_JIT)
def spring_lengths(springs, position, M, length_out):
    """length_out[s] = |x_j − x_i| (m) for s in ``springs``."""
    for idx in range(springs.size):
        s = springs[idx]
        i = M.spring_node[s, 0]
        j = M.spring_node[s, 1]
        length_out[s] = math.sqrt(
            (position[j, 0] - position[i, 0]) ** 2
            + (position[j, 1] - position[i, 1]) ** 2
            + (position[j, 2] - position[i, 2]) ** 2
        )


@numba.njit(**_JIT)
def update_relaxation(springs, length_before, position_after, relaxation_force, M, dt):
    """Advance the Maxwell arms of ``springs`` over one step of dt, s (standard linear solid).

    q' = k1·ė − q/τ, integrated exactly for a strain rate constant over the step:
        q(t + dt) = a·q(t) + k1·(1 − a)·(τ/dt)·Δe,   a = exp(−dt/τ),
    so the arm itself is unconditionally stable and a step strain relaxes exactly (the limit
    dt → 0 gives q += k1·Δe: the instantaneous stiffness is k + k1). ``length_before`` (m) holds
    each spring's length at the start of the step (from :func:`spring_lengths`).
    """
    for idx in range(springs.size):
        s = springs[idx]
        k1 = M.spring_relaxation_stiffness[s]
        if k1 == 0.0:
            continue
        i = M.spring_node[s, 0]
        j = M.spring_node[s, 1]
        after = math.sqrt(
            (position_after[j, 0] - position_after[i, 0]) ** 2
            + (position_after[j, 1] - position_after[i, 1]) ** 2
            + (position_after[j, 2] - position_after[i, 2]) ** 2
        )
        tau = M.spring_relaxation_time[s]
        decay = math.exp(-dt / tau)
        relaxation_force[s] = decay * relaxation_force[s] + k1 * (1.0 - decay) * (tau / dt) * (
            after - length_before[s]
        )
