"""Office reverberation added to the binaural direct sound (reflections-only room impulse responses)."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import fft as sfft

from ..package_data import asset_path, read_bank
from .sources import channel_energy

DEFAULT_RIR_PATH = asset_path("audio", "office_rirs.npz")

# The shipped RIRs are scaled so that the direct path at the near (left) microphone, 10 cm from the
# source, has unit amplitude, and time 0 is that direct arrival. Exciting them with the near ear's
# direct signal therefore reproduces the simulated rooms' own direct-to-reverberant ratio at the near
# ear, +17..18 dB (stored as ``drr_db``): inside the +15..25 dB expected for a source 10 cm from the
# ear in a small office (critical distance ~0.6-1 m). Hence the physical default wet gain is 1.
DEFAULT_WET_GAIN = 1.0


@dataclass(frozen=True, eq=False)
class RoomBank:
    """Reflections-only two-ear room impulse responses (direct path removed).

    Attributes
    ----------
    rir : (R, taps, 2) float32, channel 0 = left microphone (10 cm from the source).
    rt60_s : (R,) reverberation time, s.
    room_dims : (R, 3) length, width, height, m.
    drr_db : (R,) direct-to-reverberant ratio at the left microphone, dB.
    sample_rate : Hz.
    """

    rir: np.ndarray
    rt60_s: np.ndarray
    room_dims: np.ndarray
    drr_db: np.ndarray
    sample_rate: int

    @classmethod
    def load(cls, path: str | Path) -> RoomBank:
        """Read a bank saved by ``make_assets`` (keys: the attribute names)."""
        data = read_bank(path, ("rir", "rt60_s", "room_dims", "drr_db", "sample_rate"), "room bank")
        bank = cls(rir=data["rir"].astype(np.float32), rt60_s=data["rt60_s"].astype(float),
                   room_dims=data["room_dims"].astype(float), drr_db=data["drr_db"].astype(float),
                   sample_rate=int(data["sample_rate"]))
        if bank.rir.ndim != 3 or bank.rir.shape[2] != 2 or len(bank.rt60_s) != len(bank.rir):
            raise ValueError(
                f"room bank {path}: rir must be (R, taps, 2) matching rt60_s, got {bank.rir.shape}")
        for array in (bank.rir, bank.rt60_s, bank.room_dims, bank.drr_db):
            array.flags.writeable = False
        return bank

    @classmethod
    def load_default(cls) -> RoomBank:
        """The shipped office bank (``assets/audio/office_rirs.npz``), read once and cached."""
        return _default_bank()

    def __len__(self) -> int:
        return len(self.rir)


@functools.cache
def _default_bank() -> RoomBank:
    return RoomBank.load(DEFAULT_RIR_PATH)


def add_room(binaural: np.ndarray, rir_index: int, *, wet_gain: float = DEFAULT_WET_GAIN,
             bank: RoomBank | None = None) -> np.ndarray:
    """Add an office's reverberation tail to a binaural direct sound.

    The louder channel (the near ear's direct signal) excites both reflection-only RIR channels: the
    reverberant field is nearly the same at both ears, while the direct sound is not.

    Parameters
    ----------
    binaural : (n, 2) direct sound at the ears (e.g. from :func:`~nico_shake_env.audio.binaural.spatialize`).
    rir_index : which room of the bank.
    wet_gain : linear scale of the tail; 1 keeps the room's simulated direct-to-reverberant ratio.
    bank : rooms to use; default :meth:`RoomBank.load_default`. Its sample rate is assumed.

    Returns
    -------
    (n, 2) float32: direct + reverberation, same length (the tail beyond n is cut).
    """
    bank = bank if bank is not None else RoomBank.load_default()
    x = np.asarray(binaural, dtype=np.float32)
    if x.ndim != 2 or x.shape[1] != 2:
        raise ValueError(f"binaural must be (n, 2), got shape {x.shape}")
    if not 0 <= rir_index < len(bank):
        raise ValueError(f"rir_index must be in [0, {len(bank)}), got {rir_index}")
    n = len(x)
    if n == 0:
        return x.copy()
    near = x[:, int(np.argmax(channel_energy(x)))]
    taps = min(n, bank.rir.shape[1])  # taps beyond the signal length cannot reach the output
    n_fft = sfft.next_fast_len(n + taps - 1, real=True)
    wet = sfft.irfft(sfft.rfft(near, n_fft)[:, None] * _rir_spectrum(bank, rir_index, taps, n_fft), n_fft, axis=0)
    return x + np.float32(wet_gain) * wet[:n]


# The env's 18 shake actions make 6 clip lengths, in each of 4 rooms; a 2 s clip's spectrum takes 1.1 MB.
@functools.lru_cache(maxsize=32)
def _rir_spectrum(bank: RoomBank, rir_index: int, taps: int, n_fft: int) -> np.ndarray:
    """(n_fft // 2 + 1, 2) complex64: the spectrum of the room's first ``taps`` taps, computed once per length."""
    spectrum = sfft.rfft(bank.rir[rir_index, :taps], n_fft, axis=0)
    spectrum.flags.writeable = False
    return spectrum
