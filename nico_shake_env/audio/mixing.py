"""External noise mixed into what the ears hear, as the paper did (every backend mixes through here).

The clips come from a folder of ``.flac`` / ``.wav`` files, by default the shipped
``nico_shake_env/assets/noise/``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import soundfile as sf

from ..package_data import asset_path
from ..recording import SAMPLE_RATE  # of the shipped noise clips and of NoiseBank's output
from .resample import resample

__all__ = ["ROOM_LISTEN_S", "SILENT_REFERENCE_RMS", "ExternalNoise", "NoiseBank", "mix_external", "room_level_dbfs"]

SILENT_REFERENCE_RMS = 0.1
"""RMS (-20 dBFS) that :func:`mix_external` scales the noise to when the signal is silent."""


class NoiseBank:
    """External-noise clips loaded from a folder of ``.flac`` / ``.wav`` files.

    Clips are float32 stereo at 48 kHz (resampled if needed; mono duplicated to both ears).

    Parameters
    ----------
    folder : directory holding the clips (not searched recursively).
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise FileNotFoundError(f"noise folder {self.folder} does not exist")
        paths = sorted(p for p in self.folder.iterdir() if p.suffix.lower() in (".flac", ".wav"))
        if not paths:
            raise ValueError(f"noise folder {self.folder} holds no .flac or .wav clips")
        self.names: tuple[str, ...] = tuple(p.name for p in paths)
        self.clips: tuple[np.ndarray, ...] = tuple(_load_clip(p) for p in paths)

    @classmethod
    def default(cls) -> NoiseBank:
        """The clips shipped in the package's ``assets/noise/``."""
        return cls(asset_path("noise"))

    def sample(self, n_samples: int, rng: np.random.Generator) -> np.ndarray:
        """A random clip from a random offset, looped if shorter: (n_samples, 2) float32."""
        clip = self.clips[rng.integers(len(self.clips))]
        start = int(rng.integers(len(clip)))
        if start + n_samples <= len(clip):
            return clip[start : start + n_samples]
        return np.take(clip, np.arange(start, start + n_samples), axis=0, mode="wrap")


class ExternalNoise:
    """External noise mixed into what the ears hear at gain g (the paper's Fig. 4), as every backend does.

    ``gain`` may be changed between episodes (the env's per-episode noise); the clips of ``folder`` (default:
    the shipped ``assets/noise``) are loaded the first time the gain is above 0.
    """

    def __init__(self, gain: float = 0.0, folder: str | Path | None = None) -> None:
        self.folder = folder
        self._bank: NoiseBank | None = None
        self.gain = gain

    @property
    def gain(self) -> float:
        return self._gain

    @gain.setter
    def gain(self, value: float) -> None:
        value = float(value)
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"noise_gain must be in [0, 1], got {value!r}")
        if value > 0 and self._bank is None:
            self._bank = NoiseBank(self.folder) if self.folder else NoiseBank.default()
        self._gain = value

    def mix(self, audio: np.ndarray, rng: np.random.Generator, sample_rate: int) -> np.ndarray:
        """``audio`` (n, 2) with a random noise clip mixed in at the gain, saturating at full scale as the ears'
        converter does (noise at a loud shake's RMS can peak past it); unchanged (no draw) at gain 0."""
        if self._gain == 0.0:
            return audio
        if sample_rate != SAMPLE_RATE:
            raise ValueError(f"external noise is mixed at {SAMPLE_RATE} Hz; this audio is at {sample_rate} Hz")
        mixed = mix_external(audio, self._bank.sample(len(audio), rng), self._gain)
        return np.clip(mixed, -1.0, 1.0, out=mixed)


ROOM_LISTEN_S = 0.5  # the robot listens to the room this long before the first shake


def room_level_dbfs(noise: ExternalNoise, rng: np.random.Generator) -> float:
    """The level (dBFS, of the RMS over both ears) of :data:`ROOM_LISTEN_S` seconds of the room with nothing shaken:
    silence with ``noise`` mixed in at its gain (``-inf`` at gain 0)."""
    quiet = np.zeros((int(ROOM_LISTEN_S * SAMPLE_RATE), 2), dtype=np.float32)
    rms = _rms(noise.mix(quiet, rng, SAMPLE_RATE))
    return 20.0 * float(np.log10(rms)) if rms > 0 else -np.inf


def _load_clip(path: Path) -> np.ndarray:
    """Read one clip as (n, 2) float32 at 48 kHz; errors name the file."""
    try:
        data, rate = sf.read(path, dtype="float32", always_2d=True)
    except Exception as exc:  # soundfile raises several types (LibsndfileError, RuntimeError, ...)
        raise ValueError(f"cannot read noise clip {path}: {exc}") from exc
    if data.shape[0] == 0 or data.shape[1] > 2:
        raise ValueError(f"noise clip {path} must be non-empty mono or stereo, got shape {data.shape}")
    if not np.all(np.isfinite(data)):
        raise ValueError(f"noise clip {path} contains NaN or inf samples")
    data = resample(data, rate, SAMPLE_RATE)
    if data.shape[1] == 1:
        data = np.repeat(data, 2, axis=1)
    return np.ascontiguousarray(data)


def mix_external(signal: np.ndarray, noise: np.ndarray, gain: float) -> np.ndarray:
    """The paper's gain-factor mixing: ``(1 - gain) * signal + gain * noise_scaled``.

    ``noise_scaled`` is the noise scaled to the signal's RMS (to :data:`SILENT_REFERENCE_RMS` if the
    signal is silent; a silent noise stays silent), so ``gain`` alone sets the balance: 0 is the clean
    signal, 1 pure noise at the signal's level.

    Parameters
    ----------
    signal, noise : arrays of the same shape, e.g. (n, 2).
    gain : noise gain g in [0, 1].

    Returns
    -------
    float32 array of the signal's shape.
    """
    if not 0.0 <= gain <= 1.0:
        raise ValueError(f"gain must be in [0, 1], got {gain}")
    signal = np.asarray(signal, dtype=np.float32)
    noise = np.asarray(noise, dtype=np.float32)
    if signal.shape != noise.shape:
        raise ValueError(f"noise shape {noise.shape} differs from signal shape {signal.shape}")
    sig_rms = _rms(signal)
    noise_rms = _rms(noise)
    target = sig_rms if sig_rms > 1e-9 else SILENT_REFERENCE_RMS
    scale = target / noise_rms if noise_rms > 0 else 0.0
    out = signal * np.float32(1.0 - gain)
    out += np.float32(gain * scale) * noise
    return out


def _rms(x: np.ndarray) -> float:
    flat = x.ravel()
    return float(np.sqrt(np.dot(flat, flat) / max(flat.size, 1)))
