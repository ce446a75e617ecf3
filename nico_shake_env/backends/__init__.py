"""Backends: where the audio of a shake comes from.

Each has ``load(capsule, rng=None)``, ``shake(command) -> Recording`` and ``close()``.
"""

from .replay import ReplayBackend
from .sim import SimBackend

__all__ = ["ReplayBackend", "SimBackend"]
