"""A source recording as the importer reads it, and a clip cut from it: the one reading that an import writes
clips from and that a referencing dataset reads its clips through (:class:`~nico_shake_env.dataset.reader.Dataset`)."""

from __future__ import annotations

import hashlib
import io
import math
from pathlib import Path

import numpy as np
import soundfile as sf

from ..audio.resample import resample
from .format import DatasetError

__all__ = ["clip_of", "samples_sha256", "source_audio"]


def source_audio(path: Path, sample_rate: int, channels: tuple[int, int] | None) -> tuple[np.ndarray, str]:
    """A source's checked audio at ``sample_rate`` on its two channels (``channels``: left and right; default
    ``(0, 1)``, mono ``(0, 0)``) as float32 (n, 2), and the sha256 of the file."""
    try:
        data = path.read_bytes()
        audio, rate = sf.read(io.BytesIO(data), dtype="float32", always_2d=True)
    except (OSError, sf.LibsndfileError, RuntimeError) as e:
        raise DatasetError(f"{path}: unreadable audio ({e})") from None
    if not len(audio):
        raise DatasetError(f"{path}: no audio (0 frames)")
    if not np.isfinite(audio).all():
        raise DatasetError(f"{path}: NaN or inf samples")
    if (peak := float(np.abs(audio).max())) > 1.0:
        raise DatasetError(f"{path}: samples beyond full scale (peak {peak:.3g}, {20 * math.log10(peak):+.1f} dBFS), "
                           "which the dataset cannot hold; scale the recording to within ±1")
    left_right = channels or ((0, 0) if audio.shape[1] == 1 else (0, 1))  # only given channels can be missing
    if max(left_right) >= audio.shape[1]:
        raise DatasetError(f"{path}: has {audio.shape[1]} channels, too few for --channels {left_right[0]},"
                           f"{left_right[1]} (channels count from 0)")
    audio = audio[:, list(left_right)]
    if rate != sample_rate:  # resampling a full-scale recording overshoots a little: a recorder clips there
        audio = np.clip(resample(audio, rate, sample_rate), -1.0, 1.0)
    return audio, hashlib.sha256(data).hexdigest()


def clip_of(audio: np.ndarray, start: int, n: int) -> np.ndarray:
    """The ``n`` samples of ``audio`` (frames, channels) from ``start``, padded with silence past its end."""
    return np.pad(audio[start: start + n], ((0, max(0, start + n - len(audio))), (0, 0)))


def samples_sha256(clip: np.ndarray) -> str:
    """The sha256 of a clip's float32 samples: a referenced clip's ``sha256`` in the manifest."""
    return hashlib.sha256(np.ascontiguousarray(clip, dtype=np.float32).tobytes()).hexdigest()
