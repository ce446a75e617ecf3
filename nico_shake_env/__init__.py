"""nico-shake: active auditory exploration with a simulated (or real) NICO humanoid shaking a capsule."""

from gymnasium.envs.registration import register

from .capsules import CAPSULES, MATERIALS, Capsule, get_capsule
from .commands import ShakeCommand
from .recording import SAMPLE_RATE, Recording
from .version import DEFAULT_ENV_ID, SIM_VERSION

__all__ = ["CAPSULES", "DEFAULT_ENV_ID", "MATERIALS", "SAMPLE_RATE", "SIM_VERSION", "Capsule", "Recording",
           "ShakeCommand", "get_capsule"]

# Gymnasium >= 1.0 has no plugin entry point: registering here makes gym.make("nico_shake_env:NicoShake-v1")
# work without a prior import.
register(id="NicoShake-v0", entry_point="nico_shake_env.envs.shake_v0:NicoShakeEnv")
register(id="NicoShake-v1", entry_point="nico_shake_env.envs.shake_v1:NicoShakeEnvV1")
register(id="NicoShakeHurried-v0", entry_point="nico_shake_env.envs.conditions:NicoShakeHurriedEnv")
register(id="NicoShakeNoisyRoom-v0", entry_point="nico_shake_env.envs.conditions:NicoShakeNoisyRoomEnv")
