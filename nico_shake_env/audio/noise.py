"""Noises around the capsule: servo ego noise, office background, external-noise clips.

All randomness comes from the ``rng`` argument (a :class:`numpy.random.Generator`): the same generator
state gives bit-identical output. Every function returns float32 arrays of shape ``(n_samples, 2)``,
channel 0 = left ear, channel 1 = right ear.
"""

from __future__ import annotations

from collections.abc import Callable
from math import gcd
from pathlib import Path

import numpy as np
import soundfile as sf
from scipy import fft as sfft

from ..recording import SAMPLE_RATE  # of the shipped noise clips and of NoiseBank's output

MX64_GEAR_RATIO = 200.0
"""Dynamixel MX-64 gear reduction: motor shaft speed = 200 x joint speed."""

MX64_NO_LOAD_SPEED = 6.6
"""Dynamixel MX-64 no-load speed at the output horn (rad/s, 63 rpm at 12 V)."""

SILENT_REFERENCE_RMS = 0.1
"""RMS (-20 dBFS) that :func:`mix_external` scales the noise to when the signal is silent."""

_EGO_SPEED_EXPONENT = 1.5  # gear noise amplitude ~ speed**1.5: +9 dB per doubling of speed
_EGO_HUM_RMS = 0.01  # holding hum at standstill, -40 dB below full speed
_EGO_RIGHT_GAIN = 10 ** (-1.5 / 20)  # elbow servo ~25 cm away, slightly left: right ear -1.5 dB
_EGO_ITD_S = 1e-4  # ... and 0.1 ms later
_STOP_LOW = 0.05  # stop click: |speed| falls below 5 % of no-load speed ...
_STOP_HIGH = 0.25  # ... having been above 25 % within the last _STOP_WINDOW_S (braking at turnaround)
_STOP_WINDOW_S = 0.05
_STOP_CLICK_PEAK = 2.0  # click peak amplitude per unit of the preceding normalised speed

_Response = Callable[[np.ndarray], np.ndarray]


# --------------------------------------------------------------------------- helpers


def _band(lo: float, hi: float, *, tilt: float = 0.0) -> _Response:
    """Smooth band-pass amplitude response (2nd-order skirts) with a power-law tilt ``f**-tilt/2``."""

    def response(f: np.ndarray) -> np.ndarray:
        f = np.maximum(f, 1.0)
        low, high = np.square(lo / f), np.square(f / hi)
        gain = 1.0 / np.sqrt((1 + low * low) * (1 + high * high))
        return gain * (f / 1000.0) ** (-tilt / 2) if tilt else gain

    return response


def _shaped_noise(n: int, sample_rate: int, rng: np.random.Generator, response: _Response,
                  channels: int = 1) -> np.ndarray:
    """Gaussian noise with amplitude spectrum ``response(f)``, unit RMS per channel: (n, channels) float32."""
    spec = sfft.rfft(rng.standard_normal((n, channels), dtype=np.float32), axis=0)
    spec *= response(sfft.rfftfreq(n, 1.0 / sample_rate)).astype(np.float32)[:, None]
    x = sfft.irfft(spec, n, axis=0)
    return x / np.maximum(np.sqrt(np.mean(x**2, axis=0)), 1e-12)


def _partly_coherent(n: int, sample_rate: int, rng: np.random.Generator, response: _Response,
                     coherence: float) -> np.ndarray:
    """Stereo noise (n, 2) whose channels share a fraction ``coherence`` of their power."""
    common = _shaped_noise(n, sample_rate, rng, response)
    own = _shaped_noise(n, sample_rate, rng, response, channels=2)
    return np.sqrt(coherence) * common + np.sqrt(1 - coherence) * own


def _slow_lfo(n: int, sample_rate: int, rng: np.random.Generator, *, rate_hz: float) -> np.ndarray:
    """Smooth random modulation (n,), zero mean, unit-ish amplitude, bandwidth ``rate_hz``."""
    knots = max(int(n / sample_rate * rate_hz) + 2, 2)
    return np.interp(np.arange(n), np.linspace(0, n - 1, knots), rng.uniform(-1, 1, knots))


def _pan(p: float | np.ndarray) -> tuple:
    """Constant-power gains (left, right) for pan ``p`` in [-1, 1], +1 = fully left."""
    angle = (1 - np.asarray(p)) * np.pi / 4
    return np.cos(angle), np.sin(angle)


def _add_event(out: np.ndarray, event: np.ndarray, start: int, pan: float, gain: float) -> None:
    """Add a mono ``event`` into stereo ``out`` at sample ``start`` (clipped to ``out``), panned."""
    if start < 0:
        event, start = event[-start:], 0
    seg = event[: max(len(out) - start, 0)] * gain
    left, right = _pan(pan)
    out[start : start + len(seg), 0] += left * seg
    out[start : start + len(seg), 1] += right * seg


def _decay(n: int, sample_rate: int, tau_s: float) -> np.ndarray:
    return np.exp(-np.arange(n) / (tau_s * sample_rate))


def _click(sample_rate: int, rng: np.random.Generator, *, freq_hz: float, tau_s: float) -> np.ndarray:
    """Short mechanical click: a noise burst and a damped resonance, peak ~1."""
    n = int(8 * tau_s * sample_rate) + 1
    t = np.arange(n) / sample_rate
    env = _decay(n, sample_rate, tau_s)
    x = env * (0.6 * rng.standard_normal(n) + np.sin(2 * np.pi * freq_hz * t))
    return x / np.max(np.abs(x))


def _thud(sample_rate: int, rng: np.random.Generator, *, freq_hz: float, tau_s: float) -> np.ndarray:
    """Low impact (footstep, door): damped low sine plus low-passed noise, peak ~1."""
    from scipy import signal as sps  # here, not at import: the replay path needs none of it
    n = int(6 * tau_s * sample_rate) + 1
    t = np.arange(n) / sample_rate
    noise = sps.lfilter([0.05], [1, -0.95], rng.standard_normal(n))
    x = _decay(n, sample_rate, tau_s) * (np.sin(2 * np.pi * freq_hz * t) + 2.0 * noise)
    return x / np.max(np.abs(x))


def _clatter(sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """Cup/cutlery clink: a few inharmonic partials (2-9 kHz) with 30-200 ms decays, peak ~1."""
    n = int(0.6 * sample_rate)
    t = np.arange(n) / sample_rate
    x = np.zeros(n)
    for _ in range(rng.integers(3, 7)):
        x += rng.uniform(0.3, 1) * np.exp(-t / rng.uniform(0.03, 0.2)) * np.sin(
            2 * np.pi * rng.uniform(2000, 9000) * t + rng.uniform(0, 2 * np.pi))
    return x / np.max(np.abs(x))


def _typing(out: np.ndarray, sample_rate: int, rng: np.random.Generator, *, start_s: float, keys: int,
            pan: float, gain: float) -> None:
    """Add a typing burst: ``keys`` key presses (down + softer up click) at ~6 keys/s with word gaps."""
    t = start_s
    for _ in range(keys):
        down = _click(sample_rate, rng, freq_hz=rng.uniform(2000, 4500), tau_s=rng.uniform(0.002, 0.004))
        _add_event(out, down, int(t * sample_rate), pan, gain * rng.uniform(0.6, 1))
        up = _click(sample_rate, rng, freq_hz=rng.uniform(2500, 5000), tau_s=0.002)
        _add_event(out, up, int((t + rng.uniform(0.06, 0.11)) * sample_rate), pan, gain * 0.4)
        t += rng.lognormal(np.log(0.15), 0.35) + (rng.uniform(0.2, 0.5) if rng.random() < 0.15 else 0.0)


def _room_tone(n: int, sample_rate: int, rng: np.random.Generator, rms: float) -> np.ndarray:
    return rms * _partly_coherent(n, sample_rate, rng, _band(30, 6000, tilt=1.0), coherence=0.2)


# --------------------------------------------------------------------------- ego noise


def ego_noise(joint_speed: np.ndarray, n_samples: int, sample_rate: int, rng: np.random.Generator, *,
              level: float = 1.0) -> np.ndarray:
    """Dynamixel MX-64 elbow servo noise heard at the ears.

    A gear-whine tone at the motor shaft frequency ``200 * |speed| / 2 pi`` (210 Hz at full speed) with
    harmonics weighted to the 200 Hz - 3 kHz gear-mesh band, plus broadband motor/gear noise; both scale
    with ``(|speed| / 6.6 rad/s) ** 1.5``. At standstill only a holding hum 40 dB below full speed
    remains. A short stop click is added where |speed| falls below 5 % of the no-load speed within 50 ms
    of being above 25 % (braking at a turnaround), its peak proportional to that prior speed. The servo
    sits ~25 cm from both ears: the right channel is the left one 1.5 dB quieter and 0.1 ms later.

    Parameters
    ----------
    joint_speed : (m,) joint angular speed in rad/s (sign ignored), sampled uniformly over the clip
        (``m >= 1``; linear interpolation in between).
    n_samples, sample_rate : clip length and rate.
    rng : source of all randomness.
    level : linear scale; 1.0 gives a left-channel RMS of 1.0 at constant no-load speed (6.6 rad/s).

    Returns
    -------
    (n_samples, 2) float32
    """
    speed = np.abs(np.asarray(joint_speed, dtype=float).ravel())
    if speed.size == 0 or not np.all(np.isfinite(speed)):
        raise ValueError("joint_speed must be a non-empty array of finite values")
    speed_t = np.interp(np.linspace(0, 1, n_samples), np.linspace(0, 1, speed.size), speed)
    s = np.minimum(speed_t / MX64_NO_LOAD_SPEED, 1.5)
    env = s**_EGO_SPEED_EXPONENT

    # Gear whine: harmonics k * f_motor via the Chebyshev recurrence sin(k x) = 2 cos x sin((k-1)x) - ...
    f_motor = MX64_GEAR_RATIO * speed_t / (2 * np.pi) * (1 + 0.01 * _slow_lfo(n_samples, sample_rate, rng,
                                                                               rate_hz=8.0))
    phase = 2 * np.pi * np.cumsum(f_motor) / sample_rate + rng.uniform(0, 2 * np.pi)
    weight = _band(200.0, 3000.0)
    f_full = MX64_GEAR_RATIO * MX64_NO_LOAD_SPEED / (2 * np.pi)
    harmonics = np.arange(1, 15)
    amp = harmonics**-0.5
    norm = np.sqrt(np.sum((amp * weight(harmonics * f_full)) ** 2) / 2)
    # Band weights change slowly: evaluate them once per 64-sample step (1.3 ms at 48 kHz).
    weights = amp * weight(f_motor[::64, None] * harmonics)
    two_cos, prev, cur = 2 * np.cos(phase), np.zeros(n_samples), np.sin(phase)
    tone = np.zeros(n_samples)
    for w in weights.T:
        tone += np.repeat(w, 64)[:n_samples] * cur
        prev, cur = cur, two_cos * cur - prev
    broadband = _shaped_noise(n_samples, sample_rate, rng, _band(300.0, 8000.0, tilt=1.0))[:, 0]
    x = env * np.sqrt(0.5) * (tone / norm + broadband)

    hum_t = np.arange(n_samples) / sample_rate
    hum = np.sin(2 * np.pi * 100.0 * hum_t) + 0.5 * _shaped_noise(n_samples, sample_rate, rng,
                                                                   _band(50.0, 1000.0))[:, 0]
    x += _EGO_HUM_RMS * hum / np.sqrt(0.5 + 0.25)

    below = s < _STOP_LOW
    window = max(int(_STOP_WINDOW_S * sample_rate), 1)
    for i in np.flatnonzero(below[1:] & ~below[:-1]) + 1:
        peak = s[max(i - window, 0) : i].max()
        if peak > _STOP_HIGH:
            click = _click(sample_rate, rng, freq_hz=rng.uniform(1500, 3500), tau_s=0.003)
            seg = click[: n_samples - i]
            x[i : i + len(seg)] += _STOP_CLICK_PEAK * peak * seg

    delay = int(round(_EGO_ITD_S * sample_rate))
    out = np.empty((n_samples, 2), dtype=np.float32)
    out[:, 0] = level * x
    out[:, 1] = 0.0
    out[delay:, 1] = level * _EGO_RIGHT_GAIN * x[: n_samples - delay]
    return out


# --------------------------------------------------------------------------- office background


def office_background(n_samples: int, sample_rate: int, rng: np.random.Generator, *,
                      level: float = 1.0) -> np.ndarray:
    """Office ambience at the robot's ears.

    Steady part: brown-ish HVAC rumble, computer fans (pink band plus a blade-pass tone) with little
    coherence between the ears (30 % shared power), scaled to RMS ``level`` per channel. Transients
    drawn from ``rng`` as Poisson events: keyboard bursts (0.25 /s), footsteps (0.15 /s) and a distant
    door (0.03 /s), each at a random direction and distance (peaks 0.3-3 x ``level``).

    Returns
    -------
    (n_samples, 2) float32
    """
    duration = n_samples / sample_rate
    t = np.arange(n_samples) / sample_rate
    hvac, fans = _band(20.0, 3000.0, tilt=2.0), _band(150.0, 6000.0, tilt=1.0)
    steady = _partly_coherent(n_samples, sample_rate, rng,
                              lambda f: np.sqrt(hvac(f) ** 2 + 0.25 * fans(f) ** 2), coherence=0.3)
    blade = rng.uniform(180.0, 300.0)
    steady += 0.15 * np.sin(2 * np.pi * blade * t[:, None] + rng.uniform(0, 2 * np.pi, 2))
    steady *= level / np.sqrt(np.mean(steady**2, axis=0))

    events = np.zeros((n_samples, 2))
    for _ in range(rng.poisson(0.25 * duration)):
        _typing(events, sample_rate, rng, start_s=rng.uniform(-0.5, duration), keys=int(rng.integers(3, 12)),
                pan=rng.uniform(-1, 1), gain=level * rng.uniform(0.3, 1.0))
    for _ in range(rng.poisson(0.15 * duration)):
        step = _thud(sample_rate, rng, freq_hz=rng.uniform(60, 140), tau_s=rng.uniform(0.02, 0.04))
        _add_event(events, step, int(rng.uniform(0, duration) * sample_rate), rng.uniform(-1, 1),
                   level * rng.uniform(0.5, 1.5))
    for _ in range(rng.poisson(0.03 * duration)):
        door = _thud(sample_rate, rng, freq_hz=rng.uniform(40, 80), tau_s=rng.uniform(0.08, 0.15))
        _add_event(events, door, int(rng.uniform(0, duration) * sample_rate), rng.uniform(-1, 1),
                   level * rng.uniform(1.0, 3.0))
    return (steady + events).astype(np.float32)


# --------------------------------------------------------------------------- external-noise clips


def traffic_noise(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """Street traffic: swelling brown rumble and passing vehicles (Doppler engine tone, tyre hiss, pan).

    Returns (n_samples, 2) float32 of arbitrary level (peak-normalise before saving).
    """
    t = np.arange(n_samples) / sample_rate
    duration = n_samples / sample_rate
    swell = 1 + 0.5 * _slow_lfo(n_samples, sample_rate, rng, rate_hz=0.5)
    out = _partly_coherent(n_samples, sample_rate, rng, _band(20.0, 1500.0, tilt=2.0), 0.6) * swell[:, None]
    for _ in range(1 + rng.poisson(duration / 1.5)):
        t0, v, d0 = rng.uniform(0, duration), rng.uniform(8, 16), rng.uniform(8, 30)
        x = v * (t - t0)
        r = np.hypot(x, d0)
        f_engine = rng.uniform(40, 110) * 343.0 / (343.0 + v * x / r)  # Doppler: falls as it passes
        phase = 2 * np.pi * np.cumsum(f_engine) / sample_rate
        engine = sum(np.sin(k * phase) / k for k in range(1, 6))
        tyres = _shaped_noise(n_samples, sample_rate, rng, _band(300.0, 4000.0))[:, 0]
        left, right = _pan(np.clip(x / r, -1, 1) * rng.choice([-1, 1]))
        vehicle = (d0 / r) ** 1.5 * rng.uniform(1, 3) * (0.6 * engine + tyres)
        out += np.stack([left * vehicle, right * vehicle], axis=1)
    return out.astype(np.float32)


def _voice(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """One speech-like voice (n,): glottal sawtooth + breath through moving formants, 3.5-5 Hz syllables."""
    from scipy import signal as sps  # here, not at import: the replay path needs none of it
    t = np.arange(n_samples) / sample_rate
    f0 = rng.uniform(90, 230) * (1 + 0.12 * _slow_lfo(n_samples, sample_rate, rng, rate_hz=3.0))
    source = sps.sawtooth(2 * np.pi * np.cumsum(f0) / sample_rate) + 0.3 * rng.standard_normal(n_samples)
    nfft, hop = 1024, 256
    freqs, frames, spec = sps.stft(source, sample_rate, nperseg=nfft, noverlap=nfft - hop)
    # One vowel target per syllable (F1, F2, F3), glided linearly between syllables.
    rate = rng.uniform(3.5, 5.0)
    n_syl = int(n_samples / sample_rate * rate) + 2
    targets = np.stack([rng.uniform(300, 800, n_syl), rng.uniform(900, 2300, n_syl),
                        rng.uniform(2400, 3100, n_syl)], axis=1)
    syl_times = np.arange(n_syl) / rate
    formants = np.stack([np.interp(frames, syl_times, targets[:, i]) for i in range(3)], axis=1)
    bandwidth = np.array([80.0, 120.0, 160.0])
    gain = np.exp(-0.5 * ((freqs[:, None, None] - formants[None]) / bandwidth) ** 2) @ np.array([1, 0.6, 0.3])
    x = sps.istft(spec * (gain + 0.02), sample_rate, nperseg=nfft, noverlap=nfft - hop)[1][:n_samples]
    x = np.pad(x, (0, n_samples - len(x)))
    syllables = np.maximum(np.sin(2 * np.pi * rate * t + rng.uniform(0, 2 * np.pi)), 0) ** 0.7
    phrases = _slow_lfo(n_samples, sample_rate, rng, rate_hz=1.0) > -0.6  # occasional pauses
    x *= syllables * np.convolve(phrases, np.hanning(2001) / np.sum(np.hanning(2001)), mode="same")
    return x / max(np.sqrt(np.mean(x**2)), 1e-12)


def babble_noise(n_samples: int, sample_rate: int, rng: np.random.Generator, *,
                 voices: int = 6) -> np.ndarray:
    """Several people speaking at once (speech-shaped, syllabic 4 Hz modulation), spread in azimuth.

    Returns (n_samples, 2) float32 of arbitrary level.
    """
    out = _room_tone(n_samples, sample_rate, rng, 0.05)
    for _ in range(voices):
        left, right = _pan(rng.uniform(-1, 1))
        v = _voice(n_samples, sample_rate, rng) * rng.uniform(0.4, 1.0)
        out += np.stack([left * v, right * v], axis=1)
    return out.astype(np.float32)


def hvac_noise(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """Air conditioning: brown-pink airflow rumble with slow flutter and a fan blade-pass tone.

    Returns (n_samples, 2) float32 of arbitrary level.
    """
    t = np.arange(n_samples) / sample_rate
    flutter = 1 + 0.1 * _slow_lfo(n_samples, sample_rate, rng, rate_hz=0.6)
    out = _partly_coherent(n_samples, sample_rate, rng, _band(25.0, 4000.0, tilt=1.6), 0.5) * flutter[:, None]
    blade = rng.uniform(90, 160)
    tone = 0.15 * np.sin(2 * np.pi * blade * t) + 0.07 * np.sin(4 * np.pi * blade * t)
    return (out + tone[:, None]).astype(np.float32)


def keyboard_noise(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """One or two people typing nearby (click transients at typing rhythm) over faint room tone.

    Returns (n_samples, 2) float32 of arbitrary level.
    """
    duration = n_samples / sample_rate
    out = _room_tone(n_samples, sample_rate, rng, 0.01)
    for _ in range(rng.integers(1, 3)):
        _typing(out, sample_rate, rng, start_s=rng.uniform(0, 0.3), keys=int(duration * 8),
                pan=rng.uniform(-1, 1), gain=rng.uniform(0.5, 1))
    return out.astype(np.float32)


def footsteps_noise(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """A person walking past (heel thud + scuff every ~0.55 s, passing from one side to the other).

    Returns (n_samples, 2) float32 of arbitrary level.
    """
    duration = n_samples / sample_rate
    out = _room_tone(n_samples, sample_rate, rng, 0.01)
    period, direction = rng.uniform(0.5, 0.6), rng.choice([-1.0, 1.0])
    for i, start in enumerate(np.arange(rng.uniform(0, period), duration, period)):
        pos = direction * (2 * start / duration - 1)
        gain = 1 / (1 + 2 * pos**2) * (1 if i % 2 else 0.8)  # loudest when closest; alternating feet
        heel = _thud(sample_rate, rng, freq_hz=rng.uniform(70, 130), tau_s=rng.uniform(0.02, 0.035))
        scuff = 0.2 * _click(sample_rate, rng, freq_hz=rng.uniform(1500, 3000), tau_s=0.01)
        _add_event(out, heel, int(start * sample_rate), pos, gain)
        _add_event(out, scuff, int((start + 0.05) * sample_rate), pos, gain)
    return out.astype(np.float32)


def cafe_noise(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """Cafeteria: dense babble (10 voices) plus cup and cutlery clatter (~2 /s).

    Returns (n_samples, 2) float32 of arbitrary level.
    """
    out = babble_noise(n_samples, sample_rate, rng, voices=10).astype(float)
    out *= 1 / np.sqrt(np.mean(out**2))
    for _ in range(rng.poisson(2.0 * n_samples / sample_rate)):
        _add_event(out, _clatter(sample_rate, rng), int(rng.integers(0, n_samples)), rng.uniform(-1, 1),
                   rng.uniform(0.5, 2.5))
    return out.astype(np.float32)


NOISE_CLIPS: dict[str, Callable[[int, int, np.random.Generator], np.ndarray]] = {
    "traffic": traffic_noise,
    "babble": babble_noise,
    "hvac": hvac_noise,
    "keyboard": keyboard_noise,
    "footsteps": footsteps_noise,
    "cafe": cafe_noise,
}
"""The external-noise clips shipped in ``recordings/noise/`` (name -> synthesis function)."""


# --------------------------------------------------------------------------- noise bank and mixing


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
        """The clips shipped in the repository's ``recordings/noise/``."""
        return cls(Path(__file__).resolve().parents[2] / "recordings" / "noise")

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
    the shipped ``recordings/noise``) are loaded the first time the gain is above 0.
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
        """``audio`` (n, 2) with a random noise clip mixed in at the gain; unchanged (no draw) at gain 0."""
        if self._gain == 0.0:
            return audio
        if sample_rate != SAMPLE_RATE:
            raise ValueError(f"external noise is mixed at {SAMPLE_RATE} Hz; this audio is at {sample_rate} Hz")
        return mix_external(audio, self._bank.sample(len(audio), rng), self._gain)


def _load_clip(path: Path) -> np.ndarray:
    """Read one clip as (n, 2) float32 at 48 kHz; errors name the file."""
    from scipy import signal as sps  # here, not at import: the replay path needs none of it
    try:
        data, rate = sf.read(path, dtype="float32", always_2d=True)
    except Exception as exc:  # soundfile raises several types (LibsndfileError, RuntimeError, ...)
        raise ValueError(f"cannot read noise clip {path}: {exc}") from exc
    if data.shape[0] == 0 or data.shape[1] > 2:
        raise ValueError(f"noise clip {path} must be non-empty mono or stereo, got shape {data.shape}")
    if not np.all(np.isfinite(data)):
        raise ValueError(f"noise clip {path} contains NaN or inf samples")
    if rate != SAMPLE_RATE:
        g = gcd(int(rate), SAMPLE_RATE)
        data = sps.resample_poly(data, SAMPLE_RATE // g, int(rate) // g, axis=0).astype(np.float32)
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
