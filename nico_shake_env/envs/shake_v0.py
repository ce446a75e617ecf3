"""NicoShake-v0: shake a capsule, listen, and commit to what is inside."""

from __future__ import annotations

import copy
import itertools
import math
import numbers
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from classifiers import SensingCore

from ..backends import BACKENDS, ReplayBackend, make_backend
from ..capsules import CAPSULES, MATERIALS, get_capsule
from ..commands import (
    ANGLE_RANGE_DEG,
    COUNT_RANGE,
    DEFAULT_ANGLES_DEG,
    DEFAULT_COUNTS,
    DEFAULT_FREQUENCIES_HZ,
    FREQUENCY_RANGE_HZ,
    ShakeCommand,
)
from ..dataset import DatasetError
from ..package_data import canonical_path
from ..recording import Recording
from ..version import DEFAULT_ENV_ID, check_same_simulator
from . import embeddings
from .frame import render_frame

__all__ = ["NicoShakeEnv"]

WEIGHT_SCALE_G = 70.0  # the heaviest capsule holds 61.8 g; weights are observed as a share of 70 g
N_OBS = len(MATERIALS) + 6
RESET_OPTIONS = ("capsule", "handover")


class NicoShakeEnv(gym.Env, EzPickle):
    """
    ## Description

    The NICO humanoid holds a capsule next to its ear. Each step it either shakes the capsule (a wrist tilt,
    an elbow frequency and a number of shakes) or commits to an answer. A recurrent sensing core (the
    paper's networks made streaming) listens to every shake and keeps a belief about the capsule's
    material (10 classes) and fill weight; the agent sees that belief and learns how to shake and when it
    has heard enough: the dynamic exploration that Eppe et al. (IROS 2018) propose as future work.

    ## Action Space

    ``Discrete(1 + A * F * C)``: action 0 commits; action ``1 + ((a * F) + f) * C + c`` shakes with angle
    ``angles[a]``, frequency ``frequencies[f]`` and count ``counts[c]``. ``decode_action(a)`` returns the
    :class:`~nico_shake_env.ShakeCommand`. With the defaults (3 angles, 3 frequencies, counts 1 and 2)
    that is ``Discrete(19)``. ``wrappers.ContinuousShake`` offers a ``Box(-1, 1, (4,))`` face for SAC/TD3.

    ## Observation Space

    ``Box(0, 1, (16,), float32)``:

    | index | observation |
    |---|---|
    | 0-9 | material probabilities, in ``MATERIALS`` order |
    | 10 | weight estimate / 70 g |
    | 11 | weight uncertainty (std) / 70 g |
    | 12 | share of the shake budget spent |
    | 13 | seconds of shaking so far / the longest the budget allows (all of it at the lowest frequency) |
    | 14 | wrist angle of the last shake / 90 degrees (0 before any) |
    | 15 | frequency of the last shake, 0.5-2 Hz mapped to 0-1 (0 before any) |

    ## Rewards

    Every shaking step costs ``cost_per_second`` times its duration in seconds (``reward_shake``). On commit,
    ``reward_material`` is +1 for the right material and ``-wrong_penalty`` for a wrong one, and
    ``reward_weight`` is ``-weight_error_weight * |predicted - true| / true`` (0 where the weight is unknown).
    Every term is in ``info``, with the episode's ``cost_per_second``, the belief (``probs``, ``predicted_material``,
    ``predicted_weight_g``, ``weight_std_g``) and ``shake_log_probs``, the core's log-probabilities (10,) for the
    last shake heard alone (uniform before any): that shake's own evidence.

    ## Starting State

    ``reset`` hands a capsule to the robot: ``options["capsule"]`` or one drawn uniformly from ``capsules``
    with the env's ``np_random``; a replay backend plays one recorded hand-over of it, ``options["handover"]``
    or one drawn with the same generator (``info["handover"]``; None on the live backends). With
    ``noise_gain=(low, high)`` the episode's noise gain is drawn uniformly from that range with the same
    generator (``info["noise_gain"]``). The sensing core starts from its prior (uniform materials, the training
    set's mean weight).

    ## Episode End

    Terminated when the agent commits, or when the shake budget is spent (which commits; a command whose
    count exceeds what is left runs only the remaining shakes, and ``info["shakes_clipped"]`` says how many
    were dropped). ``truncated`` only comes from a ``TimeLimit`` wrapper.

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``backend`` | ``"sim"`` | ``"sim"``, ``"replay"`` or ``"nico"`` (:func:`~nico_shake_env.backends.make_backend`) |
    | ``backend_kwargs`` | ``None`` | more arguments of the backend, plain data (``{"dummy_io": True, ...}``) |
    | ``dataset`` | ``None`` | a dataset folder for ``"replay"``; ``None``: the canonical agent-train data |
    | ``sensing`` | ``None`` | a checkpoint path, or a ``SensingCore`` (copied); ``None``: the shipped one |
    | ``capsules`` | all the backend holds | capsule ids to draw from (at least one) |
    | ``angles``, ``frequencies``, ``counts`` | ``(0, 45, 90)``, ``(0.75, 1, 1.5)``, ``(1, 2)`` | the action grid |
    | ``shake_budget`` | 8 | shakes per episode |
    | ``cost_per_second`` | 0.05 | the reward per second of shaking is minus this, >= 0 (as "Learning When to Stop") |
    | ``weight_error_weight`` | 0.5 | weight of the relative weight error on commit |
    | ``wrong_penalty`` | 1.0 | reward ``-wrong_penalty`` for a wrong material |
    | ``noise_gain`` | 0 | the paper's external noise at gain g, or ``(low, high)``: g drawn per episode |
    | ``noise_dir`` | shipped clips | folder of external-noise clips |
    | ``render_mode`` | ``None`` | ``"rgb_array"`` |

    ## Version History

    An id's number goes up when its observation, actions, rewards, episode rules, or the simulator or sensing core
    it runs by default change.

    * v1 (cbe74de, current): :class:`~nico_shake_env.envs.shake_v1.NicoShakeEnvV1`, this observation plus the
      belief's entropy and the shakes per movement.
    * v0 (5a9dd1c): initial version.

    Both run simulator 7 (``SIM_VERSION``, ac9d639) and the shipped sensing core ``c87082015349446d`` (its
    fingerprint id; 889da51). Simulators 1-6 and their cores ran under these ids without a bump, as did two changes
    to v0 before v1 (observation 13 scaled to the grid's longest episode, 5866e24; a replay episode one recorded
    hand-over, c564aa6); see docs/changelog.md.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}
    canonical_task = DEFAULT_ENV_ID  # whose canonical data replay plays when no dataset is given

    def __init__(
        self,
        backend: str = "sim",
        dataset: str | Path | None = None,
        sensing: str | Path | object | None = None,
        capsules: Sequence[str] | None = None,
        angles: Sequence[float] = DEFAULT_ANGLES_DEG,
        frequencies: Sequence[float] = DEFAULT_FREQUENCIES_HZ,
        counts: Sequence[int] = DEFAULT_COUNTS,
        shake_budget: int = 8,
        cost_per_second: float = 0.05,
        weight_error_weight: float = 0.5,
        wrong_penalty: float = 1.0,
        noise_gain: float | Sequence[float] = 0.0,
        noise_dir: str | Path | None = None,
        render_mode: str | None = None,
        backend_kwargs: dict | None = None,
    ) -> None:
        EzPickle.__init__(self, backend, dataset, sensing, capsules, angles, frequencies, counts, shake_budget,
                          cost_per_second, weight_error_weight, wrong_penalty, noise_gain, noise_dir, render_mode,
                          backend_kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        # every argument is checked here, before the sensing core is loaded and the backend is built
        capsules = _capsule_ids(capsules)
        grid = (_axis("angles", angles, ANGLE_RANGE_DEG), _axis("frequencies", frequencies, FREQUENCY_RANGE_HZ),
                _axis("counts", counts, COUNT_RANGE, integer=True))
        self.shake_budget = _number("shake_budget", shake_budget, 1, integer=True)
        # negative, these would reward shaking for its own sake, a wrong answer, a wrong weight
        self.cost_per_second = _number("cost_per_second", cost_per_second, 0.0)
        self.wrong_penalty = _number("wrong_penalty", wrong_penalty, 0.0)
        self.weight_error_weight = _number("weight_error_weight", weight_error_weight, 0.0)
        self.noise_range = _noise_range(noise_gain)
        self.render_mode = render_mode
        self.commands = tuple(ShakeCommand(a, f, c) for a, f, c in itertools.product(*grid))
        self.movements = tuple(dict.fromkeys((c.angle_deg, c.frequency_hz) for c in self.commands))
        self.sensing = _make_sensing(sensing)
        if backend == "replay" and dataset is None:
            dataset = canonical_path(self.canonical_task, "agent-train")
        self.backend = _make_backend(backend, backend_kwargs, dataset, self.noise_range[1], noise_dir)
        try:
            check_same_simulator((self.sensing.fingerprint or {}).get("sim_version"), self.backend.sim_version,
                                 what=f"the {self.backend.name} backend's audio")
            held = self.backend.capsule_ids
            ids = capsules if capsules is not None else held
            if missing := [c for c in ids if c not in held]:
                raise ValueError(f"capsules {missing} are not among the {self.backend.name} backend's; it holds "
                                 f"{list(held)}")
            self.backend.check_commands(self.commands, ids)
        except BaseException:
            self.backend.close()
            raise
        self.capsule_ids = ids
        self._noise_gain, self._cost = self.noise_range[1], self.cost_per_second
        self.action_space = spaces.Discrete(1 + len(self.commands))
        self.observation_space = spaces.Box(0.0, 1.0, shape=(self._n_obs(),), dtype=np.float32)
        self._max_seconds = self.shake_budget / min(c.frequency_hz for c in self.commands)
        self._done = True
        self._last: Recording | None = None
        # shake embeddings of replayed clips by clip key: shared by every env of this process with these weights,
        # and kept beside the replayed dataset for the next process
        self._weights = embeddings.weights_key(self.sensing)
        self._replayed = self.backend.dataset if isinstance(self.backend, ReplayBackend) else None
        if self._replayed is not None:
            try:
                _check_catalogued(self._replayed)
            except BaseException:
                self.backend.close()
                raise
        self._core_settings = embeddings.core_settings(self.sensing)
        self._encoded = embeddings.store(self._weights, self._replayed, settings=self._core_settings)
        if self._replayed is not None and not self._replayed.has_audio:
            _check_embedded(self._replayed, embeddings.missing(self._weights, self._replayed,
                                                               settings=self._core_settings))

    # ---- the action grid ---------------------------------------------------------------------------------
    def decode_action(self, action: int) -> ShakeCommand | None:
        """The command of a shaking action, ``None`` for action 0 (commit)."""
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is outside the action space {self.action_space}")
        return None if int(action) == 0 else self.commands[int(action) - 1]

    def action_masks(self) -> np.ndarray:
        """For MaskablePPO: committing, and every command that fits in what is left of the budget (bool (n,))."""
        left = self.shake_budget - getattr(self, "_shakes", 0)
        return np.array([True] + [c.count <= left for c in self.commands], dtype=bool)

    # ---- the Gymnasium API -------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = _reset_options(options)
        capsule_id = options.get("capsule")
        if capsule_id is None:
            capsule_id = self.capsule_ids[int(self.np_random.integers(len(self.capsule_ids)))]
        elif capsule_id not in self.capsule_ids:
            raise ValueError(f"options['capsule'] {capsule_id!r} is not one of this env's capsules: "
                             f"{list(self.capsule_ids)}")
        self._capsule = _known_capsule(capsule_id)
        self._draw_conditions()
        self.backend.load(capsule_id, rng=self.np_random, noise_gain=self._noise_gain, handover=options.get("handover"))
        self._belief = _sound(self.sensing.reset())
        self._shake_log_probs = np.full(len(MATERIALS), -math.log(len(MATERIALS)))
        self._shakes = 0
        self._shakes_by_movement = dict.fromkeys(self.movements, 0)
        self._seconds = 0.0
        self._last_command: ShakeCommand | None = None
        self._last = None
        self._done = False
        return self._observe(), self._info({}, capsule_id)

    def step(self, action):
        if self._done:
            raise RuntimeError("step() called on a finished episode: call reset() first")
        command = self.decode_action(action)
        terms = {"reward_shake": 0.0, "reward_material": 0.0, "reward_weight": 0.0, "shakes_clipped": 0}
        if command is not None:
            left = self.shake_budget - self._shakes
            if command.count > left:
                terms["shakes_clipped"] = command.count - left
                command = ShakeCommand(command.angle_deg, command.frequency_hz, left)
            self._listen(command)
            terms["reward_shake"] = -self._cost * command.duration_s
        commit = command is None or self._shakes >= self.shake_budget
        if commit:
            terms.update(self.answer_terms())
            self._done = True
        reward = terms["reward_shake"] + terms["reward_material"] + terms["reward_weight"]
        info = self._info(terms, self._capsule_id_loaded())
        if commit:
            info["is_success"] = bool(info["predicted_material"] == info["material"])
        return self._observe(), float(reward), commit, False, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        scene = self.backend.render()
        if self._last is None:
            return render_frame(scene, None, self._belief.probs, MATERIALS)
        last = self._last.shake(len(self._last.segments) - 1)
        return render_frame(scene, last, self._belief.probs, MATERIALS, self._last.sample_rate)

    def close(self) -> None:
        if self._replayed is not None:
            embeddings.save(self._weights, self._replayed, settings=self._core_settings)
        self.backend.close()

    def last_recording(self) -> Recording | None:
        """The audio (and arm data) of the last shaking step, or ``None``."""
        return self._last

    # ---- internals ---------------------------------------------------------------------------------------
    def _listen(self, command: ShakeCommand) -> None:
        rec = self.backend.shake(command)
        for i in range(len(rec.segments)):
            if rec.clip_ids is not None:
                # A replayed clip sounds the same every time: encode it once (the replay speed comes from here).
                clip = rec.clip_ids[i]
                if clip not in self._encoded:
                    self._encoded[clip] = self.sensing.encode(rec.shake(i), rec.sample_rate)
                embedding = self._encoded[clip]
            else:
                embedding = self.sensing.encode(rec.shake(i), rec.sample_rate)
            self._belief = _sound(self.sensing.update_encoded(embedding))
            self._shake_log_probs = self.sensing.alone(embedding)
        self._shakes += command.count
        self._shakes_by_movement[(command.angle_deg, command.frequency_hz)] += command.count
        self._seconds += command.duration_s
        self._last_command = command
        self._last = rec

    def _draw_conditions(self) -> None:
        """The episode's conditions, drawn with ``np_random`` at reset: its noise gain, and the cost per second."""
        low, high = self.noise_range
        self._noise_gain = float(self.np_random.uniform(low, high)) if high > low else low
        self._cost = self.cost_per_second

    def answer_terms(self) -> dict:
        """The reward terms committing now would give (``reward_material``, ``reward_weight``), without
        committing: what an offline reading of many stopping rules off one trajectory needs."""
        capsule = self._capsule
        if capsule is None:
            return {"reward_material": 0.0, "reward_weight": 0.0}
        right = MATERIALS[int(np.argmax(self._belief.probs))] == capsule.material
        error = abs(self._belief.weight_g - capsule.weight_g) / capsule.weight_g
        return {"reward_material": 1.0 if right else -self.wrong_penalty,
                "reward_weight": -self.weight_error_weight * error}

    def _capsule_id_loaded(self) -> str:
        return self._capsule.id if self._capsule else ""

    def _n_obs(self) -> int:
        return N_OBS

    def _observe(self) -> np.ndarray:
        b, c = self._belief, self._last_command
        obs = np.empty(N_OBS, dtype=np.float32)
        obs[: len(MATERIALS)] = b.probs
        lo, hi = FREQUENCY_RANGE_HZ
        obs[len(MATERIALS):] = (
            b.weight_g / WEIGHT_SCALE_G,
            b.weight_std_g / WEIGHT_SCALE_G,
            self._shakes / self.shake_budget,
            self._seconds / self._max_seconds,
            0.0 if c is None else c.angle_deg / 90.0,
            0.0 if c is None else (c.frequency_hz - lo) / (hi - lo),
        )
        return np.clip(obs, 0.0, 1.0, out=obs)

    def _info(self, terms: dict, capsule_id: str) -> dict:
        b, capsule = self._belief, self._capsule
        return {
            "capsule": capsule_id,
            "material": capsule.material if capsule else "",
            "weight_g": capsule.weight_g if capsule else math.nan,
            "predicted_material": MATERIALS[int(np.argmax(b.probs))],
            "probs": b.probs.copy(),
            "predicted_weight_g": float(b.weight_g),
            "weight_std_g": float(b.weight_std_g),
            "shakes": self._shakes,
            "seconds": float(self._seconds),
            "cost_per_second": self._cost,
            "shake_log_probs": self._shake_log_probs.copy(),
            "noise_gain": self._noise_gain,
            "handover": self.backend.handover,
            **terms,
        }


def _known_capsule(capsule_id: str):
    try:
        return get_capsule(capsule_id)
    except ValueError:
        return None  # an imported or robot capsule: its true contents are not known here


def _number(name: str, value, low: float, high: float = math.inf, *, integer: bool = False) -> float | int:
    """``value`` as a float (an int with ``integer``) in [low, high]; else a ValueError naming ``name`` and it.

    Bools, strings, nan and inf are refused; numpy numbers are fine."""
    kind = numbers.Integral if integer else numbers.Real
    if isinstance(value, kind) and not isinstance(value, bool) and math.isfinite(value) and low <= value <= high:
        return int(value) if integer else float(value)
    bounds = f"at least {low:g}" + (f" and at most {high:g}" if high < math.inf else "")
    raise ValueError(f"{name} must be {bounds}, {'an integer' if integer else 'a finite number'} (not a bool); "
                     f"got {value!r}")


def _numbers(name: str, values, low: float, high: float, *, integer: bool = False) -> tuple:
    """A sequence (or 1-d array) of numbers, each checked by :func:`_number` as ``name[i]``."""
    if isinstance(values, np.ndarray):
        values = values.tolist()  # 0-d: a scalar, refused below; 2-d: rows, refused by _number
    if isinstance(values, str) or not isinstance(values, Sequence):
        raise ValueError(f"{name} must be a sequence of numbers, got {values!r}")
    return tuple(_number(f"{name}[{i}]", v, low, high, integer=integer) for i, v in enumerate(values))


def _repeated(items: Sequence) -> list:
    """The items of ``items`` that it holds more than once, each once, in order."""
    return list(dict.fromkeys(x for i, x in enumerate(items) if x in items[:i]))


def _axis(name: str, values, bounds: tuple[float, float], *, integer: bool = False) -> tuple:
    """One axis of the action grid (``angles``, ``frequencies``, ``counts``): distinct numbers in ``bounds``."""
    axis = _numbers(name, values, *bounds, integer=integer)
    if not axis:
        raise ValueError(f"{name} must hold at least one value, got {values!r}")
    if twice := _repeated(axis):
        raise ValueError(f"{name} must not hold a value twice: {twice} repeated in {values!r}")
    return axis


def _capsule_ids(capsules: Sequence[str] | None) -> tuple[str, ...] | None:
    """``capsules`` as a tuple: at least one id, none twice (``None``: every capsule the backend holds)."""
    if capsules is None:
        return None
    if isinstance(capsules, str):
        raise ValueError(f"capsules must be a sequence of capsule ids, not one string: got {capsules!r}")
    ids = tuple(capsules)
    if not ids:
        raise ValueError("capsules must name at least one capsule (None: every capsule the backend holds)")
    if twice := _repeated(ids):
        raise ValueError(f"capsules must not name a capsule twice: {twice} repeated in {list(ids)}")
    return ids


def _noise_range(noise_gain) -> tuple[float, float]:
    """``g`` or ``(low, high)`` as ``(low, high)``, each in [0, 1]."""
    if isinstance(noise_gain, numbers.Number):
        gain = _number("noise_gain", noise_gain, 0.0, 1.0)
        return gain, gain
    gains = _numbers("noise_gain", noise_gain, 0.0, 1.0)
    if len(gains) != 2 or gains[0] > gains[1]:
        raise ValueError(f"noise_gain must be a gain or a (low, high) pair with 0 <= low <= high <= 1, "
                         f"got {noise_gain!r}")
    return gains


def _make_backend(name, backend_kwargs, dataset, noise_gain, noise_dir):
    """Backend ``name`` made with ``backend_kwargs`` (``dataset`` for replay), its external noise at ``noise_gain``."""
    if not isinstance(name, str):
        raise TypeError(f"backend must be a name ({', '.join(BACKENDS)}) with its arguments in backend_kwargs, so "
                        f"env.spec can make the env again; got a {type(name).__name__}")
    kwargs = dict(backend_kwargs or {})
    for key in ("noise_gain", "noise_dir", "dataset_dir"):
        if key in kwargs:
            raise ValueError(f"backend_kwargs[{key!r}]: give it as the env's own argument "
                             f"({'dataset' if key == 'dataset_dir' else key}=...)")
    if dataset is not None:
        if not isinstance(dataset, str | os.PathLike):
            raise ValueError(f"dataset must be a folder path (a str or os.PathLike), got a {type(dataset).__name__}: "
                             f"{dataset!r}")
        if name != "replay":
            raise ValueError(f"dataset is for backend='replay', not {name!r}")
        kwargs["dataset_dir"] = dataset
    return make_backend(name, noise_gain=noise_gain, noise_dir=noise_dir, **kwargs)


def _make_sensing(sensing):
    if sensing is None:
        core = SensingCore.load_default()
    elif isinstance(sensing, str | Path):
        core = SensingCore.load(sensing)
    else:
        core = copy.deepcopy(sensing)  # one core per env: envs of a vector env must not share recurrent state
    if tuple(core.labels) != MATERIALS:
        raise ValueError(f"sensing core {sensing!r} has labels {list(core.labels)}; NicoShake observes the ten "
                         f"materials {list(MATERIALS)} in that order: train it on simulated or robot data of them")
    return core


def _check_embedded(dataset, missing: list[int]) -> None:
    """Refuse to replay a dataset without audio whose embeddings of this core's clips are not all there."""
    if missing:
        command = dataset.info.get("record_command", "python -m nico_shake_env.record ...")
        raise DatasetError(f"{dataset.where(missing[0])} and {len(missing) - 1} more clips: this dataset holds "
                           "shake embeddings of another sensing core and no audio; replay it with the core it was "
                           f"made for, or record its audio with `{command}`")


def _reset_options(options) -> dict:
    """``reset``'s ``options``: None or a dict with no keys but :data:`RESET_OPTIONS`."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"reset options must be a dict (keys {', '.join(RESET_OPTIONS)}) or None, "
                         f"got a {type(options).__name__}: {options!r}")
    if unknown := [k for k in options if k not in RESET_OPTIONS]:
        raise ValueError(f"reset options {unknown} unknown; the valid keys are {', '.join(map(repr, RESET_OPTIONS))}")
    return dict(options)


_CATALOGUE = {capsule.id: capsule for capsule in CAPSULES}


def _check_catalogued(dataset) -> None:
    """Refuse to replay a row the env would score wrongly: a capsule_id not in the catalogue (``CAPSULES``), or a
    material or weight_g (NaN: unknown) that is not the catalogue's for that capsule; the env scores both."""
    for i, row in enumerate(dataset.rows):
        capsule = _CATALOGUE.get(row.capsule_id)
        if capsule is None:
            raise DatasetError(f"{dataset.where(i)}: capsule_id {row.capsule_id!r} is not one of the catalogue's "
                               f"capsules, whose contents the env scores against; valid ids: {', '.join(_CATALOGUE)}")
        if row.material != capsule.material:
            raise DatasetError(f"{dataset.where(i)}: material {row.material!r} is not that of capsule "
                               f"{capsule.id!r} ({capsule.material!r})")
        weight = row.weight_g
        if not (math.isfinite(weight) and abs(weight - capsule.weight_g) <= 1e-6 * capsule.weight_g):
            raise DatasetError(f"{dataset.where(i)}: weight_g {weight!r} is not that of capsule {capsule.id!r} "
                               f"({capsule.weight_g!r} g)")


def _sound(belief):
    """``belief``, refused where the sensing core gave what no belief can be (a damaged or crafted checkpoint):
    probabilities that are not finite, a weight that is not finite, a negative or non-finite uncertainty."""
    if not (np.isfinite(belief.probs).all() and math.isfinite(belief.weight_g) and math.isfinite(belief.weight_std_g)
            and belief.weight_std_g >= 0):
        raise ValueError(f"the sensing core gave an impossible belief (probabilities {belief.probs}, weight "
                         f"{belief.weight_g} +- {belief.weight_std_g} g): its checkpoint's norm, scale or heads are "
                         "damaged; load another core (sensing=...)")
    return belief
