"""Writes control.json and binary.json, the test vectors of SPEC §10.

Run ``python protocol/vectors/generate.py`` after changing a vector; tests fail when the files are
stale. This script is deliberately not the codec: control texts are written out by hand in
their canonical form (SPEC §4.1) and binary frames are packed field by field with ``struct``
from the layout tables of SPEC §8, so the codecs are checked against an independent reading of
the spec. Only numpy's float32 rounding is borrowed, for the dequantised values of SPEC §8.4.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CODES = json.loads((HERE.parent / "codes.json").read_text())
LIMITS = CODES["limits"]
KIND = CODES["frame"]["kinds"]
FLAG = CODES["frame"]["flags"]

MATERIAL = (
    '{"stiffness_n_per_m":[10,1,10],"retardation_time_s":0.05,"relaxation_ratio":0.5,'
    '"relaxation_time_s":0.1,"stiffening":0}'
)
SETTINGS = (
    '{"physics_hz":1000,"send_hz":30,"frozen":false,"depth_policy":"adaptive","depth":10,'
    f'"material":{MATERIAL},"force_limits":{{"warning_n":2,"damage_n":5}},"task":""}}'
)

# (name, comment, canonical text, sender). value = the text parsed as JSON (SPEC §10.1).
CONTROL = [
    ("join", "SPEC §6.1, every field",
     '{"type":"join","seq":1,"room":"liver-1","role":"trainee","credentials":"token-abc",'
     '"protocol":7,"client":"Ann"}', "client"),
    ("join-unicode", "SPEC §4.1: UTF-8 as is, only quote and backslash and controls escaped",
     '{"type":"join","seq":2,"room":"a.b_C-9","role":"observer","credentials":"p\\"w\\\\d\\n",'
     '"protocol":7,"client":"Zoë 外科"}', "client"),
    ("join-resume", "SPEC §6.1, §7.1: rejoin as the identity of a welcome's resume_token",
     '{"type":"join","seq":3,"room":"liver-1","role":"trainee","credentials":"token-abc",'
     '"protocol":7,"client":"Ann","resume_token":"q3V9-aZ_0kLm8xYt2WcR7e"}', "client"),
    ("grab-node", "SPEC §6.2, a node", '{"type":"grab","seq":3,"node":4321}', "client"),
    ("grab-surface", "SPEC §6.2, a surface hit",
     '{"type":"grab","seq":4,"triangle":17,"barycentric":[0.25,0.25,0.5]}', "client"),
    ("drag", "SPEC §6.3, metres; SPEC §4.1 number forms",
     '{"type":"drag","seq":5,"target_m":[0.1,-0.00001,1e-7]}', "client"),
    ("push", "SPEC §6.4, newtons", '{"type":"push","seq":6,"force_n":[0,-2.5,999]}', "client"),
    ("release", "SPEC §6.5", '{"type":"release","seq":7}', "client"),
    ("ping", "SPEC §6.6", '{"type":"ping","seq":8,"time_s":12.345}', "client"),
    ("ack", "SPEC §6.7", '{"type":"ack","seq":9,"frame":4294967295}', "client"),
    ("freeze", "SPEC §6.8", '{"type":"freeze","seq":10}', "client"),
    ("resume", "SPEC §6.8", '{"type":"resume","seq":11}', "client"),
    ("reset", "SPEC §6.9", '{"type":"reset","seq":0}', "client"),
    ("set_material", "SPEC §6.10, the paper's transversely isotropic material",
     f'{{"type":"set_material","seq":12,"material":{MATERIAL}}}', "client"),
    ("set_depth", "SPEC §6.11", '{"type":"set_depth","seq":13,"policy":"fixed","depth":10}',
     "client"),
    ("set_assessment", "SPEC §6.15, the force limits and an exercise",
     '{"type":"set_assessment","seq":17,"force_limits":{"warning_n":1.5,"damage_n":4},'
     '"task":"retraction"}', "client"),
    ("set_assessment-no-task", "SPEC §6.15, \"\" for no exercise",
     '{"type":"set_assessment","seq":18,"force_limits":{"warning_n":2,"damage_n":2},"task":""}',
     "client"),
    ("replay_play", "SPEC §6.16", '{"type":"replay_play","seq":19}', "client"),
    ("replay_pause", "SPEC §6.16", '{"type":"replay_pause","seq":20}', "client"),
    ("replay_seek", "SPEC §6.16", '{"type":"replay_seek","seq":21,"tick":12000}', "client"),
    ("replay_speed", "SPEC §6.16, the slowest speed",
     '{"type":"replay_speed","seq":22,"speed":0.25}', "client"),
    ("release_user", "SPEC §6.12", '{"type":"release_user","seq":14,"user":3}', "client"),
    ("remove_user", "SPEC §6.13", '{"type":"remove_user","seq":15,"user":3,"reason":"idle"}',
     "client"),
    ("remove_user-no-reason", "SPEC §6.13, optional field left out",
     '{"type":"remove_user","seq":16,"user":4}', "client"),
    ("pong", "SPEC §7.4", '{"type":"pong","seq":8,"time_s":12.345,"server_time_s":86400.25}',
     "server"),
    ("error", "SPEC §7.3", '{"type":"error","seq":5,"code":"no_grab","message":"grab first"}',
     "server"),
    ("error-version", "SPEC §2: the answer to a join of another version",
     '{"type":"error","seq":1,"code":"unsupported_version","message":"",'
     '"supported_versions":[2]}', "server"),
    ("error-moved", "SPEC §7.3, §9.1: the room lives on another server; join there",
     '{"type":"error","seq":1,"code":"moved","message":"room liver-1 is on another server",'
     '"location":"wss://sim.example.org/w/1/ws"}', "server"),
    ("error-moved-unknown", "SPEC §9.1: the room is being taken over; retry where you started",
     '{"type":"error","seq":1,"code":"moved","message":"room liver-1 is moving"}', "server"),
    ("error-no-seq", "SPEC §7.3: seq null when the request's seq was unreadable",
     '{"type":"error","seq":null,"code":"bad_json","message":"not JSON"}', "server"),
    ("roster", "SPEC §7.5: who joined and who left since the client was last told",
     '{"type":"roster","joined":[{"user":2,"name":"Bo","role":"instructor"},'
     '{"user":3,"name":"Cy","role":"observer"}],"left":[{"user":1,"reason":"timeout"}]}',
     "server"),
    ("roster-came-and-went", "SPEC §7.5: joined, then left, within one roster's span",
     '{"type":"roster","joined":[{"user":4,"name":"Di","role":"trainee"}],'
     '"left":[{"user":4,"reason":"left"}]}', "server"),
    ("grab_granted", "SPEC §7.6",
     '{"type":"grab_granted","user":1,"seq":3,"node":4321,"tick":1200}', "server"),
    ("grab_refused", "SPEC §7.6", '{"type":"grab_refused","user":1,"seq":4,"code":"node_locked"}',
     "server"),
    ("grab_refused-holder", "SPEC §7.6: node_locked names the user who holds the lock",
     '{"type":"grab_refused","user":1,"seq":4,"code":"node_locked","holder":2}', "server"),
    ("grab_ended", "SPEC §7.6", '{"type":"grab_ended","user":1,"reason":"expired","tick":5000}',
     "server"),
    ("lock", "SPEC §7.7", '{"type":"lock","user":1,"held":true,"nodes":[4321,4322]}', "server"),
    ("room_changed", "SPEC §7.8",
     f'{{"type":"room_changed","user":2,"seq":12,"change":"material","tick":6000,'
     f'"settings":{SETTINGS}}}', "server"),
    ("force", "SPEC §7.9", '{"type":"force","user":1,"tick":6001,"force_n":[0.125,-3,4e-7]}',
     "server"),
    ("forces", "SPEC §7.9: every grabbing user's force, for observers and instructors",
     '{"type":"forces","tick":6001,"forces":[{"user":1,"force_n":[0.125,-3,4e-7]},'
     '{"user":4,"force_n":[0,0,0]}]}', "server"),
    ("forces-none", "SPEC §7.9: an empty list is valid",
     '{"type":"forces","tick":6001,"forces":[]}', "server"),
    ("force_breach", "SPEC §7.11",
     '{"type":"force_breach","user":1,"tick":6001,"level":"warning","force_n":2.25}', "server"),
    ("replay", "SPEC §7.12, playing, every hash so far matched",
     '{"type":"replay","tick":6000,"start_tick":0,"end_tick":20000,"playing":true,"speed":2,'
     '"checked_tick":5000,"mismatch_tick":null,"truncated":false}', "server"),
    ("replay-mismatch", "SPEC §7.12, a recorded hash that did not match, a truncated recording",
     '{"type":"replay","tick":9000,"start_tick":1000,"end_tick":9000,"playing":false,"speed":1,'
     '"checked_tick":7000,"mismatch_tick":8000,"truncated":true}', "server"),
    ("room_changed-assessment", "SPEC §7.8, §6.15: new force limits",
     f'{{"type":"room_changed","user":2,"seq":17,"change":"assessment","tick":6000,'
     f'"settings":{SETTINGS}}}', "server"),
    ("stats", "SPEC §7.10",
     '{"type":"stats","tick":6002,"time_s":6.002,"tick_ms":0.83,"physics_hz":1000,'
     '"active_nodes":891,"bytes_out_per_s":215000,"clients":[{"user":1,"latency_ms":12.5,'
     '"bytes_per_s":107500,"frame_lag":0}]}', "server"),
]  # fmt: skip

# Accepted but not canonical: spacing, key order, 1.0 for an integer, exponents (SPEC §4.2).
CONTROL_DECODE_ONLY = [
    ("spacing-and-order", "any key order and spacing",
     ' { "seq" : 3 , "node" : 4321, "type" : "grab" } ', '{"type":"grab","seq":3,"node":4321}'),
    ("integer-as-float", "1.0 and 1e0 are integers (JavaScript cannot tell them apart)",
     '{"type":"ack","seq":1.0,"frame":2e0}', '{"type":"ack","seq":1,"frame":2}'),
    ("escapes", "JSON escapes decode to the same string",
     '{"type":"release_user","seq":14,"user":3.0}', '{"type":"release_user","seq":14,"user":3}'),
]  # fmt: skip

# (name, comment, text, sender, error, seq echoed).
CONTROL_INVALID = [
    ("empty", "SPEC §4.2", "", None, "bad_json", None),
    ("not-object", "SPEC §4.2", "[1,2]", None, "bad_json", None),
    ("nan-literal", "SPEC §4.2: NaN is not JSON", '{"type":"ping","seq":1,"time_s":NaN}', None,
     "bad_json", None),
    ("trailing-garbage", "SPEC §4.2", '{"type":"release","seq":1}x', None, "bad_json", None),
    ("no-type", "SPEC §5.2 step 2", '{"seq":4}', None, "unknown_type", 4),
    ("unknown-type", "SPEC §5.2 step 2", '{"type":"fly","seq":4}', None, "unknown_type", 4),
    ("type-not-string", "SPEC §5.2 step 2", '{"type":7,"seq":4}', None, "unknown_type", 4),
    ("server-type-from-client", "SPEC §5.2: a client may not send pong",
     '{"type":"pong","seq":1,"time_s":1,"server_time_s":1}', "client", "unknown_type", 1),
    ("client-type-from-server", "SPEC §5.2", '{"type":"release","seq":1}', "server",
     "unknown_type", 1),
    ("welcome-as-text", "SPEC §7.1: welcome travels only in a binary frame",
     '{"type":"welcome","seq":1}', None, "unknown_type", 1),
    ("user_joined-gone", "SPEC §2.1: version 7 tells the roster by roster, not user_joined",
     '{"type":"user_joined","user":2,"name":"Bo","role":"instructor"}', "server",
     "unknown_type", None),
    ("roster-bad-reason", "SPEC §7.5: leave_reason",
     '{"type":"roster","joined":[],"left":[{"user":1,"reason":"bored"}]}', "server",
     "bad_value", None),
    ("roster-too-many", "SPEC §7.5: at most max_roster_items a list",
     '{"type":"roster","joined":[],"left":['
     + ",".join(['{"user":1,"reason":"left"}'] * (LIMITS["max_roster_items"] + 1))
     + "]}", "server", "too_large", None),
    ("missing-seq", "SPEC §6: every request has seq", '{"type":"release"}', None,
     "missing_field", None),
    ("seq-negative", "SPEC §5.1", '{"type":"release","seq":-1}', None, "bad_value", None),
    ("seq-fraction", "SPEC §5.1", '{"type":"release","seq":1.5}', None, "bad_value", None),
    ("seq-too-big", "SPEC §5.1: seq ≤ max_seq", '{"type":"release","seq":4294967296}', None,
     "bad_value", None),
    ("seq-string", "SPEC §5.1", '{"type":"release","seq":"1"}', None, "bad_type", None),
    ("seq-bool", "SPEC §5.1: true is not a number", '{"type":"release","seq":true}', None,
     "bad_type", None),
    ("unknown-field", "SPEC §5.2 step 4", '{"type":"release","seq":2,"force":1}', None,
     "unknown_field", 2),
    ("forces-entry-without-force", "SPEC §7.9: each entry has user and force_n",
     '{"type":"forces","tick":6001,"forces":[{"user":1}]}', "server", "missing_field", None),
    ("join-bad-role", "SPEC §6.1",
     '{"type":"join","seq":7,"room":"r","role":"surgeon","credentials":"","protocol":7,'
     '"client":"A"}', "client", "bad_value", 7),
    ("join-bad-room", "SPEC §6.1: room pattern",
     '{"type":"join","seq":7,"room":"a b","role":"trainee","credentials":"","protocol":7,'
     '"client":"A"}', "client", "bad_value", 7),
    ("join-missing-client", "SPEC §6.1",
     '{"type":"join","seq":7,"room":"r","role":"trainee","credentials":"","protocol":7}',
     "client", "missing_field", 7),
    ("join-name-control", "SPEC §6.1: no control characters in a name",
     '{"type":"join","seq":7,"room":"r","role":"trainee","credentials":"","protocol":7,'
     '"client":"A\\u0007"}', "client", "bad_value", 7),
    ("join-name-too-long", "SPEC §6.1: name ≤ 64 UTF-8 bytes (22 * 3 = 66)",
     '{"type":"join","seq":7,"room":"r","role":"trainee","credentials":"","protocol":7,'
     '"client":"' + "外" * 22 + '"}', "client", "bad_value", 7),
    ("join-lone-surrogate", "SPEC §5.1: strings must be well-formed Unicode",
     '{"type":"join","seq":7,"room":"r","role":"trainee","credentials":"","protocol":7,'
     '"client":"\\ud800"}', "client", "bad_value", 7),
    ("join-resume-token-short", "SPEC §6.1: resume_token is 16..64 of [A-Za-z0-9_-]",
     '{"type":"join","seq":7,"room":"r","role":"trainee","credentials":"","protocol":7,'
     '"client":"A","resume_token":"abc"}', "client", "bad_value", 7),
    ("join-resume-token-null", "SPEC §5.1: optional is not nullable",
     '{"type":"join","seq":7,"room":"r","role":"trainee","credentials":"","protocol":7,'
     '"client":"A","resume_token":null}', "client", "bad_type", 7),
    ("join-protocol-zero", "SPEC §2", '{"type":"join","seq":7,"room":"r","role":"trainee",'
     '"credentials":"","protocol":0,"client":"A"}', "client", "bad_value", 7),
    ("grab-both", "SPEC §6.2: exactly one target",
     '{"type":"grab","seq":3,"node":1,"triangle":2,"barycentric":[1,0,0]}', None, "bad_value", 3),
    ("grab-neither", "SPEC §6.2", '{"type":"grab","seq":3}', None, "bad_value", 3),
    ("grab-half-surface", "SPEC §6.2", '{"type":"grab","seq":3,"triangle":2}', None,
     "bad_value", 3),
    ("grab-barycentric-sum", "SPEC §6.2: sum 1 ± 1e-4",
     '{"type":"grab","seq":3,"triangle":2,"barycentric":[0.3,0.3,0.3]}', None, "bad_value", 3),
    ("grab-barycentric-negative", "SPEC §6.2",
     '{"type":"grab","seq":3,"triangle":2,"barycentric":[-0.5,0.5,1]}', None, "bad_value", 3),
    ("grab-node-out-of-range", "SPEC §6.2: node < max_nodes",
     '{"type":"grab","seq":3,"node":262144}', None, "bad_value", 3),
    ("drag-two-numbers", "SPEC §6.3", '{"type":"drag","seq":5,"target_m":[1,2]}', None,
     "bad_value", 5),
    ("drag-far", "SPEC §6.3: |coordinate| ≤ max_coordinate_m",
     '{"type":"drag","seq":5,"target_m":[0,0,-10.5]}', None, "bad_value", 5),
    ("drag-infinite", "SPEC §5.1: 1e400 reads as infinity",
     '{"type":"drag","seq":5,"target_m":[0,1e400,0]}', None, "not_finite", 5),
    ("drag-string", "SPEC §5.1", '{"type":"drag","seq":5,"target_m":[0,"1",0]}', None,
     "bad_type", 5),
    ("push-too-hard", "SPEC §6.4: |F| ≤ max_force_n (here 1039 N)",
     '{"type":"push","seq":6,"force_n":[600,600,600]}', None, "bad_value", 6),
    ("material-zero-stiffness", "SPEC §6.10: k > 0",
     '{"type":"set_material","seq":12,"material":{"stiffness_n_per_m":[10,0,10],'
     '"retardation_time_s":0,"relaxation_ratio":0,"relaxation_time_s":0.1,"stiffening":0}}',
     None, "bad_value", 12),
    ("material-stiffness-above-max", "SPEC §6.10: k ≤ max_stiffness_n_per_m (1e7 N/m)",
     '{"type":"set_material","seq":12,"material":{"stiffness_n_per_m":[10,1000000000,10],'
     '"retardation_time_s":0,"relaxation_ratio":0,"relaxation_time_s":0.1,"stiffening":0}}',
     None, "bad_value", 12),
    ("material-zero-relaxation-time", "SPEC §6.10: relaxation_time_s > 0",
     '{"type":"set_material","seq":12,"material":{"stiffness_n_per_m":[10,10,10],'
     '"retardation_time_s":0,"relaxation_ratio":0.5,"relaxation_time_s":0,"stiffening":0}}',
     None, "bad_value", 12),
    ("material-ratio-above-max", "SPEC §6.10: relaxation_ratio ≤ max_ratio (1e6)",
     '{"type":"set_material","seq":12,"material":{"stiffness_n_per_m":[10,10,10],'
     '"retardation_time_s":0,"relaxation_ratio":2000000,"relaxation_time_s":0.1,'
     '"stiffening":0}}', None, "bad_value", 12),
    ("material-missing", "SPEC §6.10: every material field is required",
     '{"type":"set_material","seq":12,"material":{"stiffness_n_per_m":[10,10,10]}}', None,
     "missing_field", 12),
    ("depth-zero", "SPEC §6.11", '{"type":"set_depth","seq":13,"policy":"fixed","depth":0}', None,
     "bad_value", 13),
    ("depth-policy", "SPEC §6.11", '{"type":"set_depth","seq":13,"policy":"deep","depth":3}', None,
     "bad_value", 13),
    ("limits-zero", "SPEC §6.15: limits > 0",
     '{"type":"set_assessment","seq":17,"force_limits":{"warning_n":0,"damage_n":5},"task":""}',
     None, "bad_value", 17),
    ("limits-over", "SPEC §6.15: limits <= max_force_n",
     '{"type":"set_assessment","seq":17,"force_limits":{"warning_n":2,"damage_n":1001},'
     '"task":""}', None, "bad_value", 17),
    ("task-pattern", "SPEC §6.15: a task name is [a-z_], at most 32",
     '{"type":"set_assessment","seq":17,"force_limits":{"warning_n":2,"damage_n":5},'
     '"task":"Retract!"}', None, "bad_value", 17),
    ("replay-speed-negative", "SPEC §6.16: speed in [0.25, 8]",
     '{"type":"replay_speed","seq":22,"speed":-1}', None, "bad_value", 22),
    ("replay-speed-fast", "SPEC §6.16", '{"type":"replay_speed","seq":22,"speed":16}', None,
     "bad_value", 22),
    ("replay-seek-negative", "SPEC §6.16: a tick is a uint",
     '{"type":"replay_seek","seq":21,"tick":-5}', None, "bad_value", 21),
    ("replay-mismatch-missing", "SPEC §7.12: nullable is not optional",
     '{"type":"replay","tick":1,"start_tick":0,"end_tick":5,"playing":true,"speed":1,'
     '"checked_tick":0,"truncated":false}', "server", "missing_field", None),
    ("breach-level", "SPEC §7.11: level is warning or damage",
     '{"type":"force_breach","user":1,"tick":5,"level":"ouch","force_n":3}', "server",
     "bad_value", None),
    ("error-unknown-code", "SPEC §7.3: code from codes.json",
     '{"type":"error","seq":1,"code":"oops","message":""}', "server", "bad_value", 1),
    ("lock-too-many", "SPEC §7.7: nodes ≤ max_lock_nodes",
     '{"type":"lock","user":1,"held":true,"nodes":[' + ",".join(["1"] * 1025) + "]}", "server",
     "too_large", None),
    ("oversized", "SPEC §4.2: text ≤ max_text_bytes, checked before parsing",
     '{"type":"release","seq":1,"pad":"' + "x" * 16384 + '"}', None, "too_large", None),
]  # fmt: skip


def pack_common(
    kind: int, flags: int = 0, version: int = CODES["protocol_version"], magic: bytes = b"SR"
) -> bytes:
    """SPEC §8.1."""
    return struct.pack("<2sBBHH", magic, version, kind, flags, 0)


def pad4(data: bytes) -> bytes:
    return data + b"\0" * (-len(data) % 4)


def state_frame(kind, frame_seq, base_seq, time_s, tick, node_total, index, position, *,
                box=None, displacement=False, force_u32=False):  # fmt: skip
    """SPEC §8.3, packed field by field."""
    index = [] if index is None else list(index)
    position = [[float(np.float32(x)) for x in xyz] for xyz in position]  # SPEC §8.3: float32 in
    u16 = kind == KIND["delta"] and node_total <= LIMITS["max_index_u16_nodes"] and not force_u32
    flags = (FLAG["quantised"] if box else 0) | (FLAG["index_u16"] if u16 else 0)
    flags |= FLAG["displacement"] if displacement else 0
    count = len(position)
    out = pack_common(kind, flags)
    out += struct.pack("<IIdIIII", frame_seq, base_seq, time_s, tick, node_total, count, 0)
    if box:
        out += struct.pack("<6f", *box["minimum"], *box["step"])
    if kind == KIND["delta"]:
        out = pad4(out + b"".join(struct.pack("<H" if u16 else "<I", i) for i in index))
    decoded = []
    for xyz in position:
        if box:
            q = [
                math.floor((x - m) / s + 0.5)
                for x, m, s in zip(xyz, box["minimum"], box["step"], strict=True)
            ]
            out += struct.pack("<3H", *q)
            decoded.append([float(np.float32(m + qi * s)) for qi, m, s in
                            zip(q, box["minimum"], box["step"], strict=True)])  # fmt: skip
        else:
            out += struct.pack("<3f", *xyz)
            decoded.append([float(np.float32(x)) for x in xyz])
    value = {
        "kind": "snapshot" if kind == KIND["snapshot"] else "delta", "frame_seq": frame_seq,
        "base_seq": base_seq, "tick": tick, "time_s": time_s, "node_total": node_total,
        "node_index": index if kind == KIND["delta"] else list(range(count)),
        "node_position": [list(p) for p in position], "box": box, "displacement": displacement,
        "decoded_position": decoded,
    }  # fmt: skip
    return out, value


def welcome_frame(message_text: str, rest, triangles) -> tuple[bytes, dict]:
    """SPEC §8.2, packed field by field."""
    text = message_text.encode("utf-8")
    out = pack_common(KIND["welcome"]) + struct.pack(
        "<IIII", len(text), len(rest), len(triangles), 0
    )
    out = pad4(out + text)
    out += b"".join(struct.pack("<3f", *p) for p in rest)
    out += b"".join(struct.pack("<3I", *t) for t in triangles)
    try:
        message = json.loads(message_text)
    except ValueError:
        message = None  # only in the malformed vectors, which list no value
    value = {"kind": "welcome", "message": message,
             "rest_position": rest, "triangle": triangles}  # fmt: skip
    return out, value


ORGAN_TEXT = ',"organ":{"name":"Liver phantom","kind":"liver"}'
WELCOME_TEXT = (
    '{"type":"welcome","seq":1,"client_id":7,"room":"liver-1","role":"trainee","protocol":7,'
    f'"tick":1200,"settings":{SETTINGS},"users":[{{"user":2,"name":"Bo","role":"instructor"}}],'
    '"resume_token":"q3V9-aZ_0kLm8xYt2WcR7e"' + ORGAN_TEXT + "}"
)
REST = [[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
TRIS = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
BOX = {"minimum": [-1.0, -0.5, 0.0], "step": [2.0**-10, 2.0**-12, 2.0**-14]}


def binary_vectors() -> tuple[list[dict], list[dict]]:
    valid: list[tuple[str, str, tuple[bytes, dict]]] = [
        ("welcome", "SPEC §8.2: a tetrahedron, JSON padded to 4 bytes",
         welcome_frame(WELCOME_TEXT, REST, TRIS)),
        ("snapshot", "SPEC §8.3: every node, float32",
         state_frame(KIND["snapshot"], 1, 0, 1.5, 1500, 3, None,
                     [[0.0, 0.5, -0.25], [1.0, 2.0, 3.0], [0.1, -0.2, 1e-6]])),
        ("snapshot-quantised-displacement", "SPEC §8.3, §8.4: displacements, on the grid",
         state_frame(KIND["snapshot"], 2, 0, 1.75, 1750, 2, None,
                     [[0.0, 0.0, 0.0], [-0.5, 0.25, 0.5]], box=BOX, displacement=True)),
        ("delta-u16", "SPEC §8.3: odd count of u16 indices, then 2 padding bytes",
         state_frame(KIND["delta"], 5, 4, 2.0, 2000, 13500, [0, 7, 13499],
                     [[0.5, 0.5, 0.5], [-1.0, 0.0, 1.0], [0.1, 0.2, 0.3]])),
        ("delta-u32", "SPEC §8.3: N > 65536 gives u32 indices",
         state_frame(KIND["delta"], 9, 3, 2.5, 2500, 70000, [65536, 69999],
                     [[1.0, 1.0, 1.0], [2.0, 2.0, 2.0]])),
        ("delta-quantised", "SPEC §8.4: off-grid values round to the nearest step",
         state_frame(KIND["delta"], 6, 5, 2.25, 2250, 100, [3, 4, 99],
                     [[0.1, 0.2, 0.3], [-1.0, -0.5, 0.0], [0.0009765625, 0.7, 0.9]], box=BOX)),
        ("delta-empty", "SPEC §8.3: no node moved (a heartbeat)",
         state_frame(KIND["delta"], 7, 6, 2.5, 2500, 100, [], [])),
    ]  # fmt: skip
    out = []
    for name, comment, (frame, value) in valid:
        out.append({"name": name, "comment": comment, "value": value, "hex": frame.hex()})

    delta, _ = state_frame(KIND["delta"], 5, 4, 2.0, 2000, 13500, [0, 7, 13499],
                           [[0.5, 0.5, 0.5], [-1.0, 0.0, 1.0], [0.1, 0.2, 0.3]])  # fmt: skip
    moved = [[0.1, 0.2, 0.3], [-1.0, -0.5, 0.0], [0.0, 0.7, 0.9]]
    delta_q, _ = state_frame(KIND["delta"], 6, 5, 2.25, 2250, 100, [3, 4, 99], moved, box=BOX)
    snap, _ = state_frame(KIND["snapshot"], 1, 0, 1.5, 1500, 2, None, [[0.0] * 3, [1.0] * 3])
    welcome, _ = welcome_frame(WELCOME_TEXT, REST, TRIS)

    def patch(frame: bytes, offset: int, fmt: str, *values) -> bytes:
        data = bytearray(frame)
        struct.pack_into(fmt, data, offset, *values)
        return bytes(data)

    json_at = 24
    json_len = struct.unpack_from("<I", welcome, 8)[0]
    rest_at = json_at + json_len + (-(json_at + json_len) % 4)
    tri_at = rest_at + 12 * len(REST)

    def welcome_with(text: str) -> bytes:
        return welcome_frame(text, REST, TRIS)[0]

    invalid = [
        ("empty", "SPEC §8.5 step 2", b"", "truncated"),
        ("seven-bytes", "SPEC §8.5 step 2: shorter than the common header", delta[:7], "truncated"),
        ("bad-magic", "SPEC §8.1", b"XR" + delta[2:], "bad_magic"),
        ("version-1", "SPEC §2: a version no longer supported", patch(delta, 2, "<B", 1),
         "unsupported_version"),
        ("version-2", "SPEC §2: a version no longer supported (3 added forces, §7.9)",
         patch(delta, 2, "<B", 2), "unsupported_version"),
        ("version-3", "SPEC §2: a version no longer supported (4 added the assessment, §6.15)",
         patch(delta, 2, "<B", 3), "unsupported_version"),
        ("version-4", "SPEC §2: a version no longer supported (5 added moved, §9.1)",
         patch(delta, 2, "<B", 4), "unsupported_version"),
        ("version-5", "SPEC §2: a version no longer supported (6 added the welcome's organ, §7.1)",
         patch(delta, 2, "<B", 5), "unsupported_version"),
        ("version-6", "SPEC §2: a version no longer supported (7 added roster, §7.5)",
         patch(delta, 2, "<B", 6), "unsupported_version"),
        ("version-8", "SPEC §2: unknown version", patch(delta, 2, "<B", 8), "unsupported_version"),
        ("version-0", "SPEC §2", patch(delta, 2, "<B", 0), "unsupported_version"),
        ("kind-9", "SPEC §8.1", patch(delta, 3, "<B", 9), "bad_kind"),
        ("unknown-flag", "SPEC §8.1", patch(delta, 4, "<H", 0x0102), "bad_header"),
        ("reserved-common", "SPEC §8.1", patch(delta, 6, "<H", 1), "bad_header"),
        ("state-header-truncated", "SPEC §8.3: 40-byte header", delta[:39], "truncated"),
        ("quantised-header-truncated", "SPEC §8.4: 64-byte header", delta_q[:63], "truncated"),
        ("reserved-state", "SPEC §8.3", patch(delta, 36, "<I", 1), "bad_header"),
        ("count-disagrees-with-length", "SPEC §8.5: node_count says 4, bytes hold 3",
         patch(delta, 32, "<I", 4), "bad_length"),
        ("payload-truncated", "SPEC §8.5", delta[:-1], "bad_length"),
        ("trailing-byte", "SPEC §8.5", delta + b"\0", "bad_length"),
        ("snapshot-missing-nodes", "SPEC §8.3: a snapshot carries every node",
         patch(snap, 28, "<I", 3), "bad_count"),
        ("delta-more-than-total", "SPEC §8.3", patch(delta, 28, "<I", 2), "bad_count"),
        ("node-total-zero", "SPEC §8.3", patch(delta, 28, "<I", 0), "bad_count"),
        ("node-total-too-large", "SPEC §8.3: N ≤ max_nodes",
         patch(delta, 28, "<I", LIMITS["max_nodes"] + 1), "too_large"),
        ("index-out-of-range", "SPEC §8.3: index < N", patch(delta, 44, "<H", 13500),
         "index_out_of_range"),
        ("indices-not-increasing", "SPEC §8.3", patch(delta, 42, "<H", 0), "bad_order"),
        ("position-nan", "SPEC §8.3", patch(delta, 48, "<f", math.nan), "not_finite"),
        ("position-infinite", "SPEC §8.3", patch(delta, 48 + 20, "<f", -math.inf), "not_finite"),
        ("time-nan", "SPEC §8.3", patch(delta, 16, "<d", math.nan), "not_finite"),
        ("time-negative", "SPEC §8.3", patch(delta, 16, "<d", -1.0), "bad_value"),
        ("frame-seq-zero", "SPEC §8.3", patch(snap, 8, "<I", 0), "bad_sequence"),
        ("delta-base-not-before", "SPEC §8.3: base_seq < frame_seq", patch(delta, 12, "<I", 5),
         "bad_sequence"),
        ("delta-base-zero", "SPEC §8.3", patch(delta, 12, "<I", 0), "bad_sequence"),
        ("snapshot-with-base", "SPEC §8.3", patch(snap, 12, "<I", 1), "bad_sequence"),
        ("snapshot-u16-flag", "SPEC §8.3: indices only in deltas",
         patch(snap, 4, "<H", FLAG["index_u16"]), "bad_header"),
        ("u16-flag-large-model", "SPEC §8.3: u16 needs N ≤ 65536",
         patch(patch(delta, 28, "<I", 65537), 32, "<I", 3), "bad_header"),
        ("padding-not-zero", "SPEC §8.1", patch(delta, 46, "<H", 1), "bad_header"),
        ("box-step-zero", "SPEC §8.4", patch(delta_q, 52, "<f", 0.0), "bad_value"),
        ("box-nan", "SPEC §8.4", patch(delta_q, 40, "<f", math.nan), "not_finite"),
        ("box-beyond-float32", "SPEC §8.4: minimum + 65535 step must stay a float32",
         patch(delta_q, 52, "<f", 3e38), "bad_value"),
        ("welcome-flags", "SPEC §8.2", patch(welcome, 4, "<H", 1), "bad_header"),
        ("welcome-truncated-header", "SPEC §8.2", welcome[:23], "truncated"),
        ("welcome-json-too-large", "SPEC §8.2: json_bytes ≤ max_text_bytes",
         patch(welcome, 8, "<I", LIMITS["max_text_bytes"] + 1), "too_large"),
        ("welcome-length", "SPEC §8.5", welcome[:-4], "bad_length"),
        ("welcome-no-nodes", "SPEC §8.2", patch(welcome, 12, "<I", 0), "bad_count"),
        ("welcome-bad-json", "SPEC §8.2: the JSON part obeys SPEC §4.2",
         welcome_with('{"type":"welcome",' + " " * 8), "bad_json"),
        ("welcome-wrong-type", "SPEC §8.2", welcome_with('{"type":"pong","seq":1}'),
         "unknown_type"),
        ("welcome-missing-field", "SPEC §7.1", welcome_with('{"type":"welcome","seq":1}'),
         "missing_field"),
        ("welcome-without-organ", "SPEC §7.1: the organ is required (version 6)",
         welcome_with(WELCOME_TEXT.replace(ORGAN_TEXT, "")), "missing_field"),
        ("welcome-organ-kind-unknown", "SPEC §7.1: kind is one of organ_kind",
         welcome_with(WELCOME_TEXT.replace('"kind":"liver"', '"kind":"spleen"')), "bad_value"),
        ("welcome-organ-name-empty", "SPEC §7.1: the organ's name is 1..64 bytes",
         welcome_with(WELCOME_TEXT.replace('"Liver phantom"', '""')), "bad_value"),
        ("welcome-rest-nan", "SPEC §8.2", patch(welcome, rest_at + 4, "<f", math.nan),
         "not_finite"),
        ("welcome-triangle-out-of-range", "SPEC §8.2: corners < N",
         patch(welcome, tri_at + 8, "<I", 4), "index_out_of_range"),
    ]  # fmt: skip
    bad = [{"name": n, "comment": c, "hex": f.hex(), "error": e} for n, c, f, e in invalid]
    bad.append({"name": "oversized", "comment": "SPEC §8.5 step 1: checked before anything else; "
                "the frame is hex followed by zero bytes up to pad_to",
                "hex": delta[:8].hex(), "pad_to": LIMITS["max_binary_bytes"] + 1,
                "error": "too_large"})  # fmt: skip
    return out, bad


def control_vectors() -> dict:
    valid = []
    for name, comment, text, sender in CONTROL:
        valid.append({"name": name, "comment": comment, "sender": sender, "text": text,
                      "value": json.loads(text)})  # fmt: skip
    decode_only = [{"name": n, "comment": c, "text": t, "value": json.loads(v)}
                   for n, c, t, v in CONTROL_DECODE_ONLY]  # fmt: skip
    invalid = [{"name": n, "comment": c, "text": t, "sender": s, "error": e, "seq": q}
               for n, c, t, s, e, q in CONTROL_INVALID]  # fmt: skip
    invalid.append({"name": "bad-utf8", "comment": "SPEC §4.2: text frames are UTF-8",
                    "hex": b'{"type":"release","seq":1,"x":"\xff"}'.hex(), "sender": None,
                    "error": "bad_json", "seq": None})  # fmt: skip
    invalid.append({"name": "byte-order-mark", "comment": "SPEC §4.2: no UTF-8 BOM",
                    "hex": b'\xef\xbb\xbf{"type":"release","seq":1}'.hex(), "sender": None,
                    "error": "bad_json", "seq": None})  # fmt: skip
    return {"valid": valid, "decode_only": decode_only, "invalid": invalid}


def main() -> None:
    header = "Generated by protocol/vectors/generate.py; SPEC §10."
    control = {"comment": header, **control_vectors()}
    valid, invalid = binary_vectors()
    binary = {"comment": header, "valid": valid, "invalid": invalid}
    for name, data in (("control.json", control), ("binary.json", binary)):
        text = json.dumps(data, indent=1, ensure_ascii=False) + "\n"
        (HERE / name).write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
