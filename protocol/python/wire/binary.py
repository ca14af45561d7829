"""What every binary frame shares (SPEC §8.1): padding, the size limit, the position arrays."""

from __future__ import annotations

import numpy as np

from .codes import LIMITS
from .errors import ProtocolError

MAX_BINARY = int(LIMITS["max_binary_bytes"])
MAX_NODES = int(LIMITS["max_nodes"])


def pad(length: int) -> int:
    """Zero bytes that bring ``length`` to a multiple of 4 (SPEC §8.1)."""
    return -length % 4


def limit_size(frame: bytes) -> bytes:
    if len(frame) > MAX_BINARY:
        raise ProtocolError("too_large", f"frame of {len(frame)} bytes over {MAX_BINARY}")
    return frame


def positions(node_position: np.ndarray) -> np.ndarray:
    position = np.asarray(node_position)
    if position.size == 0:
        position = position.reshape(0, 3)
    if position.ndim != 2 or position.shape[1] != 3:
        raise ProtocolError("bad_count", f"expected (k, 3) positions, got {position.shape}")
    if not (
        np.issubdtype(position.dtype, np.floating) or np.issubdtype(position.dtype, np.integer)
    ):
        raise ProtocolError("bad_value", f"expected numbers, got {position.dtype}")
    with np.errstate(over="ignore", invalid="ignore"):
        return position.astype(np.float32)


def check_finite(values: np.ndarray, what: str) -> None:
    if not np.isfinite(values).all():
        raise ProtocolError("not_finite", f"a {what} is NaN or infinite")
