"""One face for every shaking policy: ``reset()`` at the start of an episode, ``act(obs, info) -> action``."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from nico_shake_env import ShakeCommand

__all__ = ["COMMIT", "Policy", "action_of"]

COMMIT = 0  # the commit action of every NicoShake id


class Policy(Protocol):
    """``name`` labels results; ``kind`` is one of fixed, threshold, sprt, vote, rounds, fill-rules, condition-rules,
    infogain, random, learned, oracle."""

    name: str
    kind: str

    def reset(self) -> None: ...

    def act(self, obs: np.ndarray, info: dict) -> int: ...


def action_of(env, command: ShakeCommand) -> int:
    """The env's action index for ``command`` (which must be on its grid)."""
    commands = env.unwrapped.commands
    if command not in commands:
        raise ValueError(f"{command} is not on the env's action grid: {commands}")
    return 1 + commands.index(command)
