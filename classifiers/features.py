"""The paper's MFCC front end: 30 ms Hann window, 15 ms hop, log-mel, DCT-II.

Numerically the same as ``librosa.feature.mfcc`` with ``n_fft = win_length = window``, ``center=True``,
``pad_mode="constant"``, ``power_to_db(ref=1, amin=1e-10, top_db=80)`` and an orthonormal DCT, but the mel
and DCT matrices are built once per :class:`FeatureSettings` and each clip costs one real FFT and two
matrix products (about 0.1-0.2 ms for a 625 ms clip).

Two ears: ``channels="mix"`` (default) takes the MFCC of the mean of left and right; ``"both"`` concatenates
the MFCCs of the two ears on the feature axis. Loudness: the paper normalises every clip to 0 dB (peak), which
removes the absolute level that carries weight information; ``level=True`` appends the clip's log-RMS level
*before* normalisation, in bels (dBFS / 10), as one extra channel repeated on every frame.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from functools import lru_cache

import numpy as np
import scipy.fft
import torch

__all__ = ["FEATURE_CODE_VERSION", "FeatureSettings", "mel_filters", "mfcc"]

# Bump when the numbers this module computes change for the same settings: checkpoints record it.
FEATURE_CODE_VERSION = "1"

_CHANNEL_MODES = ("mix", "both")


@dataclass(frozen=True)
class FeatureSettings:
    """Everything that decides the feature numbers; saved in every checkpoint.

    Attributes
    ----------
    sample_rate : int
        Hz the audio must have (other rates are resampled by :class:`classifiers.SensingCore`).
    window_s, hop_s : float
        Analysis window and hop in seconds (paper: 0.030 and 0.015).
    n_mfcc : int
        Coefficients kept (paper: 21 for material, 27 for weight).
    n_mels : int
        Mel bands before the DCT.
    fmin, fmax : float
        Mel filter bank range in Hz; ``fmax=None`` means ``sample_rate / 2``.
    top_db : float or None
        Log-mel floor below the clip's maximum, as ``librosa.power_to_db``.
    channels : {"mix", "both"}
        Mean of the two ears, or both ears' MFCCs concatenated.
    normalise : bool
        Peak-normalise each clip to 0 dBFS before the MFCC (the paper).
    level : bool
        Append the clip's pre-normalisation log-RMS (bels) as an extra channel.
    """

    sample_rate: int = 48_000
    window_s: float = 0.030
    hop_s: float = 0.015
    n_mfcc: int = 27
    n_mels: int = 40
    fmin: float = 0.0
    fmax: float | None = None
    top_db: float | None = 80.0
    channels: str = "mix"
    normalise: bool = True
    level: bool = True

    def __post_init__(self) -> None:
        if self.channels not in _CHANNEL_MODES:
            raise ValueError(f"FeatureSettings.channels must be one of {_CHANNEL_MODES}, got {self.channels!r}")
        if not (0 < self.hop_s <= self.window_s):
            raise ValueError(f"FeatureSettings needs 0 < hop_s <= window_s, got {self.hop_s}, {self.window_s}")
        if not 1 <= self.n_mfcc <= self.n_mels:
            raise ValueError(f"FeatureSettings needs 1 <= n_mfcc <= n_mels, got {self.n_mfcc}, {self.n_mels}")
        nyquist = self.sample_rate / 2
        if not (isinstance(self.sample_rate, int) and not isinstance(self.sample_rate, bool) and self.sample_rate > 0
                and isinstance(self.n_mfcc, int) and isinstance(self.n_mels, int)):
            raise ValueError(f"FeatureSettings needs integer sample_rate > 0, n_mfcc and n_mels, got "
                             f"{self.sample_rate!r}, {self.n_mfcc!r}, {self.n_mels!r}")
        if not 0 <= self.fmin < (nyquist if self.fmax is None else min(self.fmax, nyquist)):
            raise ValueError(f"FeatureSettings needs 0 <= fmin < fmax <= sample_rate / 2, got fmin {self.fmin}, "
                             f"fmax {self.fmax}")
        if self.top_db is not None and not self.top_db > 0:
            raise ValueError(f"FeatureSettings needs top_db > 0 or None, got {self.top_db}")
        if self.window_s > 0.5:  # a window longer than most of a 625 ms clip
            raise ValueError(f"FeatureSettings needs window_s <= 0.5 s, got {self.window_s}")

    @property
    def n_fft(self) -> int:
        """Window length in samples (also the FFT size)."""
        return int(round(self.window_s * self.sample_rate))

    @property
    def hop_length(self) -> int:
        return int(round(self.hop_s * self.sample_rate))

    @property
    def n_features(self) -> int:
        """Size of the feature axis: ``n_mfcc`` per ear used, plus 1 for the level channel."""
        return self.n_mfcc * (2 if self.channels == "both" else 1) + int(self.level)

    def to_dict(self) -> dict:
        """Plain types only (safe for ``torch.load(weights_only=True)``)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> FeatureSettings:
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown FeatureSettings fields {sorted(unknown)}")
        return cls(**data)

    def differences(self, other: FeatureSettings) -> list[str]:
        """Names of the fields whose values differ from ``other``'s."""
        return [f.name for f in fields(self) if getattr(self, f.name) != getattr(other, f.name)]

    def replace(self, **changes) -> FeatureSettings:
        return replace(self, **changes)

    @classmethod
    def paper_material(cls) -> FeatureSettings:
        """The paper's material front end: 21 MFCC, normalised, no level channel."""
        return cls(n_mfcc=21, level=False)


_MEL_LINEAR_HZ = 200.0 / 3  # Slaney's mel scale: linear below 1 kHz, logarithmic above
_MEL_LOG_HZ = 1000.0
_MEL_LOG_STEP = np.log(6.4) / 27.0


def _hz_to_mel(hz: np.ndarray) -> np.ndarray:
    hz = np.asarray(hz, dtype=np.float64)
    log = _MEL_LOG_HZ / _MEL_LINEAR_HZ + np.log(np.maximum(hz, _MEL_LOG_HZ) / _MEL_LOG_HZ) / _MEL_LOG_STEP
    return np.where(hz >= _MEL_LOG_HZ, log, hz / _MEL_LINEAR_HZ)


def _mel_to_hz(mel: np.ndarray) -> np.ndarray:
    mel = np.asarray(mel, dtype=np.float64)
    start = _MEL_LOG_HZ / _MEL_LINEAR_HZ
    return np.where(mel >= start, _MEL_LOG_HZ * np.exp(_MEL_LOG_STEP * (mel - start)), _MEL_LINEAR_HZ * mel)


def mel_filters(sample_rate: int, n_fft: int, n_mels: int, fmin: float = 0.0,
                fmax: float | None = None) -> np.ndarray:
    """Slaney-normalised triangular mel filters, (n_mels, 1 + n_fft // 2) float64: ``librosa.filters.mel``'s
    defaults, without importing librosa (and numba) at run time, about 110 MiB per process."""
    fmax = sample_rate / 2 if fmax is None else fmax
    bins = np.fft.rfftfreq(n_fft, 1.0 / sample_rate)
    edges = _mel_to_hz(np.linspace(_hz_to_mel(fmin), _hz_to_mel(fmax), n_mels + 2))
    widths = np.diff(edges)
    ramps = edges[:, None] - bins[None, :]
    rising, falling = -ramps[:-2] / widths[:-1, None], ramps[2:] / widths[1:, None]
    weights = np.maximum(0.0, np.minimum(rising, falling))
    return weights * (2.0 / (edges[2:] - edges[:-2]))[:, None]


@lru_cache(maxsize=32)
def _matrices(settings: FeatureSettings) -> tuple[np.ndarray, torch.Tensor, torch.Tensor]:
    n_fft = settings.n_fft
    window = (0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n_fft) / n_fft)).astype(np.float64)  # periodic Hann
    mel = mel_filters(settings.sample_rate, n_fft, settings.n_mels, settings.fmin, settings.fmax)
    dct = scipy.fft.dct(np.eye(settings.n_mels), type=2, norm="ortho", axis=0)[: settings.n_mfcc]
    # The two products run in torch: numpy's multi-threaded OpenBLAS is 10-50x slower at these small sizes on a
    # loaded machine, while torch's kernels stay single-pass.
    return window, torch.from_numpy(np.ascontiguousarray(mel.T)), torch.from_numpy(np.ascontiguousarray(dct.T))


def _mfcc_mono(y: np.ndarray, settings: FeatureSettings) -> np.ndarray:
    """MFCC of one channel: (n,) -> (frames, n_mfcc) float64."""
    window, mel_t, dct_t = _matrices(settings)
    n_fft, hop = settings.n_fft, settings.hop_length
    pad = n_fft // 2
    padded = np.zeros(len(y) + 2 * pad, dtype=np.float64)
    padded[pad: pad + len(y)] = y
    count = 1 + (len(padded) - n_fft) // hop
    frames = np.lib.stride_tricks.as_strided(
        padded, shape=(count, n_fft), strides=(padded.strides[0] * hop, padded.strides[0]), writeable=False,
    )
    spec = scipy.fft.rfft(frames * window, axis=1)
    power = torch.from_numpy(spec.real**2 + spec.imag**2)
    log_mel = 10.0 * torch.log10(torch.clamp(power @ mel_t, min=1e-10))
    if settings.top_db is not None:
        log_mel = torch.clamp(log_mel, min=float(log_mel.max()) - settings.top_db)
    return (log_mel @ dct_t).numpy()


def mfcc(audio: np.ndarray, settings: FeatureSettings) -> np.ndarray:
    """Features of one clip.

    Parameters
    ----------
    audio : np.ndarray [shape=(n, 2) or (n,)]
        One clip at ``settings.sample_rate``; mono is allowed only with ``channels="mix"``.
    settings : FeatureSettings

    Returns
    -------
    np.ndarray [shape=(1 + n // hop, settings.n_features), dtype=float32]
    """
    x = np.asarray(audio)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[1] not in (1, 2) or len(x) == 0:
        raise ValueError(f"audio must have shape (n, 2) or (n,) with n > 0, got {np.shape(audio)}")
    if x.shape[1] == 1 and settings.channels == "both":
        raise ValueError('channels="both" needs stereo audio of shape (n, 2)')
    if settings.channels == "mix":
        mix = x[:, 0].astype(np.float64) if x.shape[1] == 1 else (x[:, 0] + x[:, 1]) * np.float64(0.5)
        ears = [mix]
    else:
        ears = [x[:, 0].astype(np.float64), x[:, 1].astype(np.float64)]
    energy = sum(float(np.square(e).sum()) for e in ears)  # not np.dot: OpenBLAS threads stall here
    if not np.isfinite(energy):
        raise ValueError("audio contains NaN or infinity")
    rms = (energy / (len(x) * len(ears))) ** 0.5
    if settings.normalise:
        peak = max(max(float(e.max()), -float(e.min())) for e in ears)
        if peak > 0:
            ears = [e * (1.0 / peak) for e in ears]
    parts = [_mfcc_mono(e, settings) for e in ears]
    if settings.level:
        level_b = np.log10(max(rms, 1e-6) ** 2)  # bels re full scale: -12 (silence floor) .. 0
        parts.append(np.full((len(parts[0]), 1), level_b))
    return np.concatenate(parts, axis=1).astype(np.float32)
