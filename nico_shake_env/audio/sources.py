"""Building blocks of the noises around the capsule: shaped noise, slow modulation, panning, short events.

All randomness comes from the ``rng`` argument (a :class:`numpy.random.Generator`): the same generator
state gives bit-identical output. Stereo arrays are ``(n, 2)``, channel 0 = left ear.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np
from scipy import fft as sfft

__all__ = ["Response", "add_event", "band", "clatter", "click", "decay", "pan_gains", "partly_coherent",
           "channel_energy", "room_tone", "shaped_noise", "slow_lfo", "stationary_noise", "thud", "typing",
           "wrapped_phase"]

Response = Callable[[np.ndarray], np.ndarray]


def band(lo: float, hi: float, *, tilt: float = 0.0) -> Response:
    """Smooth band-pass amplitude response (2nd-order skirts) with a power-law tilt ``f**-tilt/2``."""

    def response(f: np.ndarray) -> np.ndarray:
        f = np.maximum(f, 1.0)
        low, high = np.square(lo / f), np.square(f / hi)
        gain = 1.0 / np.sqrt((1 + low * low) * (1 + high * high))
        return gain * (f / 1000.0) ** (-tilt / 2) if tilt else gain

    return response


def shaped_noise(n: int, sample_rate: int, rng: np.random.Generator, response: Response,
                  channels: int = 1) -> np.ndarray:
    """Gaussian noise with amplitude spectrum ``response(f)``, unit RMS per channel: (n, channels) float32."""
    spec = sfft.rfft(rng.standard_normal((n, channels), dtype=np.float32), axis=0)
    spec *= response(sfft.rfftfreq(n, 1.0 / sample_rate)).astype(np.float32)[:, None]
    x = sfft.irfft(spec, n, axis=0)
    return x / np.maximum(np.sqrt(np.mean(x**2, axis=0)), 1e-12)


# Steady noise beds (servo broadband, office air conditioning and fans) are stationary: any stretch of them is as
# good as any other. So each is made once, as a take of _TAKE_S seconds from a fixed seed that loops seamlessly
# (it is synthesised in the frequency domain, hence periodic), and a shake hears a stretch starting at an offset
# drawn from its Generator: the statistics of shaped_noise at a tenth of its cost (made anew, a 1 s shake's noise
# needs four 48 000-point FFTs and the responses on every bin, 40 ms of the shake's 170; measured).
_TAKE_S = 8.0
_TAKE_SEED = 2018
_TAKES: dict[tuple[str, int], np.ndarray] = {}


def stationary_noise(name: str, response: Response, n: int, sample_rate: int, rng: np.random.Generator,
                     channels: int = 1) -> np.ndarray:
    """Unit-RMS noise with amplitude spectrum ``response(f)``: (n, channels) float32, each channel its own stretch.

    ``name`` identifies the noise bed (its response is read the first time the name is used at a rate); the same
    Generator state gives the same stretches.
    """
    key = (name, sample_rate)
    take = _TAKES.get(key)
    if take is None:
        length = int(_TAKE_S * sample_rate)
        seeded = np.random.default_rng([_TAKE_SEED, zlib.crc32(name.encode())])
        take = shaped_noise(length, sample_rate, seeded, response)[:, 0]
        take = take.astype(np.float32)
        take.flags.writeable = False
        _TAKES[key] = take
    length = len(take)
    out = np.empty((n, channels), dtype=np.float32)
    for c in range(channels):
        start = int(rng.integers(length))
        if start + n <= length:
            out[:, c] = take[start : start + n]
        else:
            out[:, c] = np.take(take, np.arange(start, start + n), mode="wrap")
    return out


def channel_energy(x: np.ndarray) -> np.ndarray:
    """Sum of squares of each channel of ``x`` (n, channels), accumulated in float64: (channels,).

    Not a BLAS dot: OpenBLAS threads a dot this long, and its threads fight the recorder's worker processes for
    the cores (the paper protocol recorded in 116-137 s with it, 81 s without, on 2 workers).
    """
    return np.array([np.square(c).sum(dtype=np.float64) for c in x.T])


def wrapped_phase(cycles: np.ndarray) -> np.ndarray:
    """The phase ``2 pi * cycles`` wrapped to [0, 2 pi) as float32, (n,) -> (n,): float32 sines of it lose
    nothing to the number of cycles gone by (wrapping is done in float64)."""
    return (2 * np.pi * (cycles - np.floor(cycles))).astype(np.float32)


def partly_coherent(n: int, sample_rate: int, rng: np.random.Generator, response: Response,
                     coherence: float) -> np.ndarray:
    """Stereo noise (n, 2) whose channels share a fraction ``coherence`` of their power."""
    common = shaped_noise(n, sample_rate, rng, response)
    own = shaped_noise(n, sample_rate, rng, response, channels=2)
    return np.sqrt(coherence) * common + np.sqrt(1 - coherence) * own


def slow_lfo(n: int, sample_rate: int, rng: np.random.Generator, *, rate_hz: float) -> np.ndarray:
    """Smooth random modulation (n,), zero mean, unit-ish amplitude, bandwidth ``rate_hz``."""
    knots = max(int(n / sample_rate * rate_hz) + 2, 2)
    return np.interp(np.arange(n), np.linspace(0, n - 1, knots), rng.uniform(-1, 1, knots))


def pan_gains(p: float | np.ndarray) -> tuple:
    """Constant-power gains (left, right) for pan ``p`` in [-1, 1], +1 = fully left."""
    angle = (1 - np.asarray(p)) * np.pi / 4
    return np.cos(angle), np.sin(angle)


def add_event(out: np.ndarray, event: np.ndarray, start: int, pan: float, gain: float) -> None:
    """Add a mono ``event`` into stereo ``out`` at sample ``start`` (clipped to ``out``), panned."""
    if start < 0:
        event, start = event[-start:], 0
    seg = event[: max(len(out) - start, 0)] * gain
    left, right = pan_gains(pan)
    out[start : start + len(seg), 0] += left * seg
    out[start : start + len(seg), 1] += right * seg


def decay(n: int, sample_rate: int, tau_s: float) -> np.ndarray:
    return np.exp(-np.arange(n) / (tau_s * sample_rate))


def click(sample_rate: int, rng: np.random.Generator, *, freq_hz: float, tau_s: float) -> np.ndarray:
    """Short mechanical click: a noise burst and a damped resonance, peak ~1."""
    n = int(8 * tau_s * sample_rate) + 1
    t = np.arange(n) / sample_rate
    env = decay(n, sample_rate, tau_s)
    x = env * (0.6 * rng.standard_normal(n) + np.sin(2 * np.pi * freq_hz * t))
    return x / np.max(np.abs(x))


def thud(sample_rate: int, rng: np.random.Generator, *, freq_hz: float, tau_s: float) -> np.ndarray:
    """Low impact (footstep, door): damped low sine plus low-passed noise, peak ~1."""
    from scipy import signal as sps  # here, not at import: the replay path needs none of it
    n = int(6 * tau_s * sample_rate) + 1
    t = np.arange(n) / sample_rate
    noise = sps.lfilter([0.05], [1, -0.95], rng.standard_normal(n))
    x = decay(n, sample_rate, tau_s) * (np.sin(2 * np.pi * freq_hz * t) + 2.0 * noise)
    return x / np.max(np.abs(x))


def clatter(sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """Cup/cutlery clink: a few inharmonic partials (2-9 kHz) with 30-200 ms decays, peak ~1."""
    n = int(0.6 * sample_rate)
    t = np.arange(n) / sample_rate
    x = np.zeros(n)
    for _ in range(rng.integers(3, 7)):
        x += rng.uniform(0.3, 1) * np.exp(-t / rng.uniform(0.03, 0.2)) * np.sin(
            2 * np.pi * rng.uniform(2000, 9000) * t + rng.uniform(0, 2 * np.pi))
    return x / np.max(np.abs(x))


def typing(out: np.ndarray, sample_rate: int, rng: np.random.Generator, *, start_s: float, keys: int,
            pan: float, gain: float) -> None:
    """Add a typing burst: ``keys`` key presses (down + softer up click) at ~6 keys/s with word gaps."""
    t = start_s
    for _ in range(keys):
        down = click(sample_rate, rng, freq_hz=rng.uniform(2000, 4500), tau_s=rng.uniform(0.002, 0.004))
        add_event(out, down, int(t * sample_rate), pan, gain * rng.uniform(0.6, 1))
        up = click(sample_rate, rng, freq_hz=rng.uniform(2500, 5000), tau_s=0.002)
        add_event(out, up, int((t + rng.uniform(0.06, 0.11)) * sample_rate), pan, gain * 0.4)
        t += rng.lognormal(np.log(0.15), 0.35) + (rng.uniform(0.2, 0.5) if rng.random() < 0.15 else 0.0)


def room_tone(n: int, sample_rate: int, rng: np.random.Generator, rms: float) -> np.ndarray:
    return rms * partly_coherent(n, sample_rate, rng, band(30, 6000, tilt=1.0), coherence=0.2)
