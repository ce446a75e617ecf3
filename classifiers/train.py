"""Training: the streaming core on sequences of shakes of one capsule, and the paper's nets on single clips.

Inputs are plain clips, ``(audio float32 (n, 2), material index, weight_g, group_key)``, so nothing here
depends on the dataset code. ``group_key`` is one hand-over of one capsule (e.g. ``"rice-2/h0"``): the
shakes of a training sequence come from one group, as the shakes of one env episode do.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import torch
from torch import nn
from torch.nn.utils.rnn import pad_sequence

from nico_shake_env.capsules import MATERIALS

from .features import FeatureSettings, mfcc
from .networks import PaperNet, StreamingNet, gaussian_nll

__all__ = [
    "Clip",
    "TrainResult",
    "as_clips",
    "evaluate_streaming",
    "expected_calibration_error",
    "featurize",
    "predict_paper",
    "train_paper",
    "train_streaming",
]


class Clip(NamedTuple):
    """One shake: ``audio`` float32 (n, 2), ``material`` index into MATERIALS, ``weight_g`` (nan: unknown)."""

    audio: np.ndarray
    material: int
    weight_g: float
    group: str


@dataclass
class TrainResult:
    """A trained network and its learning curve (one dict per evaluation)."""

    model: nn.Module
    features: FeatureSettings
    history: list[dict] = field(default_factory=list)
    seconds: float = 0.0


def as_clips(items: Sequence) -> list[Clip]:
    return [c if isinstance(c, Clip) else Clip(*c) for c in items]


def featurize(clips: Sequence, settings: FeatureSettings) -> list[torch.Tensor]:
    """MFCC frames of each clip: list of (frames, F) float32 tensors."""
    return [torch.from_numpy(mfcc(c[0], settings)) for c in clips]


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


# ---------------------------------------------------------------------------------------------------------
# The streaming core
# ---------------------------------------------------------------------------------------------------------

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


def _optimise(opt: torch.optim.Optimizer, model: nn.Module, loss: torch.Tensor) -> float:
    """One gradient step on ``loss`` (gradients clipped to norm 5); returns the loss."""
    opt.zero_grad()
    loss.backward()
    nn.utils.clip_grad_norm_(model.parameters(), 5.0)
    opt.step()
    return loss.item()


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
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    result = TrainResult(model, settings)
    best, best_state, since_best = math.inf, copy.deepcopy(model.state_dict()), 0
    for epoch in range(max_epochs):
        model.train()
        losses = []
        for _ in range(steps):
            seqs = _draw_sequences(groups_tr, batch_size, max_shakes, rng)
            loss, _ = _sequence_loss(model, train, feats_tr, seqs, weight_loss_scale)
            losses.append(_optimise(opt, model, loss))
        model.eval()
        with torch.no_grad():
            val_loss, parts = _sequence_loss(model, val, feats_va, val_seqs, weight_loss_scale)
        entry = {"epoch": epoch + 1, "train_loss": float(np.mean(losses)), "val_loss": float(val_loss), **parts,
                 "seconds": time.perf_counter() - start}
        result.history.append(entry)
        if log:
            log(f"epoch {epoch + 1}: train {entry['train_loss']:.3f} val {entry['val_loss']:.3f}")
        if float(val_loss) < best - 1e-4:
            best, best_state, since_best = float(val_loss), copy.deepcopy(model.state_dict()), 0
        else:
            since_best += 1
            if since_best >= patience:
                break
        if time_limit_s is not None and time.perf_counter() - start > time_limit_s:
            break
    model.load_state_dict(best_state)
    model.eval()
    result.seconds = time.perf_counter() - start
    return result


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


# ---------------------------------------------------------------------------------------------------------
# The paper's networks on single clips
# ---------------------------------------------------------------------------------------------------------

def _paper_loss(model: PaperNet, x, lengths, y) -> torch.Tensor:
    out = model(x, lengths)
    if model.is_regressor:
        return nn.functional.mse_loss(out, model.scale.to_z(y))
    return nn.functional.cross_entropy(out, y)


def _stack(feats: list[torch.Tensor], idx) -> tuple[torch.Tensor, torch.Tensor]:
    chosen = [feats[i] for i in idx]
    return pad_sequence(chosen, batch_first=True), torch.tensor([len(f) for f in chosen])


def train_paper(
    train_feats: list[torch.Tensor],
    train_y: Sequence,
    val_feats: list[torch.Tensor],
    val_y: Sequence,
    *,
    task: str = "material",
    hidden: tuple[int, int] | None = None,
    cell: str | None = None,
    n_classes: int = len(MATERIALS),
    batch_size: int = 16,
    lr: float = 1e-3,
    max_epochs: int = 50,
    patience: int = 2,
    seed: int = 0,
    log: Callable[[str], None] | None = None,
) -> tuple[PaperNet, list[dict]]:
    """Train one of the paper's networks on single clips (features precomputed, list of (T, F) tensors).

    ``task="material"``: ``train_y`` are class indices, default GRU 491 -> GRU 99; ``"weight"``: grams, default
    LSTM 376 -> LSTM 69, MSE on the standardised weight. Batch 16, Adam, early stopping when the validation
    loss has not improved for ``patience`` epochs; returns the best network (eval mode) and the curve.
    """
    if task not in ("material", "weight"):
        raise ValueError(f"task must be 'material' or 'weight', got {task!r}")
    regress = task == "weight"
    hidden = hidden or ((376, 69) if regress else (491, 99))
    cell = cell or ("lstm" if regress else "gru")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    n_features = train_feats[0].shape[1]
    model = PaperNet(n_features, tuple(hidden), 1 if regress else n_classes, cell)
    model.norm.fit(torch.cat(train_feats))
    dtype = torch.float32 if regress else torch.long
    ytr, yva = torch.tensor(np.asarray(train_y), dtype=dtype), torch.tensor(np.asarray(val_y), dtype=dtype)
    if regress:
        model.scale.fit(ytr)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    history: list[dict] = []
    best, best_state, since_best = math.inf, copy.deepcopy(model.state_dict()), 0
    start = time.perf_counter()
    for epoch in range(max_epochs):
        model.train()
        order = rng.permutation(len(train_feats))
        losses = []
        for i in range(0, len(order), batch_size):
            idx = order[i: i + batch_size]
            x, lengths = _stack(train_feats, idx)
            losses.append(_optimise(opt, model, _paper_loss(model, x, lengths, ytr[idx])))
        model.eval()
        with torch.no_grad():
            x, lengths = _stack(val_feats, range(len(val_feats)))
            val_loss = float(_paper_loss(model, x, lengths, yva))
        history.append({"epoch": epoch + 1, "train_loss": float(np.mean(losses)), "val_loss": val_loss,
                        "seconds": time.perf_counter() - start})
        if log:
            log(f"{task} epoch {epoch + 1}: train {history[-1]['train_loss']:.3f} val {val_loss:.3f}")
        if val_loss < best - 1e-4:
            best, best_state, since_best = val_loss, copy.deepcopy(model.state_dict()), 0
        else:
            since_best += 1
            if since_best >= patience:
                break
    model.load_state_dict(best_state)
    return model.eval(), history


@torch.no_grad()
def predict_paper(model: PaperNet, feats: list[torch.Tensor], batch_size: int = 128) -> np.ndarray:
    """Class probabilities (N, C) for a classifier, grams (N,) for a regressor."""
    model.eval()
    outs = []
    for i in range(0, len(feats), batch_size):
        x, lengths = _stack(feats, range(i, min(i + batch_size, len(feats))))
        out = model(x, lengths)
        outs.append(model.scale.to_grams(out) if model.is_regressor else torch.softmax(out, -1))
    return torch.cat(outs).numpy()
