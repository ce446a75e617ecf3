"""Gymnasium environments."""

from .shake_v0 import NicoShakeEnv

__all__ = ["NicoShakeEnv"]
