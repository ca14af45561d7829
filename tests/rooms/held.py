"""What a client holds after applying state frames, with the decoder (tests of rooms)."""

import wire


def apply_frames(frames, rest32, held=None):
    """``held`` (float32 positions, m, or None before a snapshot) after decoding and applying
    each of ``frames`` as a client does: a snapshot starts again from rest."""
    for data in frames:
        frame = wire.decode_binary(data)
        if frame.kind == "snapshot":
            held = rest32.copy()
        frame.apply_to(held, rest32)
    return held
