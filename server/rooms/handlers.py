"""What each request does to a room's core (SPEC §6.2–6.13), one handler per request type.

A handler raises :class:`rooms.errors.RequestError` before it changes anything; what it changes
it says as outputs of the core (:mod:`rooms.outputs`). Room-wide changes happen at the tick the
core is at, which the ``room_changed`` event names (SPEC §7.5).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

import wire

from .config import check_force_limits, depth_policy
from .errors import RequestError
from .exercises import TASKS, task_names
from .material_changes import take_prepared
from .materials import material_from_wire
from .outputs import Departed, Removed, Send, SnapshotAll, lock_messages
from .users import Grab, User

if TYPE_CHECKING:
    from .core import RoomCore

#: Requests each role may send besides ping and ack (SPEC §6).
TRAINEE_REQUESTS = frozenset({"grab", "drag", "push", "release"})
INSTRUCTOR_REQUESTS = TRAINEE_REQUESTS | {
    "freeze", "resume", "reset", "set_material", "set_depth", "set_assessment", "release_user",
    "remove_user",
}  # fmt: skip
#: Requests only a replay room takes (SPEC §6.16); a live room answers them ``read_only``.
REPLAY_REQUESTS = frozenset({"replay_play", "replay_pause", "replay_seek", "replay_speed"})
ROLE_REQUESTS = {
    "trainee": TRAINEE_REQUESTS,
    "instructor": INSTRUCTOR_REQUESTS,
    "observer": frozenset(),
}


# --- grabs -------------------------------------------------------------------------------------


def grab(core: RoomCore, user: User, msg: wire.Grab) -> None:
    node = _contact_node(core, msg)
    if core.source.model.node_fixed[node]:
        raise RequestError("bad_value", f"node {node} is fixed (the organ's attachment)")
    if core.frozen:
        core.outputs.append(Send(wire.GrabRefused(user=user.user, seq=msg.seq, code="frozen")))
        return
    holder = core.leases.conflict(user.user, node)
    if holder is not None:
        refused = wire.GrabRefused(user=user.user, seq=msg.seq, code="node_locked", holder=holder)
        core.outputs.append(Send(refused))
        other = core.users.get(holder)
        name = other.name if other else "?"
        core.error(
            user.user, msg.seq, "node_locked", f"node {node} is held by user {holder} ({name})"
        )
        return
    if user.grab is not None:
        core.end_grab(user, None)  # one grab per client: the new one replaces it
    target = core.sim.state.node_position[node].copy()
    contact = core.sim.add_drag(node, target)
    user.grab = Grab(msg.seq, node, contact)
    lease = core.leases.acquire(user.user, node, core.time_s)
    granted = wire.GrabGranted(user=user.user, seq=msg.seq, node=node, tick=core.tick)
    core.outputs.append(Send(granted))
    core.outputs.extend(Send(m) for m in lock_messages(user.user, True, lease.nodes))


def _contact_node(core: RoomCore, msg: wire.Grab) -> int:
    if msg.node is not None:
        if msg.node >= core.node_count:
            raise RequestError("bad_value", f"node: expected < {core.node_count}, got {msg.node}")
        return int(msg.node)
    count = len(core.triangles)
    if msg.triangle is None or msg.barycentric is None:  # the decoder requires one of them
        raise RequestError("bad_value", "grab: expected a node or a triangle")
    if msg.triangle >= count:
        raise RequestError("bad_value", f"triangle: expected < {count}, got {msg.triangle}")
    corners = core.triangles[msg.triangle]
    return int(corners[int(np.argmax(msg.barycentric))])  # the nearest corner


def drag(core: RoomCore, user: User, msg: wire.Drag) -> None:
    # As decoded (three floats): the engine's check of them is math's, not numpy's, and gives
    # the same array (tissue.contacts.check_vector).
    _hold(core, user, "drag", msg.target_m)


def push(core: RoomCore, user: User, msg: wire.Push) -> None:
    _hold(core, user, "push", np.asarray(msg.force_n, dtype=np.float64))


def _hold(core: RoomCore, user: User, mode: str, value) -> None:
    """The grab's tool at ``value``: a drag's target (m) or a push's force (N); a grab that
    changes mode gets a new contact of that mode on the same node."""
    held = _grab_of(user)
    sim = core.sim
    if held.mode != mode:
        sim.remove_contact(held.contact)
        add = sim.add_drag if mode == "drag" else sim.add_push
        held.contact, held.mode = add(held.node, value), mode
    elif mode == "drag":
        sim.move_drag(held.contact, value)
    else:
        sim.set_force(held.contact, value)
    core.leases.touch(user.user, core.time_s)


def release(core: RoomCore, user: User, msg: wire.Release) -> None:
    _grab_of(user)
    core.end_grab(user, "released")


def _grab_of(user: User) -> Grab:
    if user.grab is None:
        raise RequestError("no_grab", "this client holds no grab")
    return user.grab


# --- instructor commands (SPEC §6.8–6.13) ------------------------------------------------------


def freeze(core: RoomCore, user: User, msg: wire.Freeze) -> None:
    core.frozen = True
    core.room_changed(user, msg.seq, "freeze")


def resume(core: RoomCore, user: User, msg: wire.Resume) -> None:
    core.frozen = False
    core.room_changed(user, msg.seq, "resume")


def reset(core: RoomCore, user: User, msg: wire.Reset) -> None:
    for other in core.users.values():
        core.end_grab(other, "reset")
    core.sim.reset()
    core.leases.clear()
    core.room_changed(user, msg.seq, "reset")
    core.outputs.append(SnapshotAll())


def set_material(core: RoomCore, user: User, msg: wire.SetMaterial) -> None:
    material = material_from_wire(msg.material)
    undo = core.sim.keep_model()
    core.sim.set_material(material, take_prepared(core.sim.model, material))
    try:
        core.check_step_rate("this material")
    except RequestError:
        # Refused: the old model put back as it was, not made again on the event loop (seconds
        # on a large body: docs/performance/abuse.md, session 33), so nothing changed.
        undo()
        raise
    core.material = material
    core.room_changed(user, msg.seq, "material")


def set_depth(core: RoomCore, user: User, msg: wire.SetDepth) -> None:
    core.sim.set_depth_policy(depth_policy(msg.policy, msg.depth))
    core.depth_policy, core.depth = msg.policy, int(msg.depth)
    core.room_changed(user, msg.seq, "depth")


def set_assessment(core: RoomCore, user: User, msg: wire.SetAssessment) -> None:
    limits = msg.force_limits
    try:
        check_force_limits(limits.warning_n, limits.damage_n)
    except ValueError as error:
        raise RequestError("bad_value", str(error)) from None
    if msg.task and msg.task not in TASKS:
        raise RequestError("bad_value", f"task: expected one of {task_names()} or \"\","
                           f" got {msg.task!r}")  # fmt: skip
    core.force_limits = wire.ForceLimits(warning_n=float(limits.warning_n),
                                         damage_n=float(limits.damage_n))  # fmt: skip
    core.task = msg.task
    core.room_changed(user, msg.seq, "assessment")


def release_user(core: RoomCore, user: User, msg: wire.ReleaseUser) -> None:
    target = _user(core, msg.user)
    if target.grab is None:
        raise RequestError("no_grab", f"user {msg.user} holds no grab")
    core.end_grab(target, "overridden")


def remove_user(core: RoomCore, user: User, msg: wire.RemoveUser) -> None:
    target = _user(core, msg.user)
    core.end_grab(target, "removed")
    del core.users[target.user]
    core.outputs.append(Removed(target.user, msg.reason or "removed by the instructor"))
    core.outputs.append(Departed(wire.Departure(user=target.user, reason="removed")))


def _user(core: RoomCore, user_id: int) -> User:
    found = core.users.get(user_id)
    if found is None:
        raise RequestError("no_such_user", f"no user {user_id} in this room")
    return found


HANDLERS: dict[str, Callable] = {
    "grab": grab, "drag": drag, "push": push, "release": release,
    "freeze": freeze, "resume": resume, "reset": reset, "set_material": set_material,
    "set_depth": set_depth, "set_assessment": set_assessment, "release_user": release_user,
    "remove_user": remove_user,
}  # fmt: skip
