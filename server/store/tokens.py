"""Secrets handed to people (operator, instructor, invitation and resume tokens): random, and
kept only as their SHA-256.

A token has 192 random bits, so a fast hash is enough: nothing can be guessed from it, and
looking a token up by its hash takes the same time whatever the token (no comparison of
secrets in Python).
"""

from __future__ import annotations

import hashlib
import secrets

#: Random bytes in a token (32 URL-safe characters).
TOKEN_BYTES = 24


def new_token() -> str:
    return secrets.token_urlsafe(TOKEN_BYTES)


def token_hash(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8", "replace")).hexdigest()


def new_id(prefix: str) -> str:
    """A public id (not a secret): ``prefix`` and 12 hex digits."""
    return f"{prefix}_{secrets.token_hex(6)}"
