"""Backends: where the audio of a shake comes from, all keeping :class:`~.base.Backend`, built by name.

The simulator and the robot are imported when asked for: the simulator brings MuJoCo and the synthesis
(about 100 MiB that a replay process does not need), the robot pypot and sounddevice.
"""

from __future__ import annotations

import inspect

from .base import Backend
from .replay import ReplayBackend

__all__ = ["BACKENDS", "Backend", "NicoBackend", "ReplayBackend", "SimBackend", "make_backend"]

BACKENDS = ("sim", "replay", "nico")


def make_backend(name: str, **kwargs) -> Backend:
    """The backend called ``name`` (one of :data:`BACKENDS`), made with ``kwargs``: plain data only.

    ``"sim"``: :class:`~.sim.SimBackend`; ``"replay"``: :class:`~.replay.ReplayBackend` (``dataset_dir``
    required); ``"nico"``: :class:`~.nico.NicoBackend` (``dummy_io=True, audio_file=PATH, operator="none"`` is the
    dry run).
    """
    if name == "sim":
        from .sim import SimBackend as cls
    elif name == "replay":
        if kwargs.get("dataset_dir") is None:
            raise ValueError("backend 'replay' needs a dataset folder (the env's dataset=DIR)")
        cls = ReplayBackend
    elif name == "nico":
        from .nico import NicoBackend as cls
    else:
        raise ValueError(f"unknown backend {name!r}; valid: {', '.join(BACKENDS)}")
    accepted = set(inspect.signature(cls).parameters)
    if unknown := sorted(set(kwargs) - accepted):
        raise ValueError(f"backend {name!r} takes no argument {unknown}; it takes {sorted(accepted)}")
    return cls(**kwargs)


def __getattr__(name: str):
    if name == "SimBackend":
        from .sim import SimBackend

        return SimBackend
    if name == "NicoBackend":
        from .nico import NicoBackend

        return NicoBackend
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
