"""Opaque names for what an agent may tell apart but must not look up (episodes, surveyed homes).

A token is an HMAC of the harness's name under a secret drawn once per process: stable within
a worker (an agent can key its caches by it), meaningless outside it, and never written to a
record. Records keep the real episode and scene ids; agents see only tokens.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets

_SECRET = secrets.token_bytes(16)


def opaque(name: str) -> str:
    """The token of ``name`` in this process (16 hex digits)."""
    return hmac.new(_SECRET, name.encode(), hashlib.sha256).hexdigest()[:16]
