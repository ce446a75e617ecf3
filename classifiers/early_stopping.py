"""The training loop both trainings share: Adam, clipped gradients, early stopping on the validation loss."""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Iterable

import numpy as np
import torch
from torch import nn

__all__ = ["fit_with_early_stopping"]


def fit_with_early_stopping(
    model: nn.Module,
    batch_losses: Callable[[], Iterable[torch.Tensor]],
    validate: Callable[[], tuple[float, dict]],
    *,
    lr: float,
    max_epochs: int,
    patience: int,
    time_limit_s: float | None = None,
    log: Callable[[str], None] | None = None,
    on_epoch: Callable[[dict], None] | None = None,
) -> list[dict]:
    """Train ``model`` in place until the validation loss has not improved for ``patience`` epochs.

    Each epoch takes one Adam step (gradients clipped to norm 5) per loss ``batch_losses()`` yields, then
    calls ``validate()`` in eval mode without gradients. The best weights are loaded back at the end and the
    model is left in eval mode.

    Parameters
    ----------
    batch_losses : callable
        One epoch's training losses (scalar tensors), computed lazily: each after the previous step.
    validate : callable
        ``() -> (validation loss, dict of further figures for the history)``.
    time_limit_s : float, optional
        Stop after the epoch that passes this many seconds.
    log, on_epoch : callable, optional
        Given each epoch's line (``"epoch 3: train 0.412 val 0.398"``), and its history entry (a progress bar's).

    Returns
    -------
    list of dict, one per epoch: ``epoch``, ``train_loss``, ``val_loss``, the figures of ``validate``,
    ``seconds`` since the start.
    """
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    history: list[dict] = []
    best, best_state, since_best = math.inf, copy.deepcopy(model.state_dict()), 0
    start = time.perf_counter()
    for epoch in range(1, max_epochs + 1):
        model.train()
        losses = []
        for loss in batch_losses():
            opt.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 5.0)
            opt.step()
            losses.append(loss.item())
        model.eval()
        with torch.no_grad():
            val_loss, figures = validate()
        val_loss = float(val_loss)
        history.append({"epoch": epoch, "train_loss": float(np.mean(losses)), "val_loss": val_loss, **figures,
                        "seconds": time.perf_counter() - start})
        if log:
            log(f"epoch {epoch}: train {history[-1]['train_loss']:.3f} val {val_loss:.3f}")
        if on_epoch:
            on_epoch(history[-1])
        if val_loss < best - 1e-4:
            best, best_state, since_best = val_loss, copy.deepcopy(model.state_dict()), 0
        else:
            since_best += 1
            if since_best >= patience:
                break
        if time_limit_s is not None and time.perf_counter() - start > time_limit_s:
            break
    model.load_state_dict(best_state)
    model.eval()
    return history
