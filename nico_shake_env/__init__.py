"""nico-shake: active auditory exploration with a simulated (or real) NICO humanoid shaking a capsule."""

from .capsules import CAPSULES, MATERIALS, Capsule, get_capsule
from .commands import ShakeCommand
from .recording import SAMPLE_RATE, Recording

__all__ = ["CAPSULES", "MATERIALS", "SAMPLE_RATE", "Capsule", "Recording", "ShakeCommand", "get_capsule"]
