"""Training and evaluating the streaming core on sequences of shakes of one group (one env episode each)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from nico_shake_env.capsules import MATERIALS

from .clips import Clip, as_clips, featurize
from .early_stopping import fit_with_early_stopping
from .features import FeatureSettings
from .networks import StreamingNet, gaussian_nll

__all__ = ["TrainResult", "evaluate_streaming", "expected_calibration_error", "train_streaming"]


@dataclass
class TrainResult:
    """A trained network, its learning curve (one dict per epoch) and the training time in seconds."""

    model: nn.Module
    features: FeatureSettings
    history: list[dict]
    seconds: float


def expected_calibration_error(probs: np.ndarray, labels: np.ndarray, n_bins: int = 15) -> float:
    """ECE of the top-class confidence: probs (N, C), labels (N,) -> float in [0, 1]."""
    probs, labels = np.asarray(probs), np.asarray(labels)
    if len(labels) == 0:
        return float("nan")
    conf, pred = probs.max(1), probs.argmax(1)
    correct = (pred == labels).astype(float)
    bins = np.minimum((conf * n_bins).astype(int), n_bins - 1)
    ece = 0.0
    for b in range(n_bins):
        sel = bins == b
        if sel.any():
            ece += sel.mean() * abs(correct[sel].mean() - conf[sel].mean())
    return float(ece)


def _groups(clips: Sequence[Clip]) -> list[np.ndarray]:
    by: dict[str, list[int]] = {}
    for i, c in enumerate(clips):
        by.setdefault(str(c.group), []).append(i)
    return [np.array(v) for _, v in sorted(by.items())]


def _draw_sequences(groups: list[np.ndarray], n: int, max_shakes: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``n`` sequences, each up to ``max_shakes`` distinct clips of one random group, in random order."""
    out = []
    for g in rng.integers(len(groups), size=n):
        members = groups[g]
        out.append(rng.permutation(members)[: min(max_shakes, len(members))])
    return out


def _batch(feats: list[torch.Tensor], seqs: list[np.ndarray]):
    """Sequences of clip indices -> x (B, S, T, F), lengths (B, S), n_shakes (B,)."""
    b, s = len(seqs), max(len(q) for q in seqs)
    t = max(len(feats[i]) for q in seqs for i in q)
    f = feats[0].shape[1]
    x = torch.zeros(b, s, t, f)
    lengths = torch.ones(b, s, dtype=torch.long)
    for r, q in enumerate(seqs):
        for c, i in enumerate(q):
            x[r, c, : len(feats[i])] = feats[i]
            lengths[r, c] = len(feats[i])
    return x, lengths, torch.tensor([len(q) for q in seqs])


def _targets(clips: Sequence[Clip], seqs: list[np.ndarray], s: int):
    mat = torch.zeros(len(seqs), s, dtype=torch.long)
    w = torch.full((len(seqs), s), float("nan"))
    for r, q in enumerate(seqs):
        mat[r, : len(q)] = torch.tensor([clips[i].material for i in q])
        w[r, : len(q)] = torch.tensor([float(clips[i].weight_g) for i in q])
    return mat, w


def _sequence_loss(model: StreamingNet, clips, feats, seqs, weight_loss_scale: float) -> tuple[torch.Tensor, dict]:
    x, lengths, n_shakes = _batch(feats, seqs)
    logits, mean_z, log_std_z = model(x, lengths, n_shakes)
    mat, w = _targets(clips, seqs, x.shape[1])
    mask = torch.arange(x.shape[1])[None] < n_shakes[:, None]
    ce = nn.functional.cross_entropy(logits[mask], mat[mask])
    nll = gaussian_nll(mean_z[mask], log_std_z[mask], model.scale.to_z(w[mask]))
    known = torch.isfinite(w[mask])
    nll = nll.sum() / known.sum().clamp_min(1)
    loss = ce + weight_loss_scale * nll
    return loss, {"ce": float(ce.detach()), "nll": float(nll.detach())}


def train_streaming(
    train: Sequence,
    val: Sequence,
    settings: FeatureSettings | None = None,
    *,
    arch: dict | None = None,
    max_shakes: int = 8,
    batch_size: int = 16,
    lr: float = 2e-3,
    max_epochs: int = 40,
    steps_per_epoch: int | None = None,
    patience: int = 2,
    weight_loss_scale: float = 0.5,
    seed: int = 0,
    time_limit_s: float | None = None,
    log: Callable[[str], None] | None = None,
) -> TrainResult:
    """Train a :class:`StreamingNet` with the loss taken after every shake of sequences of one group.

    Each sequence holds ``min(max_shakes, group size)`` distinct clips of one group in random order, so its
    prefixes are the episodes of 1..K shakes. Loss = cross-entropy + ``weight_loss_scale`` x Gaussian NLL of
    the standardised weight, averaged over all shakes. Adam, early stopping when the validation loss has not
    improved for ``patience`` evaluations (one per epoch); the best weights are returned.

    Parameters
    ----------
    train, val : sequences of :class:`Clip` (or 4-tuples)
    settings : FeatureSettings (default: the env core's, 27 MFCC of the mix + level)
    arch : dict, optional
        ``StreamingNet`` keyword arguments (sizes).
    """
    settings = settings or FeatureSettings()
    train, val = as_clips(train), as_clips(val)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    feats_tr, feats_va = featurize(train, settings), featurize(val, settings)
    model = StreamingNet(settings.n_features, n_classes=len(MATERIALS), **(arch or {}))
    model.norm.fit(torch.cat(feats_tr))
    model.scale.fit(torch.tensor([c.weight_g for c in train], dtype=torch.float32))
    groups_tr, groups_va = _groups(train), _groups(val)
    val_seqs = _draw_sequences(groups_va, max(2 * len(groups_va), 32), max_shakes, np.random.default_rng(seed + 1))
    steps = steps_per_epoch or max(10, math.ceil(len(train) / batch_size))

    def batch_losses():
        for _ in range(steps):
            seqs = _draw_sequences(groups_tr, batch_size, max_shakes, rng)
            yield _sequence_loss(model, train, feats_tr, seqs, weight_loss_scale)[0]

    history = fit_with_early_stopping(
        model, batch_losses, lambda: _sequence_loss(model, val, feats_va, val_seqs, weight_loss_scale), lr=lr,
        max_epochs=max_epochs, patience=patience, time_limit_s=time_limit_s, log=log)
    return TrainResult(model, settings, history, time.perf_counter() - start)


@torch.no_grad()
def evaluate_streaming(model: StreamingNet, clips: Sequence, settings: FeatureSettings,
                       ks: Sequence[int] = (1, 2, 4, 8), sequences_per_group: int = 8, seed: int = 0,
                       feats: list[torch.Tensor] | None = None) -> dict:
    """Accuracy, expected calibration error, weight MAE and NLL after k shakes of held-out episodes.

    Returns
    -------
    dict ``{str(k): {"n", "accuracy", "ece", "weight_mae_g", "weight_nll"}}``; a group with fewer than
    ``k`` clips adds nothing to ``k``'s figures.
    """
    clips = as_clips(clips)
    feats = feats if feats is not None else featurize(clips, settings)
    model.eval()
    groups = _groups(clips)
    rng = np.random.default_rng(seed)
    seqs = [rng.permutation(g)[: max(ks)] for g in groups for _ in range(sequences_per_group)]
    out: dict = {}
    probs_all, mean_all, std_all = [], [], []
    for i in range(0, len(seqs), 64):
        chunk = seqs[i: i + 64]
        x, lengths, n_shakes = _batch(feats, chunk)
        logits, mean_z, log_std_z = model(x, lengths, n_shakes)
        probs_all += list(torch.softmax(logits, -1).numpy())
        mean_all += list(model.scale.to_grams(mean_z).numpy())
        std_all += list((model.scale.std_g * log_std_z.exp()).numpy())
    for k in ks:
        rows = [r for r, q in enumerate(seqs) if len(q) >= k]
        if not rows:
            out[str(k)] = {"n": 0}
            continue
        p = np.stack([probs_all[r][k - 1] for r in rows])
        y = np.array([clips[seqs[r][0]].material for r in rows])
        w = np.array([clips[seqs[r][0]].weight_g for r in rows], dtype=float)
        mu = np.array([mean_all[r][k - 1] for r in rows])
        sd = np.array([std_all[r][k - 1] for r in rows])
        ok = np.isfinite(w)
        nll = 0.5 * np.log(2 * np.pi * sd[ok] ** 2) + 0.5 * ((w[ok] - mu[ok]) / sd[ok]) ** 2
        out[str(k)] = {
            "n": len(rows),
            "accuracy": float((p.argmax(1) == y).mean()),
            "ece": expected_calibration_error(p, y),
            "weight_mae_g": float(np.abs(w[ok] - mu[ok]).mean()) if ok.any() else float("nan"),
            "weight_nll": float(nll.mean()) if ok.any() else float("nan"),
        }
    return out
