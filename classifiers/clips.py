"""Plain clips, the input of every training here: ``(audio float32 (n, 2), material index, weight_g, group,
movement)``.

``group`` is one hand-over of one capsule (e.g. ``"rice-2/h0"``) or one recording of imported audio: the
shakes of a streaming training sequence come from one group, as the shakes of one env episode do.
``movement`` is the shake's movement as ``ShakeCommand.movement`` names it (``"45deg-1.5Hz"``), ``""`` where
unknown (imported audio).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import torch

from .features import FeatureSettings, mfcc

__all__ = ["Clip", "as_clips", "featurize"]


class Clip(NamedTuple):
    """One shake: ``audio`` float32 (n, 2), ``material`` index into the labels, ``weight_g`` the regression
    target (grams, or the dataset's ``target`` unit; nan: unknown)."""

    audio: np.ndarray
    material: int
    weight_g: float
    group: str
    movement: str = ""


def as_clips(items: Sequence) -> list[Clip]:
    """:class:`Clip` s from clips or 4- or 5-tuples."""
    return [c if isinstance(c, Clip) else Clip(*c) for c in items]


def featurize(clips: Sequence, settings: FeatureSettings) -> list[torch.Tensor]:
    """MFCC frames of each clip: list of (frames, F) float32 tensors."""
    return [torch.from_numpy(mfcc(c[0], settings)) for c in clips]
