"""Backends: where the audio of a shake comes from, all keeping :class:`~.base.Backend`, built by name.

The simulator and the robot are imported when asked for: the simulator brings MuJoCo and the synthesis
(about 100 MiB that a replay process does not need), the robot pypot and sounddevice.
"""

from __future__ import annotations

import inspect
import math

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
    for key, value in kwargs.items():
        if key in _PLAIN and not _PLAIN[key][0](value):
            raise ValueError(f"backend {name!r}: argument {key!r} must be {_PLAIN[key][1]}, got {value!r}")
    return cls(**kwargs)


def _number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


# the backends' plain arguments a user passes through backend_kwargs: (check, what it must be)
_PLAIN = {
    "seed": (lambda v: v is None or (isinstance(v, int) and not isinstance(v, bool) and v >= 0),
             "None or an integer >= 0"),
    "max_angle_deg": (lambda v: _number(v) and 0 <= v <= 90, "a number of degrees within 0-90"),
    "max_frequency_ratio": (lambda v: _number(v) and v >= 1, "a number >= 1"),
    "ego_noise": (lambda v: isinstance(v, bool), "True or False"),
    "background": (lambda v: isinstance(v, bool), "True or False"),
    "dummy_io": (lambda v: isinstance(v, bool), "True or False"),
}


def __getattr__(name: str):
    if name == "SimBackend":
        from .sim import SimBackend

        return SimBackend
    if name == "NicoBackend":
        from .nico import NicoBackend

        return NicoBackend
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
