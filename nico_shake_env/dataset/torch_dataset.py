"""A PyTorch ``Dataset`` face over a dataset folder, loading each clip lazily from disk."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch

from .reader import Dataset

__all__ = ["ClipDataset"]


class ClipDataset(torch.utils.data.Dataset):
    """Items are ``(features, material_index, weight_g)``; features are ``transform(audio)`` or the audio.

    Parameters
    ----------
    dataset : Dataset
    indices : sequence of int, optional
        The rows to serve (a split); all by default.
    transform : callable, optional
        ``audio (n, channels) float32 -> array or tensor``.
    """

    def __init__(self, dataset: Dataset, indices: Sequence[int] | None = None,
                 transform: Callable[[np.ndarray], object] | None = None) -> None:
        self.dataset = dataset
        self.indices = list(range(len(dataset)) if indices is None else indices)
        self.transform = transform

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, i: int):
        index = self.indices[i]
        row = self.dataset.rows[index]
        audio = self.dataset.audio(index)
        features = self.transform(audio) if self.transform else torch.from_numpy(audio)
        return features, self.dataset.materials.index(row.material), float(row.weight_g)
