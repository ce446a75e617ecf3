"""Other faces of the NicoShake envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .capsules import MATERIALS

__all__ = ["BeliefNoise", "ContinuousShake"]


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


class BeliefNoise(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Training-time augmentation: the observed material belief perturbed in log-odds by N(0, ``sigma``^2).

    Replayed clips give every hand-over the same few exact beliefs, so a policy can learn those values of its
    training hand-overs instead of what they mean; perturbing them hides the exact values and keeps their sense.
    Observation entries 0-9 (the probabilities) are renormalised, and NicoShake-v1's entropy (entry 16) follows
    them; the rest is left as it is. The noise comes from a Generator seeded with the seed the env is reset with.
    """

    def __init__(self, env: gym.Env, sigma: float = 0.5) -> None:
        from .envs import NicoShakeEnvV1
        from .envs.shake_v0 import N_OBS

        gym.utils.RecordConstructorArgs.__init__(self, sigma=sigma)
        gym.ObservationWrapper.__init__(self, env)
        if not sigma >= 0:
            raise ValueError(f"sigma must be at least 0, got {sigma!r}")
        self.sigma = float(sigma)
        self._entropy_at = N_OBS if isinstance(env.unwrapped, NicoShakeEnvV1) else None
        self._rng = np.random.default_rng(0)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        return super().reset(seed=seed, options=options)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        if self.sigma == 0:
            return observation
        obs = np.array(observation, dtype=np.float32)
        n = len(MATERIALS)
        logits = np.log(np.maximum(obs[:n], 1e-6)) + self.sigma * self._rng.standard_normal(n)
        p = np.exp(logits - logits.max())
        p /= p.sum()
        obs[:n] = p
        if self._entropy_at is not None:
            obs[self._entropy_at] = -np.sum(p * np.log(np.maximum(p, 1e-12))) / np.log(n)
        return obs
