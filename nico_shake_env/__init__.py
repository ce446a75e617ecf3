"""nico-shake: active auditory exploration with a simulated (or real) NICO humanoid shaking a capsule."""

from .capsules import CAPSULES, MATERIALS, Capsule, get_capsule
from .commands import ShakeCommand
from .recording import SAMPLE_RATE, Recording
from .version import SIM_VERSION

__all__ = ["CAPSULES", "MATERIALS", "SAMPLE_RATE", "SIM_VERSION", "Capsule", "Recording", "ShakeCommand", "get_capsule"]
