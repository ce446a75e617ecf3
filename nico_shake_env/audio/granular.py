"""The granular layer: sand, sugar and herbs hold far too many grains to simulate one by one.

PhISEM-style (Cook 1997; STK ``Shakers``): grain collisions arrive at random, at a rate that follows the
simulated bulk motion: a steady flow term from the proxies' speed relative to the capsule, and a burst of
collisions each time a proxy clump hits something. Each collision is a tiny impulse ``m v``; the sum of
``N`` of them in a sample has variance ``N (m v)^2``, so Poisson counts per sample give the right texture
both for sparse herbs and for dense sand. The collisions ring through a broad grain band and, at the wall,
through the shell's modes.
"""

from __future__ import annotations

import numpy as np
from scipy import signal as sps

from ..capsules import ShellModel
from ..physics.impacts import Impacts
from ..physics.scene import Contents
from .modal import ring_shell

__all__ = ["render_granular"]

FLOW_RATE = 0.4  # collisions per grain per second per (m/s) of bulk speed (tuned)
BURST_SHARE = 0.05  # share of a clump's grains that collide when the clump hits something (tuned)
BURST_DECAY_S = 0.006
WALL_SHARE = 0.15  # share of grain collisions against the wall (tuned)
# Real grains collide many times per shake, our flow term counts each once: a gain makes up for it (tuned so
# that sand-2 sounds about 30 dB below coins-2 and just above the servo noise, as quiet as the paper says).
GRANULAR_GAIN = 400.0


def render_granular(
    impacts: Impacts,
    contents: Contents,
    bulk_speed: np.ndarray,
    dt: float,
    shell: ShellModel,
    rng: np.random.Generator,
    *,
    shell_t60_scale: float,
    n_samples: int,
    sample_rate: int,
) -> np.ndarray:
    """Granular sound (n_samples,) at the capsule in newtons; ``bulk_speed`` (steps,) m/s every ``dt`` s."""
    m = contents.material
    sr = sample_rate
    t = np.arange(n_samples) / sr
    speed = np.interp(t, np.arange(len(bulk_speed)) * dt, bulk_speed)
    n_grains = contents.grains_per_proxy * contents.n_proxies
    rate = FLOW_RATE * n_grains * speed  # collisions per second
    amplitude = speed.copy()
    span = int(8 * BURST_DECAY_S * sr)  # a burst has died away (-70 dB) after eight decay times
    env = np.exp(-np.arange(span) / (BURST_DECAY_S * sr))
    for t0, v in zip(impacts.time_s, impacts.speed, strict=True):
        i0 = int(t0 * sr)
        if i0 >= n_samples:
            continue
        seg = slice(i0, min(i0 + span, n_samples))
        burst = BURST_SHARE * contents.grains_per_proxy / BURST_DECAY_S * env[: seg.stop - i0]
        # The collisions' amplitude is the rms of the flow's and the burst's, weighted by their rates.
        amplitude[seg] = np.sqrt((rate[seg] * amplitude[seg] ** 2 + burst * v**2) / np.maximum(rate[seg] + burst, 1e-9))
        rate[seg] += burst
    counts = rng.poisson(np.maximum(rate, 0.0) / sr)
    excitation = np.sqrt(counts) * rng.standard_normal(n_samples) * m.grain_mass * amplitude * sr * GRANULAR_GAIN
    centre, q = m.grain_band
    b, a = sps.iirpeak(centre, q, fs=sr)
    out = sps.lfilter(b, a, excitation) * (1 - WALL_SHARE)
    return out + ring_shell(excitation * WALL_SHARE, shell, shell_t60_scale, sr)
