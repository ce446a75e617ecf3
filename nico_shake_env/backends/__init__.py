"""Backends: where the audio of a shake comes from.

Each has ``load(capsule, rng=None)``, ``shake(command) -> Recording`` and ``close()``.
"""

from .replay import ReplayBackend
from .sim import SimBackend

__all__ = ["NicoBackend", "ReplayBackend", "SimBackend"]


def __getattr__(name: str):
    # The robot backend imports pypot and sounddevice: only when it is asked for.
    if name == "NicoBackend":
        from .nico import NicoBackend

        return NicoBackend
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
