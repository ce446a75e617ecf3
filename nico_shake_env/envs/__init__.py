"""Gymnasium environments."""

from .shake_v0 import NicoShakeEnv
from .shake_v1 import NicoShakeEnvV1

__all__ = ["NicoShakeEnv", "NicoShakeEnvV1"]
