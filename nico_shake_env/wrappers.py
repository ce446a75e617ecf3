"""Other faces of NicoShake-v0."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["ContinuousShake"]


class ContinuousShake(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """A ``Box(-1, 1, (4,))`` action for SAC and TD3: ``[commit, angle, frequency, count]``.

    ``commit > 0`` commits; otherwise the other three, each mapped linearly from [-1, 1] onto the range of
    the env's grid, pick the nearest grid command. An action outside the box is an error.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ActionWrapper.__init__(self, env)
        commands = env.unwrapped.commands
        self._grid = np.array([(c.angle_deg, c.frequency_hz, c.count) for c in commands], dtype=np.float64)
        self._lo, self._hi = self._grid.min(axis=0), self._grid.max(axis=0)
        span = np.where(self._hi > self._lo, self._hi - self._lo, 1.0)
        self._unit_grid = (self._grid - self._lo) / span
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)

    def action(self, action) -> int:
        action = np.asarray(action, dtype=np.float32)
        if action.shape != (4,) or not np.all(np.isfinite(action)) or not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is outside the action space {self.action_space}")
        if action[0] > 0:
            return 0
        wanted = (action[1:].astype(np.float64) + 1) / 2
        return 1 + int(np.argmin(np.sum((self._unit_grid - wanted) ** 2, axis=1)))
