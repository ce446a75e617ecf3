"""NicoShake-v1: NicoShake-v0 with what an adaptive policy needs to see: how sure the belief is, and where it
has shaken already."""

from __future__ import annotations

import numpy as np

from ..capsules import MATERIALS
from .shake_v0 import N_OBS, NicoShakeEnv

__all__ = ["NicoShakeEnvV1"]


class NicoShakeEnvV1(NicoShakeEnv):
    """
    ## Description

    As :class:`~nico_shake_env.envs.shake_v0.NicoShakeEnv` (actions, rewards, arguments, episode end), with a
    richer observation.

    ## Observation Space

    ``Box(0, 1, (17 + M,), float32)`` for a grid of ``M`` movements (angle x frequency; 26 with the defaults):

    | index | observation |
    |---|---|
    | 0-15 | NicoShake-v0's observation |
    | 16 | entropy of the material belief / log(10) |
    | 17 .. 16 + M | shakes so far at each movement of ``movements`` / the shake budget |

    ## Version History

    * v1 (cbe74de, current): the observation adds the belief's entropy and the shakes per movement.
    * v0 (5a9dd1c): initial version.

    Both run simulator 7 (``SIM_VERSION``, ac9d639) and the shipped sensing core ``c87082015349446d`` (its
    fingerprint id; 889da51). Simulators 1-6 and their cores ran under these ids without a bump; see
    docs/changelog.md and :class:`~nico_shake_env.envs.shake_v0.NicoShakeEnv`.
    """

    def _n_obs(self) -> int:
        return N_OBS + 1 + len(self.movements)

    def _observe(self) -> np.ndarray:
        p = self._belief.probs
        entropy = -np.sum(p * np.log(np.maximum(p, 1e-12))) / np.log(len(MATERIALS))
        shakes = [self._shakes_by_movement[m] / self.shake_budget for m in self.movements]
        obs = np.concatenate([super()._observe(), [entropy], shakes], dtype=np.float32)
        return np.clip(obs, 0.0, 1.0, out=obs)
