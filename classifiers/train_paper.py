"""Training the paper's networks on single clips (features precomputed), and their predictions."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch
from torch import nn
from torch.nn.utils.rnn import pad_sequence

from nico_shake_env.capsules import MATERIALS

from .early_stopping import fit_with_early_stopping
from .networks import PaperNet, with_new_heads

__all__ = ["predict_paper", "train_paper"]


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
    init: PaperNet | None = None,
    batch_size: int = 16,
    lr: float = 1e-3,
    max_epochs: int = 50,
    patience: int = 2,
    seed: int = 0,
    log: Callable[[str], None] | None = None,
) -> tuple[PaperNet, list[dict]]:
    """Train one of the paper's networks on single clips (features precomputed, list of (T, F) tensors).

    ``task="material"``: ``train_y`` are class indices (``n_classes`` of them, at least 2), default GRU 491 ->
    GRU 99; ``"weight"``: the regression target (grams or the dataset's unit), default LSTM 376 -> LSTM 69, MSE
    on the standardised target. ``init`` (material only): start from that material net, its recurrent layers
    kept and a fresh head for ``n_classes`` (``hidden`` and ``cell`` are its own), the input standardiser
    refitted. Batch 16, Adam, early stopping when the validation loss has not improved for ``patience``
    epochs; returns the best network (eval mode) and the curve.
    """
    if task not in ("material", "weight"):
        raise ValueError(f"task must be 'material' or 'weight', got {task!r}")
    regress = task == "weight"
    if not regress and n_classes < 2:
        raise ValueError(f"the material task needs 2 or more materials, got {n_classes}: train the weight task only")
    if init is not None and regress:
        raise ValueError("init is for the material task")
    hidden = hidden or ((376, 69) if regress else (491, 99))
    cell = cell or ("lstm" if regress else "gru")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    n_features = train_feats[0].shape[1]
    if init is None:
        model = PaperNet(n_features, tuple(hidden), 1 if regress else n_classes, cell, task=task)
    elif init.config["n_features"] != n_features:
        raise ValueError(f"init net expects {init.config['n_features']} features, the clips have {n_features}")
    else:
        model = with_new_heads(init, n_classes)
    model.norm.fit(torch.cat(train_feats))
    dtype = torch.float32 if regress else torch.long
    ytr, yva = torch.tensor(np.asarray(train_y), dtype=dtype), torch.tensor(np.asarray(val_y), dtype=dtype)
    if regress:
        model.scale.fit(ytr)
    val_x, val_lengths = _stack(val_feats, range(len(val_feats)))

    def batch_losses():
        order = rng.permutation(len(train_feats))
        for i in range(0, len(order), batch_size):
            idx = order[i: i + batch_size]
            yield _paper_loss(model, *_stack(train_feats, idx), ytr[idx])

    history = fit_with_early_stopping(
        model, batch_losses, lambda: (_paper_loss(model, val_x, val_lengths, yva), {}), lr=lr,
        max_epochs=max_epochs, patience=patience, log=None if log is None else (lambda s: log(f"{task} {s}")))
    return model, history


@torch.no_grad()
def predict_paper(model: PaperNet, feats: list[torch.Tensor], batch_size: int = 128) -> np.ndarray:
    """Class probabilities (N, C) for a classifier, the target (N,) in its unit for a regressor."""
    model.eval()
    outs = []
    for i in range(0, len(feats), batch_size):
        x, lengths = _stack(feats, range(i, min(i + batch_size, len(feats))))
        out = model(x, lengths)
        outs.append(model.scale.to_grams(out) if model.is_regressor else torch.softmax(out, -1))
    return torch.cat(outs).numpy()
