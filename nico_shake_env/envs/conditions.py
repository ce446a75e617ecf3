"""The tasks whose conditions change from episode to episode: NicoShakeHurried-v0, an owner in a hurry of their own
each episode, NicoShakeNoisyRoom-v0, a room of its own each hand-over, and the observation they share, which holds
the condition and what the quiet task's rules do not use (the last shake's own evidence, the movements tried)."""

from __future__ import annotations

import math

import numpy as np
from gymnasium.utils import EzPickle

from classifiers.sensing import NOISY_ROOM_CHECKPOINT

from ..audio.mixing import ExternalNoise, room_level_dbfs
from ..backends import ReplayBackend
from ..capsules import MATERIALS
from .shake_v0 import _number
from .shake_v1 import NicoShakeEnvV1

__all__ = ["COST_RANGE", "LOG_PROB_FLOOR", "NOISY_ROOM_GAINS", "ROOM_LEVEL_RANGE_DBFS", "ConditionedShakeEnv",
           "NicoShakeHurriedEnv", "NicoShakeNoisyRoomEnv", "condition_obs"]

COST_RANGE = (0.005, 0.5)  # cost per second observed on a log scale over this range
ROOM_LEVEL_RANGE_DBFS = (-90.0, 0.0)  # room level observed over this range; 0 where the room was not measured
LOG_PROB_FLOOR = 30.0  # a shake's log-probabilities are observed over [-30, 0]
NOISY_ROOM_GAINS = (0.0, 0.2)  # NicoShakeNoisyRoom-v0's external-noise gains, one per hand-over


def condition_obs(cost_per_second: float, room_level_dbfs: float) -> tuple[float, float]:
    """The observed condition, each in [0, 1]: (room level, cost per second)."""
    lo, hi = ROOM_LEVEL_RANGE_DBFS
    level = 0.0 if not math.isfinite(room_level_dbfs) else (room_level_dbfs - lo) / (hi - lo)
    cost = math.log10(max(cost_per_second, COST_RANGE[0]) / COST_RANGE[0]) / math.log10(COST_RANGE[1] / COST_RANGE[0])
    return level, cost


class ConditionedShakeEnv(NicoShakeEnvV1):
    """NicoShake-v1 whose conditions may change from episode to episode, observed: the room's level, heard before
    the first shake, and the cost per second, drawn at reset as ``cost_per_second * 10**u``,
    ``u ~ U[-cost_spread, cost_spread]``; with the last shake's own log-probabilities. The ids' classes below set
    what changes; see :class:`NicoShakeHurriedEnv` for the observation."""

    def __init__(self, *args, cost_spread: float = 0.0, **kwargs) -> None:
        self.cost_spread = _number("cost_spread", cost_spread, 0.0, 2.0)
        self._room_level = math.nan
        super().__init__(*args, **kwargs)
        EzPickle.__init__(self, *args, cost_spread=cost_spread, **kwargs)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed, options=options)
        self._noise_gain, self._room_level = self._hear_room()
        return self._observe(), self._info({}, self._capsule_id_loaded())

    @property
    def changing_condition(self) -> str | None:
        """The ``info`` key of the observed condition that changes from episode to episode (None: none does)."""
        return "cost_per_second" if self.cost_spread > 0 else None

    def _draw_conditions(self) -> None:
        super()._draw_conditions()
        u = float(self.np_random.uniform(-self.cost_spread, self.cost_spread)) if self.cost_spread else 0.0
        self._cost = self.cost_per_second * 10.0 ** u
        self._room_level = math.nan

    def _hear_room(self) -> tuple[float, float]:
        """The episode's (noise gain, room level in dBFS): as recorded with a replayed hand-over that mixes no noise
        of its own (gain 0 and -inf, no external noise, where a recording stored none), else the external noise the
        backend mixes in, listened to with ``np_random`` (:func:`~nico_shake_env.audio.mixing.room_level_dbfs`; NaN,
        not measured, on a backend that mixes none: the robot)."""
        noise = getattr(self.backend, "noise", None)
        if isinstance(self.backend, ReplayBackend) and noise.gain == 0:
            gain, level = self.backend.recorded_room()
            return (0.0, -math.inf) if math.isnan(gain) else (gain, level)
        if not isinstance(noise, ExternalNoise):
            return self._noise_gain, math.nan
        return self._noise_gain, room_level_dbfs(noise, self.np_random)

    def _info(self, terms: dict, capsule_id: str) -> dict:
        return {**super()._info(terms, capsule_id), "room_level_dbfs": self._room_level}

    def _n_obs(self) -> int:
        return super()._n_obs() + 2 + len(MATERIALS)

    def _observe(self) -> np.ndarray:
        evidence = 1.0 + np.maximum(self._shake_log_probs, -LOG_PROB_FLOOR) / LOG_PROB_FLOOR
        obs = np.concatenate([super()._observe(), condition_obs(self._cost, self._room_level), evidence],
                             dtype=np.float32)
        return np.clip(obs, 0.0, 1.0, out=obs)


class NicoShakeHurriedEnv(ConditionedShakeEnv):
    """
    ## Description

    NicoShake-v1 with an owner in a hurry of their own: each episode's cost per second is drawn at reset, from the
    reset's seed, as ``c = cost_per_second * 10**u`` with ``u ~ U[-cost_spread, cost_spread]`` (0.016 to 0.16 per
    second with the defaults), and observed. One agent serves every cost. It replays the quiet task's canonical
    data (``canonical_task``), as NicoShake-v1 does.

    ## Observation Space

    ``Box(0, 1, (19 + M + C,), float32)`` for a grid of ``M`` movements and ``C`` materials (38 with the defaults):

    | index | observation |
    |---|---|
    | 0 .. 16 + M | NicoShake-v1's observation |
    | 17 + M | room level in dBFS, -90 to 0 mapped to 0-1 (0 with no external noise: this task's rooms are quiet) |
    | 18 + M | cost per second, 0.005 to 0.5 on a log scale mapped to 0-1 |
    | 19 + M .. 18 + M + C | the last shake's own log-probabilities (``info["shake_log_probs"]``), -30 to 0 mapped |
    |  | to 0-1 (uniform before any shake) |

    ``info`` adds the episode's ``cost_per_second`` and ``room_level_dbfs``. Actions, rewards, arguments and episode
    end are NicoShake-v1's; ``cost_per_second`` is the median cost, ``cost_spread`` (decades, 0 to 2) its spread.

    ## Version History

    * v0 (current): initial version; simulator 7 and the shipped sensing core ``c87082015349446d``.
    """

    canonical_task = "NicoShake-v1"  # it replays the quiet task's canonical data

    def __init__(self, *args, cost_spread: float = 0.5, **kwargs) -> None:
        super().__init__(*args, cost_spread=cost_spread, **kwargs)


class NicoShakeNoisyRoomEnv(ConditionedShakeEnv):
    """
    ## Description

    NicoShake-v1 in a room of its own each hand-over: external noise at a gain ``g ~ U[0, 0.2]`` mixed into what
    the ears hear (the paper's mixing, signal x (1 - g) + noise x g), heard before the first shake, free of cost,
    as the room's level (the dBFS of 0.5 s of the room, ``info["room_level_dbfs"]``), and observed. Its sensing
    core was trained across those rooms (``classifiers/checkpoints/noisy-room.pt``). On ``"replay"`` its canonical
    data hold each hand-over's gain and level as recorded (``record --noise-gain 0 0.2``); live backends draw the
    gain per episode with the env's generator.

    ## Observation Space

    As :class:`NicoShakeHurriedEnv`'s (38 entries with the defaults), with the room's level measured and the cost
    fixed (``cost_per_second``, 0.05 a second).

    ## Arguments

    NicoShake-v1's; ``sensing`` defaults to the task's core and ``noise_gain`` to ``(0, 0.2)`` on a live backend,
    ``0`` on replay (the recorded rooms: a gain given there is mixed in on top of them).

    ## Version History

    * v0 (current): initial version; simulator 7 and the core ``noisy-room.pt``.
    """

    canonical_task = "NicoShakeNoisyRoom-v0"
    changing_condition = "room_level_dbfs"

    def __init__(self, backend: str = "sim", dataset=None, sensing=None, *, noise_gain=None, **kwargs) -> None:
        if noise_gain is None:
            noise_gain = 0.0 if backend == "replay" else NOISY_ROOM_GAINS
        super().__init__(backend, dataset, str(NOISY_ROOM_CHECKPOINT) if sensing is None else sensing,
                         noise_gain=noise_gain, **kwargs)
