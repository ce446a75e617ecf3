"""The generators of the shipped external-noise clips (``nico_shake_env/assets/noise/``), run offline by
``python -m nico_shake_env.audio.make_assets``; the env only reads the clips they wrote.

All randomness comes from the ``rng`` argument; every function returns float32 ``(n_samples, 2)``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .sources import (
    add_event,
    band,
    clatter,
    click,
    pan_gains,
    partly_coherent,
    room_tone,
    shaped_noise,
    slow_lfo,
    thud,
    typing,
)

__all__ = ["NOISE_CLIPS", "babble_noise", "cafe_noise", "footsteps_noise", "hvac_noise", "keyboard_noise",
           "traffic_noise"]


def traffic_noise(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """Street traffic: swelling brown rumble and passing vehicles (Doppler engine tone, tyre hiss, pan).

    Returns (n_samples, 2) float32 of arbitrary level (peak-normalise before saving).
    """
    t = np.arange(n_samples) / sample_rate
    duration = n_samples / sample_rate
    swell = 1 + 0.5 * slow_lfo(n_samples, sample_rate, rng, rate_hz=0.5)
    out = partly_coherent(n_samples, sample_rate, rng, band(20.0, 1500.0, tilt=2.0), 0.6) * swell[:, None]
    for _ in range(1 + rng.poisson(duration / 1.5)):
        t0, v, d0 = rng.uniform(0, duration), rng.uniform(8, 16), rng.uniform(8, 30)
        x = v * (t - t0)
        r = np.hypot(x, d0)
        f_engine = rng.uniform(40, 110) * 343.0 / (343.0 + v * x / r)  # Doppler: falls as it passes
        phase = 2 * np.pi * np.cumsum(f_engine) / sample_rate
        engine = sum(np.sin(k * phase) / k for k in range(1, 6))
        tyres = shaped_noise(n_samples, sample_rate, rng, band(300.0, 4000.0))[:, 0]
        left, right = pan_gains(np.clip(x / r, -1, 1) * rng.choice([-1, 1]))
        vehicle = (d0 / r) ** 1.5 * rng.uniform(1, 3) * (0.6 * engine + tyres)
        out += np.stack([left * vehicle, right * vehicle], axis=1)
    return out.astype(np.float32)


def _voice(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """One speech-like voice (n,): glottal sawtooth + breath through moving formants, 3.5-5 Hz syllables."""
    from scipy import signal as sps  # here, not at import: the replay path needs none of it
    t = np.arange(n_samples) / sample_rate
    f0 = rng.uniform(90, 230) * (1 + 0.12 * slow_lfo(n_samples, sample_rate, rng, rate_hz=3.0))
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
    phrases = slow_lfo(n_samples, sample_rate, rng, rate_hz=1.0) > -0.6  # occasional pauses
    x *= syllables * np.convolve(phrases, np.hanning(2001) / np.sum(np.hanning(2001)), mode="same")
    return x / max(np.sqrt(np.mean(x**2)), 1e-12)


def babble_noise(n_samples: int, sample_rate: int, rng: np.random.Generator, *,
                 voices: int = 6) -> np.ndarray:
    """Several people speaking at once (speech-shaped, syllabic 4 Hz modulation), spread in azimuth.

    Returns (n_samples, 2) float32 of arbitrary level.
    """
    out = room_tone(n_samples, sample_rate, rng, 0.05)
    for _ in range(voices):
        left, right = pan_gains(rng.uniform(-1, 1))
        v = _voice(n_samples, sample_rate, rng) * rng.uniform(0.4, 1.0)
        out += np.stack([left * v, right * v], axis=1)
    return out.astype(np.float32)


def hvac_noise(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """Air conditioning: brown-pink airflow rumble with slow flutter and a fan blade-pass tone.

    Returns (n_samples, 2) float32 of arbitrary level.
    """
    t = np.arange(n_samples) / sample_rate
    flutter = 1 + 0.1 * slow_lfo(n_samples, sample_rate, rng, rate_hz=0.6)
    out = partly_coherent(n_samples, sample_rate, rng, band(25.0, 4000.0, tilt=1.6), 0.5) * flutter[:, None]
    blade = rng.uniform(90, 160)
    tone = 0.15 * np.sin(2 * np.pi * blade * t) + 0.07 * np.sin(4 * np.pi * blade * t)
    return (out + tone[:, None]).astype(np.float32)


def keyboard_noise(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """One or two people typing nearby (click transients at typing rhythm) over faint room tone.

    Returns (n_samples, 2) float32 of arbitrary level.
    """
    duration = n_samples / sample_rate
    out = room_tone(n_samples, sample_rate, rng, 0.01)
    for _ in range(rng.integers(1, 3)):
        typing(out, sample_rate, rng, start_s=rng.uniform(0, 0.3), keys=int(duration * 8),
                pan=rng.uniform(-1, 1), gain=rng.uniform(0.5, 1))
    return out.astype(np.float32)


def footsteps_noise(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """A person walking past (heel thud + scuff every ~0.55 s, passing from one side to the other).

    Returns (n_samples, 2) float32 of arbitrary level.
    """
    duration = n_samples / sample_rate
    out = room_tone(n_samples, sample_rate, rng, 0.01)
    period, direction = rng.uniform(0.5, 0.6), rng.choice([-1.0, 1.0])
    for i, start in enumerate(np.arange(rng.uniform(0, period), duration, period)):
        pos = direction * (2 * start / duration - 1)
        gain = 1 / (1 + 2 * pos**2) * (1 if i % 2 else 0.8)  # loudest when closest; alternating feet
        heel = thud(sample_rate, rng, freq_hz=rng.uniform(70, 130), tau_s=rng.uniform(0.02, 0.035))
        scuff = 0.2 * click(sample_rate, rng, freq_hz=rng.uniform(1500, 3000), tau_s=0.01)
        add_event(out, heel, int(start * sample_rate), pos, gain)
        add_event(out, scuff, int((start + 0.05) * sample_rate), pos, gain)
    return out.astype(np.float32)


def cafe_noise(n_samples: int, sample_rate: int, rng: np.random.Generator) -> np.ndarray:
    """Cafeteria: dense babble (10 voices) plus cup and cutlery clatter (~2 /s).

    Returns (n_samples, 2) float32 of arbitrary level.
    """
    out = babble_noise(n_samples, sample_rate, rng, voices=10).astype(float)
    out *= 1 / np.sqrt(np.mean(out**2))
    for _ in range(rng.poisson(2.0 * n_samples / sample_rate)):
        add_event(out, clatter(sample_rate, rng), int(rng.integers(0, n_samples)), rng.uniform(-1, 1),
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
"""The external-noise clips shipped in ``nico_shake_env/assets/noise/`` (name -> synthesis function)."""
