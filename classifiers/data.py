"""Dataset folders (``nico_shake_env.dataset``) as plain :class:`~classifiers.clips.Clip` s."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from nico_shake_env.commands import ShakeCommand
from nico_shake_env.dataset import Target

from .clips import Clip

__all__ = ["LoadedData", "load_clips", "subset"]


@dataclass
class LoadedData:
    """Clips of a dataset folder, labels indexing ``labels``; ``capsules[i]``, ``takes[i]``, ``noise_gains[i]`` and
    ``sha256s[i]``, ``clip_ids[i]`` are clip i's capsule id, take (the manifest's ``handover``), the external noise
    mixed into it (NaN: none recorded), its audio's sha256 and its id; ``target`` names what ``Clip.weight_g``
    holds."""

    clips: list[Clip]
    labels: tuple[str, ...]
    capsules: list[str]
    manifest_sha256: str
    info: dict
    sample_rate: int
    takes: list[int]
    target: Target
    noise_gains: list[float] = field(default_factory=list)
    sha256s: list[str] = field(default_factory=list)
    clip_ids: list[str] = field(default_factory=list)


def subset(data: LoadedData, indices) -> LoadedData:
    """``data`` with only the clips at ``indices``, in that order."""
    pick = [int(i) for i in indices]
    per_clip = ("clips", "capsules", "takes", "noise_gains", "sha256s", "clip_ids")
    return replace(data, **{f: [getattr(data, f)[i] for i in pick] for f in per_clip if getattr(data, f)})


def load_clips(path: str | Path, labels: tuple[str, ...] | None = None) -> LoadedData:
    """Read every clip of the dataset at ``path``.

    Parameters
    ----------
    labels : tuple of str, optional
        The label order to index materials by (e.g. ``MATERIALS``); default the dataset's own list. A material
        not in ``labels`` is an error.
    """
    from nico_shake_env.dataset import open_dataset

    ds = open_dataset(path)
    labels = tuple(labels) if labels is not None else tuple(ds.materials)
    unknown = sorted({r.material for r in ds.rows} - set(labels))
    if unknown:
        raise ValueError(f"{path}: materials {unknown} are not in the label list {list(labels)}")
    clips, capsules = [], []
    for i, row in enumerate(ds.rows):
        audio = ds.audio(i)
        if audio.shape[1] == 1:
            audio = np.repeat(audio, 2, axis=1)
        known = np.isfinite(row.angle_deg) and np.isfinite(row.frequency_hz)
        movement = ShakeCommand(row.angle_deg, row.frequency_hz).movement if known else ""
        clips.append(Clip(audio, labels.index(row.material), float(row.weight_g), str(row.group), movement))
        capsules.append(row.capsule_id)
    sha = ds.manifest_sha256
    rates = {r.sample_rate for r in ds.rows}
    if len(rates) > 1:
        raise ValueError(f"{path}: clips at several sample rates {sorted(rates)}")
    rate = int(rates.pop()) if rates else int(ds.sample_rate or 48_000)
    return LoadedData(clips, labels, capsules, sha, dict(ds.info), rate, [r.handover for r in ds.rows], ds.target,
                      [r.noise_gain for r in ds.rows], [r.sha256 for r in ds.rows], [r.clip_id for r in ds.rows])
