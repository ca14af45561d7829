"""The scripted client's shortcuts rest on what the server's encoder writes."""

import wire
from loadtest import client


def test_observers_recognise_forces_messages_by_the_encoders_prefix():
    forces = wire.Forces(tick=7, forces=[wire.UserForce(user=3, force_n=(0.5, -1.0, 2.0))])
    assert wire.encode_control(forces).startswith(client._FORCES_PREFIX)
    others = [
        wire.Force(user=3, tick=7, force_n=(0.5, -1.0, 2.0)),
        wire.Stats(tick=1, time_s=0.0, tick_ms=0.1, physics_hz=1000.0, active_nodes=0,
                   bytes_out_per_s=0.0),
        wire.GrabEnded(user=3, reason="released", tick=7),
    ]  # fmt: skip
    assert not any(wire.encode_control(m).startswith(client._FORCES_PREFIX) for m in others)
