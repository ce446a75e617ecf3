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
from nico_shake_env.stats import expected_calibration_error

from .clips import Clip, as_clips, featurize
from .early_stopping import fit_with_early_stopping
from .features import FeatureSettings
from .networks import StreamingNet, gaussian_nll, with_new_heads

__all__ = ["RUN_SHARE", "GroupIndex", "TrainResult", "accuracy_by_movement", "clip_probabilities", "draw_sequences",
           "evaluate_streaming", "group_index", "movement_runs", "recording_errors", "train_streaming"]

RUN_SHARE = 0.5  # of the training sequences: runs of one movement (as fixed shaking hears them); the rest mix


@dataclass
class TrainResult:
    """A trained network, its learning curve (one dict per epoch) and the training time in seconds."""

    model: nn.Module
    features: FeatureSettings
    history: list[dict]
    seconds: float


@dataclass(frozen=True)
class GroupIndex:
    """Clip indices of each group (sorted by name): ``members[g]`` all of group g's, ``runs[g][m]`` those of its
    movement m (sorted by movement name; one run of all members where movements are unknown)."""

    members: list[np.ndarray]
    runs: list[list[np.ndarray]]


def group_index(clips: Sequence[Clip]) -> GroupIndex:
    """Where each group's clips, and each of its movements', are in ``clips``."""
    by: dict[str, dict[str, list[int]]] = {}
    for i, c in enumerate(clips):
        by.setdefault(str(c.group), {}).setdefault(c.movement, []).append(i)
    groups = [by[g] for g in sorted(by)]
    return GroupIndex([np.sort(np.concatenate([np.array(v) for v in g.values()])) for g in groups],
                      [[np.array(g[m]) for m in sorted(g)] for g in groups])


def draw_sequences(index: GroupIndex, n: int, max_shakes: int, rng: np.random.Generator,
                   run_share: float = RUN_SHARE) -> list[np.ndarray]:
    """``n`` training sequences of clip indices, each of one random group, in random order.

    With probability ``run_share`` a sequence is a run of one movement (up to ``max_shakes`` clips of one
    random movement of the group, as a fixed policy hears them); otherwise up to ``max_shakes`` clips of the
    whole group, movements mixed. Deterministic given ``rng``'s state.

    Returns
    -------
    list of np.ndarray [shape=(k,), dtype=int], 1 <= k <= max_shakes
    """
    if not 0.0 <= run_share <= 1.0:
        raise ValueError(f"run_share must be in [0, 1], got {run_share}")
    out = []
    for _ in range(n):
        g = int(rng.integers(len(index.members)))
        members = index.members[g]
        if rng.random() < run_share:
            members = index.runs[g][int(rng.integers(len(index.runs[g])))]
        out.append(rng.permutation(members)[:max_shakes])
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


def _sequence_loss(model: StreamingNet, clips, feats, seqs, weight_loss_scale: float, *,
                   unit_std: bool = False) -> tuple[torch.Tensor, dict]:
    """Cross-entropy + ``weight_loss_scale`` x Gaussian NLL of the weight; ``unit_std`` scores the weight head's
    mean at a standard deviation of 1 (z units) whatever std it predicts."""
    x, lengths, n_shakes = _batch(feats, seqs)
    logits, mean_z, log_std_z = model(x, lengths, n_shakes)
    if unit_std:
        log_std_z = torch.zeros_like(log_std_z)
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
    run_share: float = RUN_SHARE,
    n_classes: int = len(MATERIALS),
    init: StreamingNet | None = None,
    batch_size: int = 16,
    lr: float = 2e-3,
    max_epochs: int = 40,
    steps_per_epoch: int | None = None,
    patience: int = 2,
    weight_loss_scale: float = 0.5,
    seed: int = 0,
    time_limit_s: float | None = None,
    log: Callable[[str], None] | None = None,
    on_epoch: Callable[[dict], None] | None = None,
) -> TrainResult:
    """Train a :class:`StreamingNet` with the loss taken after every shake of sequences of one group.

    Each sequence holds up to ``max_shakes`` distinct clips of one group in random order, so its prefixes are
    the episodes of 1..K shakes: a share ``run_share`` of them runs of one movement, the rest movements mixed
    (:func:`draw_sequences`; validation sequences alike, drawn once). Loss = cross-entropy +
    ``weight_loss_scale`` x Gaussian NLL of the standardised target, averaged over all shakes. Adam, early
    stopping when the validation loss has not improved for ``patience`` evaluations (one per epoch); the best
    weights are returned. The validation loss scores the weight head's mean at unit std (z units): on grasps it
    has not heard the predicted std shrinks as it learns the training grasps, and its NLL then grew tenfold in
    three epochs while the material cross-entropy still fell (simulator-2 core), so early stopping kept epoch 1.

    Parameters
    ----------
    train, val : sequences of :class:`Clip` (or 4- or 5-tuples)
    settings : FeatureSettings (default: the env core's, 27 MFCC of the mix + level); with ``init``, the
        settings that net was trained with
    arch : dict, optional
        ``StreamingNet`` keyword arguments (sizes); ignored with ``init``.
    n_classes : int
        Material labels (``Clip.material`` indexes them).
    init : StreamingNet, optional
        Start from this net (e.g. one trained on the simulator): its encoder and integrator kept, fresh heads
        for ``n_classes`` labels, the input standardiser and target scale refitted on ``train``.
    log, on_epoch : callable, optional
        :func:`~classifiers.early_stopping.fit_with_early_stopping`'s: each epoch's line, and its history entry.
    """
    settings = settings or FeatureSettings()
    train, val = as_clips(train), as_clips(val)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    feats_tr, feats_va = featurize(train, settings), featurize(val, settings)
    if init is None:
        model = StreamingNet(settings.n_features, n_classes=n_classes, **(arch or {}))
    elif init.config["n_features"] != settings.n_features:
        raise ValueError(f"init net expects {init.config['n_features']} features, settings give {settings.n_features}")
    else:
        model = with_new_heads(init, n_classes)
    model.norm.fit(torch.cat(feats_tr))
    model.scale.fit(torch.tensor([c.weight_g for c in train], dtype=torch.float32))
    index_tr, index_va = group_index(train), group_index(val)
    val_seqs = draw_sequences(index_va, max(2 * len(index_va.members), 32), max_shakes, np.random.default_rng(seed + 1),
                              run_share)
    steps = steps_per_epoch or max(10, math.ceil(len(train) / batch_size))

    def batch_losses():
        for _ in range(steps):
            seqs = draw_sequences(index_tr, batch_size, max_shakes, rng, run_share)
            yield _sequence_loss(model, train, feats_tr, seqs, weight_loss_scale)[0]

    def val_loss():
        return _sequence_loss(model, val, feats_va, val_seqs, weight_loss_scale, unit_std=True)

    history = fit_with_early_stopping(model, batch_losses, val_loss, lr=lr, max_epochs=max_epochs, patience=patience,
                                      time_limit_s=time_limit_s, log=log, on_epoch=on_epoch)
    return TrainResult(model, settings, history, time.perf_counter() - start)


@torch.no_grad()
def _run_sequences(model: StreamingNet, feats: list[torch.Tensor], seqs: list[np.ndarray]):
    """The heads after every shake of each sequence: lists (one per sequence) of probs (S, C), target mean (S,)
    and std (S,) in the target's unit."""
    model.eval()
    probs, mean, std = [], [], []
    for i in range(0, len(seqs), 64):
        chunk = seqs[i: i + 64]
        x, lengths, n_shakes = _batch(feats, chunk)
        logits, mean_z, log_std_z = model(x, lengths, n_shakes)
        probs += list(torch.softmax(logits, -1).numpy())
        mean += list(model.scale.to_grams(mean_z).numpy())
        std += list((model.scale.std_g * log_std_z.exp()).numpy())
    return probs, mean, std


def clip_probabilities(model: StreamingNet, feats: list[torch.Tensor]) -> np.ndarray:
    """Material probabilities after hearing each clip alone (one shake from the prior): (N, C)."""
    probs = _run_sequences(model, feats, [np.array([i]) for i in range(len(feats))])[0]
    return np.stack([p[0] for p in probs])


def evaluate_streaming(model: StreamingNet, clips: Sequence, settings: FeatureSettings,
                       ks: Sequence[int] = (1, 2, 4, 8), sequences_per_group: int = 8, seed: int = 0,
                       feats: list[torch.Tensor] | None = None) -> dict:
    """Accuracy, expected calibration error, weight MAE and NLL after k shakes of held-out episodes.

    Each episode is up to ``max(ks)`` clips of one group in random order (movements mixed).

    Returns
    -------
    dict ``{str(k): {"n", "recordings", "accuracy", "ece", "target_mae", "target_nll"}}`` (in the target's unit;
    ``n`` sequences of ``recordings`` groups): a group with fewer than ``k`` clips adds nothing to ``k``'s figures,
    and ``recordings`` says how many are left.
    """
    clips = as_clips(clips)
    feats = feats if feats is not None else featurize(clips, settings)
    rng = np.random.default_rng(seed)
    seqs = [rng.permutation(g)[: max(ks)] for g in group_index(clips).members for _ in range(sequences_per_group)]
    probs_all, mean_all, std_all = _run_sequences(model, feats, seqs)
    out: dict = {}
    for k in ks:
        rows = [r for r, q in enumerate(seqs) if len(q) >= k]
        if not rows:
            out[str(k)] = {"n": 0, "recordings": 0}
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
            "recordings": len(rows) // sequences_per_group,
            "accuracy": float((p.argmax(1) == y).mean()),
            "ece": expected_calibration_error(p, y),
            "target_mae": float(np.abs(w[ok] - mu[ok]).mean()) if ok.any() else float("nan"),
            "target_nll": float(nll.mean()) if ok.any() else float("nan"),
        }
    return out


def recording_errors(model: StreamingNet, clips: Sequence, settings: FeatureSettings,
                     feats: list[torch.Tensor] | None = None) -> dict:
    """The target's absolute error over every clip and every recording (group) of ``clips``, none left out:
    ``mae_per_clip``, each clip heard alone; ``mae_per_recording``, each recording after all its clips, streamed
    in their order in ``clips`` (the manifest's: as recorded); ``mae_after_k``, ``{str(k): {"mae",
    "recordings"}}`` after the first k clips, for every k up to the longest recording, each k over the recordings
    that have k clips. Clips without a target value are skipped (``clips`` counts those scored; None where none
    has one)."""
    clips = as_clips(clips)
    feats = feats if feats is not None else featurize(clips, settings)
    target = np.array([float(c.weight_g) for c in clips])
    known = np.flatnonzero(np.isfinite(target))
    alone = np.array([m[0] for m in _run_sequences(model, feats, [np.array([i]) for i in known])[1]])
    groups = [g for g in group_index(clips).members if np.isfinite(target[g[0]])]
    means = _run_sequences(model, feats, groups)[1]
    after: dict[int, list[float]] = {}
    for g, mean in zip(groups, means, strict=True):
        for k in range(1, len(g) + 1):
            after.setdefault(k, []).append(abs(float(mean[k - 1]) - target[g[0]]))
    last = [abs(float(mean[len(g) - 1]) - target[g[0]]) for g, mean in zip(groups, means, strict=True)]
    return {"mae_per_clip": float(np.abs(alone - target[known]).mean()) if len(known) else None,
            "clips": len(known), "mae_per_recording": float(np.mean(last)) if last else None,
            "recordings": len(groups),
            "mae_after_k": {str(k): {"mae": float(np.mean(v)), "recordings": len(v)} for k, v in sorted(after.items())}}


def movement_runs(index: GroupIndex, max_shakes: int, orders: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``orders`` random orders of each group's clips of each movement, up to ``max_shakes`` of them: the
    sequences fixed shaking plays (clip indices, one movement of one group each)."""
    return [rng.permutation(run)[:max_shakes] for runs in index.runs for run in runs for _ in range(orders)]


def accuracy_by_movement(model: StreamingNet, clips: Sequence, settings: FeatureSettings, max_shakes: int = 8,
                         orders: int = 8, seed: int = 0, feats: list[torch.Tensor] | None = None) -> dict:
    """Accuracy after 1..``max_shakes`` shakes of ONE movement from ONE group, as a fixed policy hears them.

    For each group and each of its movements, ``orders`` random orders of that movement's clips (up to
    ``max_shakes`` of them, :func:`movement_runs`) are played to the core from its prior.

    Returns
    -------
    dict ``{movement: {str(k): accuracy}}``, movements sorted by name (``""``: clips of unknown movement); a
    count ``k`` is absent where no run holds ``k`` clips.
    """
    clips = as_clips(clips)
    feats = feats if feats is not None else featurize(clips, settings)
    seqs = movement_runs(group_index(clips), max_shakes, orders, np.random.default_rng(seed))
    probs = _run_sequences(model, feats, seqs)[0]
    hits: dict[str, dict[int, list[bool]]] = {}
    for q, p in zip(seqs, probs, strict=True):
        first = clips[q[0]]
        row = hits.setdefault(first.movement, {})
        for k in range(1, len(q) + 1):
            row.setdefault(k, []).append(bool(p[k - 1].argmax() == first.material))
    return {m: {str(k): float(np.mean(v)) for k, v in sorted(hits[m].items())} for m in sorted(hits)}
