"""Backends: where the audio of a shake comes from. Each has ``load(capsule)``, ``shake(command)``, ``close()``."""

from .sim import SimBackend

__all__ = ["SimBackend"]
