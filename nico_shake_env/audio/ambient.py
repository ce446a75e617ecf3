"""The noises the simulated ears always hear: the elbow servo's ego noise and the office around the robot.

All randomness comes from the ``rng`` argument (a :class:`numpy.random.Generator`): the same generator
state gives bit-identical output. Both return float32 arrays of shape ``(n_samples, 2)``, channel 0 = left.
"""

from __future__ import annotations

import numpy as np

from ..commands import MX64_NO_LOAD_SPEED_RAD_S
from .sources import add_event, band, channel_energy, click, slow_lfo, stationary_noise, thud, typing, wrapped_phase

__all__ = ["MX64_GEAR_RATIO", "ego_noise", "office_background"]

MX64_GEAR_RATIO = 200.0
"""Dynamixel MX-64 gear reduction: motor shaft speed = 200 x joint speed."""

_EGO_SPEED_EXPONENT = 1.5  # gear noise amplitude ~ speed**1.5: +9 dB per doubling of speed
_EGO_HUM_RMS = 0.01  # holding hum at standstill, -40 dB below full speed
_EGO_RIGHT_GAIN = 10 ** (-1.5 / 20)  # elbow servo ~25 cm away, slightly left: right ear -1.5 dB
_EGO_ITD_S = 1e-4  # ... and 0.1 ms later
_STOP_LOW = 0.05  # stop click: |speed| falls below 5 % of no-load speed ...
_STOP_HIGH = 0.25  # ... having been above 25 % within the last _STOP_WINDOW_S (braking at turnaround)
_STOP_WINDOW_S = 0.05
_STOP_CLICK_PEAK = 2.0  # click peak amplitude per unit of the preceding normalised speed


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
    s = np.minimum(speed_t / MX64_NO_LOAD_SPEED_RAD_S, 1.5)
    env = (s**_EGO_SPEED_EXPONENT).astype(np.float32)

    # Gear whine: harmonics k * f_motor via the Chebyshev recurrence sin(k x) = 2 cos x sin((k-1)x) - ...
    f_motor = MX64_GEAR_RATIO * speed_t / (2 * np.pi) * (1 + 0.01 * slow_lfo(n_samples, sample_rate, rng,
                                                                               rate_hz=8.0))
    cycles = np.cumsum(f_motor) / sample_rate + rng.uniform(0, 2 * np.pi) / (2 * np.pi)
    weight = band(200.0, 3000.0)
    f_full = MX64_GEAR_RATIO * MX64_NO_LOAD_SPEED_RAD_S / (2 * np.pi)
    harmonics = np.arange(1, 15)
    amp = harmonics**-0.5
    norm = np.sqrt(np.sum((amp * weight(harmonics * f_full)) ** 2) / 2)
    # Band weights change slowly: one per 64-sample block (1.3 ms at 48 kHz), applied block-wise.
    blocks = -(-n_samples // 64)
    weights = (amp * weight(f_motor[::64, None] * harmonics)).astype(np.float32)  # (blocks, 14)
    # float32 is ample for 14 steps of the recurrence (error ~ k^2 eps, -110 dB) and halves the memory traffic
    wrapped = np.zeros(blocks * 64, np.float32)
    wrapped[:n_samples] = wrapped_phase(cycles)
    two_cos, prev, cur = 2 * np.cos(wrapped), np.zeros_like(wrapped), np.sin(wrapped)
    tone = np.zeros((blocks, 64), np.float32)
    term = np.empty_like(tone)
    for w in weights.T:
        np.multiply(w[:, None], cur.reshape(blocks, 64), out=term)
        tone += term
        nxt = two_cos * cur
        nxt -= prev
        prev, cur = cur, nxt
    tone = tone.reshape(-1)[:n_samples]
    broadband = stationary_noise("ego_broadband", band(300.0, 8000.0, tilt=1.0), n_samples, sample_rate, rng)[:, 0]
    x = env * (0.5**0.5) * (tone / np.float32(norm) + broadband)

    hum = np.sin(wrapped_phase(np.arange(n_samples) * (100.0 / sample_rate)))
    hum += 0.5 * stationary_noise("ego_hum", band(50.0, 1000.0), n_samples, sample_rate, rng)[:, 0]
    x += (_EGO_HUM_RMS / 0.75**0.5) * hum

    below = s < _STOP_LOW
    window = max(int(_STOP_WINDOW_S * sample_rate), 1)
    for i in np.flatnonzero(below[1:] & ~below[:-1]) + 1:
        peak = s[max(i - window, 0) : i].max()
        if peak > _STOP_HIGH:
            stop = click(sample_rate, rng, freq_hz=rng.uniform(1500, 3500), tau_s=0.003)
            seg = stop[: n_samples - i]
            x[i : i + len(seg)] += _STOP_CLICK_PEAK * peak * seg

    delay = int(round(_EGO_ITD_S * sample_rate))
    out = np.empty((n_samples, 2), dtype=np.float32)
    out[:, 0] = level * x
    out[:, 1] = 0.0
    out[delay:, 1] = level * _EGO_RIGHT_GAIN * x[: n_samples - delay]
    return out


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
    hvac, fans = band(20.0, 3000.0, tilt=2.0), band(150.0, 6000.0, tilt=1.0)
    response = lambda f: np.sqrt(hvac(f) ** 2 + 0.25 * fans(f) ** 2)  # noqa: E731
    coherence = 0.3  # shared power between the ears
    steady = (coherence**0.5 * stationary_noise("office_steady", response, n_samples, sample_rate, rng)
              + (1 - coherence) ** 0.5 * stationary_noise("office_steady", response, n_samples, sample_rate, rng, 2))
    blade = rng.uniform(180.0, 300.0)
    blade_cycles = np.arange(n_samples) * (blade / sample_rate)
    for c, offset in enumerate(rng.uniform(0, 2 * np.pi, 2) / (2 * np.pi)):
        steady[:, c] += 0.15 * np.sin(wrapped_phase(blade_cycles + offset))
    steady *= level / np.sqrt(channel_energy(steady) / n_samples)

    events = np.zeros((n_samples, 2), np.float32)
    for _ in range(rng.poisson(0.25 * duration)):
        typing(events, sample_rate, rng, start_s=rng.uniform(-0.5, duration), keys=int(rng.integers(3, 12)),
                pan=rng.uniform(-1, 1), gain=level * rng.uniform(0.3, 1.0))
    for _ in range(rng.poisson(0.15 * duration)):
        step = thud(sample_rate, rng, freq_hz=rng.uniform(60, 140), tau_s=rng.uniform(0.02, 0.04))
        add_event(events, step, int(rng.uniform(0, duration) * sample_rate), rng.uniform(-1, 1),
                   level * rng.uniform(0.5, 1.5))
    for _ in range(rng.poisson(0.03 * duration)):
        door = thud(sample_rate, rng, freq_hz=rng.uniform(40, 80), tau_s=rng.uniform(0.08, 0.15))
        add_event(events, door, int(rng.uniform(0, duration) * sample_rate), rng.uniform(-1, 1),
                   level * rng.uniform(1.0, 3.0))
    steady += events
    return steady


# --------------------------------------------------------------------------- external-noise clips
