"""Gymnasium environments."""

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator

from .conditions import NicoShakeHurriedEnv, NicoShakeNoisyRoomEnv
from .shake_v0 import NicoShakeEnv
from .shake_v1 import NicoShakeEnvV1

__all__ = ["NicoShakeEnv", "NicoShakeEnvV1", "NicoShakeHurriedEnv", "NicoShakeNoisyRoomEnv", "env_class"]


def env_class(env_id: str) -> type:
    """The class a registered env id makes (its entry point, loaded)."""
    entry = gym.spec(env_id).entry_point
    return entry if callable(entry) else load_env_creator(entry)
