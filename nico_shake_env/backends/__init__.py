"""Backends: where the audio of a shake comes from.

Each has ``load(capsule, rng=None)``, ``shake(command) -> Recording`` and ``close()``.
"""

from .replay import ReplayBackend

__all__ = ["NicoBackend", "ReplayBackend", "SimBackend"]


def __getattr__(name: str):
    # Imported when asked for: the simulator brings MuJoCo and the synthesis (about 100 MiB that a replay
    # process does not need), the robot pypot and sounddevice.
    if name == "SimBackend":
        from .sim import SimBackend

        return SimBackend
    if name == "NicoBackend":
        from .nico import NicoBackend

        return NicoBackend
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
