"""Binaural rendering of the capsule sound with MIT KEMAR HRIRs plus a near-field correction.

Head frame: x forward, y left, z up, origin midway between the ears, metres. Directions follow the
bank's (slab's) convention: azimuth in degrees counter-clockwise seen from above, 0 = front,
90 = left, in [0, 360); elevation in degrees, positive up.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import fft as sfft
from scipy.signal import windows

from ..package_data import asset_path, read_bank

SPEED_OF_SOUND = 343.0
"""m/s."""

DEFAULT_HRIR_PATH = asset_path("audio", "hrir_kemar.npz")

_REFERENCE_DISTANCE_M = 0.1  # distance at which the near-field gain is 1 (the HRIR's own gain)
_MIN_DISTANCE_M = 0.01  # ear distances are clamped here to keep 1/distance finite


@dataclass(frozen=True, eq=False)
class HrirBank:
    """A set of head-related impulse responses on a grid of directions.

    Attributes
    ----------
    azimuth_deg, elevation_deg : (K,) direction of each HRIR (bank convention, see module doc).
    hrir : (K, taps, 2) float32, channel 0 = left ear, 1 = right ear.
    sample_rate : Hz.
    source : citation of the measurements.
    """

    azimuth_deg: np.ndarray
    elevation_deg: np.ndarray
    hrir: np.ndarray
    sample_rate: int
    source: str

    @classmethod
    def load(cls, path: str | Path) -> HrirBank:
        """Read a bank saved by ``make_assets`` (keys: the attribute names)."""
        data = read_bank(path, ("azimuth_deg", "elevation_deg", "hrir", "sample_rate", "source"), "HRIR bank")
        bank = cls(azimuth_deg=data["azimuth_deg"].astype(float), elevation_deg=data["elevation_deg"].astype(float),
                   hrir=data["hrir"].astype(np.float32), sample_rate=int(data["sample_rate"]),
                   source=str(data["source"]))
        k = len(bank.azimuth_deg)
        shape = bank.hrir.shape
        if bank.hrir.ndim != 3 or shape[0] != k or shape[2] != 2 or len(bank.elevation_deg) != k:
            raise ValueError(f"HRIR bank {path}: hrir must be (K, taps, 2) with K = {k} directions, "
                             f"got {bank.hrir.shape}")
        for array in (bank.azimuth_deg, bank.elevation_deg, bank.hrir):
            array.flags.writeable = False
        return bank

    @classmethod
    def load_default(cls) -> HrirBank:
        """The shipped MIT KEMAR bank (``assets/audio/hrir_kemar.npz``), read once and cached."""
        return _default_bank()

    @functools.cached_property
    def directions(self) -> np.ndarray:
        """(K, 3) unit vectors of the HRIR directions in the head frame."""
        return _unit_vectors(self.azimuth_deg, self.elevation_deg)

    def nearest(self, azimuth_deg: float, elevation_deg: float) -> int:
        """Index of the HRIR closest (great-circle) to one direction."""
        return int(self.nearest_many(np.array([azimuth_deg]), np.array([elevation_deg]))[0])

    def nearest_many(self, azimuth_deg: np.ndarray, elevation_deg: np.ndarray) -> np.ndarray:
        """Indices (m,) of the HRIRs closest to the directions (m,), (m,)."""
        return np.argmax(_unit_vectors(azimuth_deg, elevation_deg) @ self.directions.T, axis=1)


@functools.cache
def _default_bank() -> HrirBank:
    return HrirBank.load(DEFAULT_HRIR_PATH)


def _unit_vectors(azimuth_deg: np.ndarray, elevation_deg: np.ndarray) -> np.ndarray:
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1)


def head_direction(points_head: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Directions of points seen from the head centre.

    Parameters
    ----------
    points_head : (m, 3) points in the head frame (x forward, y left, z up), metres.

    Returns
    -------
    azimuth_deg : (m,) in [0, 360), counter-clockwise from the front (90 = left).
    elevation_deg : (m,) in [-90, 90], positive up.
    """
    p = np.atleast_2d(np.asarray(points_head, dtype=float))
    azimuth = np.mod(np.degrees(np.arctan2(p[:, 1], p[:, 0])), 360.0)
    elevation = np.degrees(np.arctan2(p[:, 2], np.hypot(p[:, 0], p[:, 1])))
    return azimuth, elevation


def spatialize(source: np.ndarray, positions: np.ndarray, sample_rate: int, *, bank: HrirBank | None = None,
               ear_offset_m: float = 0.075, block_s: float = 0.02) -> np.ndarray:
    """Render a mono source moving around the head to the two ears.

    The signal is cut into Hann-windowed frames of ``2 * block_s`` at hop ``block_s`` (which sum to
    one, so a static source gives exactly the convolution); each frame is filtered with the HRIR of
    the nearest direction at that frame's centre, scaled and delayed by a near-field correction, and
    the frames are overlap-added (crossfading between filters). Directions on the right (azimuth
    > 180) use the mirrored left-side HRIR with the ears swapped (KEMAR is nearly symmetric).
    Near-field correction per ear at ``y = +-ear_offset_m``: gain ``0.1 m / distance`` (1 at 0.1 m:
    the HRIR's own gain) and the extra delay ``(distance + ear . u) / 343 m/s`` rounded to samples,
    i.e. the true ear distance minus the far-field path difference ``-ear . u`` that the HRIR already
    contains (u = unit direction).

    Parameters
    ----------
    source : (n,) mono sound at the capsule.
    positions : (m, 3) capsule centre in the head frame (metres), m >= 1, sampled uniformly from the
        first to the last sample (linear interpolation in between).
    sample_rate : Hz; must equal the bank's.
    bank : HRIRs to use; default :meth:`HrirBank.load_default`.
    ear_offset_m : half the distance between the ears.
    block_s : hop between filter updates (s).

    Returns
    -------
    (n, 2) float32, channel 0 = left ear.
    """
    bank = bank if bank is not None else HrirBank.load_default()
    if sample_rate != bank.sample_rate:
        raise ValueError(f"sample_rate {sample_rate} differs from the HRIR bank's {bank.sample_rate}")
    x = np.asarray(source, dtype=np.float32)
    pos = np.asarray(positions, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"source must be mono (n,), got shape {x.shape}")
    if pos.ndim != 2 or pos.shape[1] != 3 or len(pos) == 0 or not np.all(np.isfinite(pos)):
        raise ValueError(f"positions must be a finite (m, 3) array with m >= 1, got shape {pos.shape}")
    n = len(x)
    if n == 0:
        return np.zeros((0, 2), dtype=np.float32)

    hop = max(int(round(block_s * sample_rate)), 1)
    n_frames = -(-n // hop) + 1  # frame k is centred on sample k * hop and spans [(k-1) hop, (k+1) hop)
    padded = np.zeros((n_frames + 1) * hop, dtype=np.float32)
    padded[hop : hop + n] = x
    blocks = padded.reshape(n_frames + 1, hop)
    window = windows.hann(2 * hop, sym=False).astype(np.float32)
    frames = np.concatenate([blocks[:-1], blocks[1:]], axis=1) * window

    centres = np.minimum(np.arange(n_frames) * hop, n - 1)
    knots = np.linspace(0, n - 1, len(pos))
    p = np.stack([np.interp(centres, knots, pos[:, i]) for i in range(3)], axis=1)  # (F, 3)
    azimuth, elevation = head_direction(p)
    mirror = azimuth > 180.0  # right hemisphere: the mirrored left-side HRIR with the ears swapped
    index = bank.nearest_many(np.where(mirror, 360.0 - azimuth, azimuth), elevation)
    hrirs = bank.hrir[index].transpose(0, 2, 1)  # (F, 2, taps)
    hrirs[mirror] = hrirs[mirror, ::-1]
    ears = np.array([[0.0, ear_offset_m, 0.0], [0.0, -ear_offset_m, 0.0]])
    dist = np.maximum(np.linalg.norm(p[:, None, :] - ears[None], axis=2), _MIN_DISTANCE_M)  # (F, 2)
    norm = np.linalg.norm(p, axis=1, keepdims=True)
    u = np.divide(p, norm, out=np.tile([1.0, 0.0, 0.0], (len(p), 1)), where=norm > 0)
    delay = np.rint(np.maximum(dist + u @ ears.T, 0.0) / SPEED_OF_SOUND * sample_rate).astype(int)
    gain = (_REFERENCE_DISTANCE_M / dist).astype(np.float32)

    taps = bank.hrir.shape[1]
    length = taps + int(delay.max())
    filters = np.zeros((n_frames, 2, length), dtype=np.float32)
    rows = np.arange(n_frames)[:, None, None]
    chans = np.arange(2)[None, :, None]
    filters[rows, chans, delay[:, :, None] + np.arange(taps)] = hrirs * gain[:, :, None]

    n_fft = sfft.next_fast_len(2 * hop + length - 1, real=True)
    spectra = sfft.rfft(frames, n_fft)[:, None, :] * sfft.rfft(filters, n_fft)
    chunks = -(-n_fft // hop)
    y = np.zeros((n_frames, 2, chunks * hop), dtype=np.float32)
    y[:, :, :n_fft] = sfft.irfft(spectra, n_fft)
    y = y.reshape(n_frames, 2, chunks, hop)
    out = np.zeros((n_frames + chunks, 2, hop), dtype=np.float32)
    for j in range(chunks):
        out[j : j + n_frames] += y[:, :, j]
    return np.ascontiguousarray(out.transpose(0, 2, 1).reshape(-1, 2)[hop : hop + n])
