"""The sensing core of the env: audio of each shake in, a belief about the capsule out."""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import torch

from nico_shake_env.audio.resample import resample
from nico_shake_env.capsules import CAPSULES, MATERIALS

from .checkpoint import (
    CheckpointMismatchError,
    CheckpointNotFoundError,
    load_checkpoint,
    load_network,
    save_checkpoint,
)
from .features import FeatureSettings, mfcc
from .networks import LOG_STD_RANGE, StreamingNet

__all__ = ["DEFAULT_CHECKPOINT", "NOISY_ROOM_CHECKPOINT", "TRAIN_DEFAULT_COMMAND", "Belief", "SensingCore"]

DEFAULT_CHECKPOINT = resources.files(__package__) / "checkpoints" / "default.pt"  # package data, shipped by hand
# NicoShakeNoisyRoom-v0's core, trained across its rooms (record --noise-gain 0 0.2; docs/paper.md says how)
NOISY_ROOM_CHECKPOINT = resources.files(__package__) / "checkpoints" / "noisy-room.pt"
TRAIN_DEFAULT_COMMAND = ".venv/bin/python -m classifiers.train_default --data DIR --out PT"

_CAPSULE_WEIGHTS = np.array([c.weight_g for c in CAPSULES])


@dataclass(frozen=True)
class Belief:
    """What the core believes after the shakes so far.

    Attributes
    ----------
    probs : np.ndarray [shape=(C,), dtype=float32]
        Material probabilities in the core's ``labels`` order (``MATERIALS`` for the shipped core), summing to 1.
    weight_g, weight_std_g : float
        Gaussian belief over the fill weight in grams.
    shakes : int
        Shakes heard since the last reset.
    """

    probs: np.ndarray
    weight_g: float
    weight_std_g: float
    shakes: int = 0

    @classmethod
    def prior(cls, weight_g: float | None = None, weight_std_g: float | None = None,
              n_classes: int = len(MATERIALS)) -> Belief:
        """Before any shake: uniform over materials; weight mean and std of the 30 capsules unless given."""
        return cls(
            probs=np.full(n_classes, 1.0 / n_classes, dtype=np.float32),
            weight_g=float(_CAPSULE_WEIGHTS.mean() if weight_g is None else weight_g),
            weight_std_g=float(_CAPSULE_WEIGHTS.std() if weight_std_g is None else weight_std_g),
        )


class SensingCore:
    """Streaming material and weight belief over the shakes of one episode.

    Audio at another sample rate is resampled (polyphase) to the rate the checkpoint was trained at, so a
    44.1 kHz real-robot stream works; audio that is not (n, 2) (or (n,) mono with ``channels="mix"``), empty
    or non-finite is rejected with a ``ValueError``.

    Parameters
    ----------
    model : StreamingNet
    features : FeatureSettings
    labels : tuple of str
        The material labels, in the belief's order, one per output of ``model`` (``MATERIALS`` for the
        shipped core; any dataset's own list for a core trained on it). A user that needs the ten materials
        (the env) checks ``labels``.
    fingerprint : dict, optional
        What it was trained on (``data_sha256``, ``sim_version``): carried from the checkpoint, kept by ``save``.
    """

    def __init__(self, model: StreamingNet, features: FeatureSettings, labels: tuple[str, ...] = MATERIALS,
                 fingerprint: dict | None = None) -> None:
        if len(labels) != model.config["n_classes"]:
            raise ValueError(f"model has {model.config['n_classes']} material outputs, labels {tuple(labels)} are "
                             f"{len(labels)}")
        if model.config["n_features"] != features.n_features:
            raise ValueError(f"model expects {model.config['n_features']} features, settings give "
                             f"{features.n_features}")
        self.model = model.eval()
        self.features = features
        self.labels = tuple(labels)
        self.fingerprint = dict(fingerprint or {})
        self._integrator = _Integrator(model)
        self._state: np.ndarray | None = None
        self._shakes = 0

    def __getstate__(self) -> dict:  # a copy's integrator must view the copy's weights, not the original's
        return {k: v for k, v in self.__dict__.items() if k != "_integrator"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._integrator = _Integrator(self.model)

    # ---- persistence -------------------------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | Path, features: FeatureSettings | None = None) -> SensingCore:
        """From a checkpoint made by :meth:`save` or :mod:`classifiers.train_default`, with its own labels."""
        if not Path(path).is_file():
            raise CheckpointNotFoundError(f"no sensing checkpoint at {path}; make one with `{TRAIN_DEFAULT_COMMAND}` "
                                          "(DIR: a dataset folder from the recordings pipeline)")
        payload = load_checkpoint(path, features=features)
        model = load_network(payload)
        if not isinstance(model, StreamingNet):
            raise CheckpointMismatchError("kind", payload["kind"], "streaming", path)
        return cls(model, payload["features"], payload["labels"], payload["fingerprint"])

    @classmethod
    def load_default(cls) -> SensingCore:
        """The shipped core: ``checkpoints/default.pt``, package data of the installed package."""
        with resources.as_file(DEFAULT_CHECKPOINT) as path:
            return cls.load(path)

    def save(self, path: str | Path, *, metrics: dict | None = None) -> Path:
        """Write the core with its ``fingerprint`` (what it was trained on) kept as it is."""
        return save_checkpoint(path, self.model, self.features, self.labels,
                               data_sha256=self.fingerprint.get("data_sha256"),
                               sim=self.fingerprint.get("sim_version"), metrics=metrics)

    # ---- beliefs -----------------------------------------------------------------------------------------
    def prior(self) -> Belief:
        """The belief before any shake: uniform, and the training set's weight mean and std."""
        scale = self.model.scale
        return Belief.prior(float(scale.mean_g), float(scale.std_g), len(self.labels))

    def reset(self) -> Belief:
        """Start a new episode (a new capsule): forget all shakes."""
        self._state, self._shakes = None, 0
        return self.prior()

    def frames(self, audio: np.ndarray, sample_rate: int = 48_000) -> np.ndarray:
        """Features of one shake: (n, 2) stereo or (n,) mono audio -> (frames, F) float32."""
        audio = np.asarray(audio)
        if audio.ndim not in (1, 2) or (audio.ndim == 2 and audio.shape[1] != 2):
            raise ValueError(f"audio must be (n, 2) stereo or (n,) mono, got shape {audio.shape}")
        return mfcc(resample(audio, sample_rate, self.features.sample_rate), self.features)

    def update(self, audio: np.ndarray, sample_rate: int = 48_000) -> Belief:
        """Hear one more shake; returns the belief after all shakes since :meth:`reset`."""
        return self.update_encoded(self.encode(audio, sample_rate))

    def encode(self, audio: np.ndarray, sample_rate: int = 48_000) -> torch.Tensor:
        """The shake-level embedding (E,) of one shake: what a caller may cache for a recorded clip."""
        x = torch.from_numpy(self.frames(audio, sample_rate))[None]
        with torch.inference_mode():
            return self.model.encode(x)[0]

    def update_encoded(self, embedding: torch.Tensor) -> Belief:
        """:meth:`update` from a shake's embedding (from :meth:`encode`)."""
        self._state, heads = self._integrator.step(embedding.numpy(), self._state)
        self._shakes += 1
        return self._to_belief(*heads, self._shakes)

    def alone(self, embedding: torch.Tensor) -> np.ndarray:
        """The log-probabilities (C,) float64 the core gives one shake heard alone (from its initial state): that
        shake's own evidence, which the streaming belief has mixed with the others'. Leaves the streaming state
        as it is."""
        _, (logits, _, _) = self._integrator.step(embedding.numpy(), None)
        z = logits.astype(np.float64)
        return z - z.max() - np.log(np.exp(z - z.max()).sum())

    def predict_offline(self, clips: list[np.ndarray], sample_rate: int = 48_000) -> Belief:
        """The belief after hearing ``clips`` in order, computed at once (does not touch the streaming state)."""
        if len(clips) == 0:
            return self.prior()
        feats = [torch.from_numpy(self.frames(c, sample_rate)) for c in clips]
        lengths = torch.tensor([len(f) for f in feats])
        x = torch.nn.utils.rnn.pad_sequence(feats, batch_first=True)
        with torch.inference_mode():
            emb = self.model.encode(x, lengths).numpy()
        state = None
        for e in emb:
            state, heads = self._integrator.step(e, state)
        return self._to_belief(*heads, len(clips))

    def _to_belief(self, logits: np.ndarray, weight_g: float, weight_std_g: float, shakes: int) -> Belief:
        z = logits.astype(np.float64)
        e = np.exp(z - z.max())
        probs = (e / e.sum()).astype(np.float32)
        probs /= probs.sum()
        return Belief(probs=probs, weight_g=max(weight_g, 0.0), weight_std_g=weight_std_g, shakes=shakes)


class _Integrator:
    """:meth:`StreamingNet.step` and the weight in grams for one episode, in numpy on views of the network's
    parameters and weight scale (so training or loading weights in place shows here): a shake costs about
    0.12 ms here, where the torch call costs 0.6 ms, and the env makes one per shake.

    ``step(embedding (E,), state (H,) or None) -> (state (H,), (logits (C,), weight_g, weight_std_g))``,
    float32 as the network's.
    """

    def __init__(self, model: StreamingNet) -> None:
        def view(t: torch.Tensor) -> np.ndarray:
            return t.detach().numpy()

        cell, heads, scale = model.integrator, model.heads, model.scale
        self._w_ih, self._w_hh, self._b_ih, self._b_hh = map(view, (cell.weight_ih, cell.weight_hh, cell.bias_ih,
                                                                    cell.bias_hh))
        self._w_material, self._b_material = view(heads.material.weight), view(heads.material.bias)
        self._w_weight, self._b_weight = view(heads.weight.weight), view(heads.weight.bias)
        self._mean_g, self._std_g = view(scale.mean_g), view(scale.std_g)

    def step(self, embedding: np.ndarray, state: np.ndarray | None):
        n_hidden = self._w_hh.shape[1]
        h = np.zeros(n_hidden, np.float32) if state is None else state
        gi = self._w_ih @ embedding + self._b_ih  # torch's gate order: reset, update, new
        gh = self._w_hh @ h + self._b_hh
        r, z = (1.0 / (1.0 + np.exp(-(gi[: 2 * n_hidden] + gh[: 2 * n_hidden])))).reshape(2, n_hidden)
        h = (1.0 - z) * np.tanh(gi[2 * n_hidden:] + r * gh[2 * n_hidden:]) + z * h
        mean_z, log_std_z = (float(v) for v in self._w_weight @ h + self._b_weight)
        log_std_z = min(max(log_std_z, LOG_STD_RANGE[0]), LOG_STD_RANGE[1])
        std_g = float(self._std_g)
        return h, (self._w_material @ h + self._b_material, float(self._mean_g) + std_g * mean_z,
                   std_g * math.exp(log_std_z))
