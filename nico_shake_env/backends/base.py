"""The one contract every backend keeps: what the env and the recorder may ask of where the audio comes from."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from ..capsules import Capsule
from ..commands import ShakeCommand
from ..recording import Recording

__all__ = ["Backend"]


@runtime_checkable
class Backend(Protocol):
    """A source of shakes: the simulator, a replayed dataset, or the real robot.

    Attributes
    ----------
    name : str
        ``"sim"``, ``"replay"`` or ``"nico"``: the name :func:`~nico_shake_env.backends.make_backend` builds it by.
    sample_rate : int
        Of every :class:`~nico_shake_env.Recording` it returns.
    sim_version : str or None
        The simulator version its audio comes from; None for robot or imported audio.
    capsule_ids : tuple of str
        The capsules it can be loaded with.
    handover : int or None
        The recorded hand-over being replayed; None where every ``load`` is a new hand-over (simulator, robot).
    settings : dict
        What a dataset recorded from it, or a result computed on it, must say about it.
    """

    name: str
    sample_rate: int
    handover: int | None

    @property
    def sim_version(self) -> str | None: ...

    @property
    def capsule_ids(self) -> tuple[str, ...]: ...

    @property
    def settings(self) -> dict: ...

    def check_commands(self, commands: Sequence[ShakeCommand], capsule_ids: Sequence[str] | None = None) -> None:
        """Refuse, before any episode, commands it cannot serve (for ``capsule_ids``, default all): ValueError."""

    def load(self, capsule: Capsule | str, rng: np.random.Generator | None = None, *,
             noise_gain: float | None = None, handover: int | None = None) -> None:
        """Hand ``capsule`` over; later draws come from ``rng``; external noise at ``noise_gain`` (None: unchanged).

        ``handover``: replay plays that recorded hand-over (None: one drawn from ``rng``); a live backend makes a
        new hand-over whatever it is."""

    def shake(self, command: ShakeCommand) -> Recording:
        """Shake the loaded capsule as ``command`` says: one segment of audio per shake."""

    def render(self) -> np.ndarray | None:
        """The scene as uint8 (h, w, 3), or None where there is nothing to show."""

    def close(self) -> None:
        """Release what it holds (renderer, motors, streams); safe to call twice."""
