"""Friction sound: grains that cannot roll scrape the wall as they slide along it.

A round grain (a pebble, a bead) rolls along the shell's wall and is heard only when it strikes it. A shard, a
coin or a nut cannot roll: where it moves along the wall it slides, and its edge sticks and slips on the
polypropylene many times a millimetre, a scratch heard through the shell's ring. Its force is noise whose power
follows the friction power ``mu N v`` of the sliding contacts, which MuJoCo gives step by step: the normal force of
each proxy on the shell and its speed relative to the capsule. A proxy of ``k`` grains scrapes as ``k`` grains
sharing its load, whose noises add in power, so the proxy's friction power sets the level whatever ``k`` is.
"""

from __future__ import annotations

import numpy as np

from ..physics.scene import Contents
from ..physics.shaker import PhysicsLog

__all__ = ["SCRAPE_GAIN", "friction_power", "scrape_force"]

# Scratch force (N rms) per square root of friction power (W), tuned, as how loud an edge scratches polypropylene is
# not known. On a log-mel probe of glass against gravel (5 hand-overs of their own, no dataset reported on), 0.2 and
# 0.5 let the scratch tell them apart at every movement (0.91-1.00), 0 at none (0.67-0.83). At 0.1 it is 27 dB under
# the rms of glass-2's impact ring at 0 deg / 1 Hz: heard between impacts and over the servo in slow shakes (0.97-0.98
# at 0.75 Hz), covered in fast ones (0.84-0.88 at 1.5 Hz), where friction power grows 3-4x and the servo's 8x.
SCRAPE_GAIN = 0.1


def friction_power(log: PhysicsLog, friction: float, *, start_step: int = 0) -> np.ndarray:
    """Power (W) of the grains' friction on the shell at each step from ``start_step`` on, (steps - start_step,):
    ``friction`` x normal force x speed along the wall, summed over the proxies touching it."""
    on_shell = (log.contact_b < 0) & (log.contact_step >= start_step)
    slip = log.grain_speed[log.contact_step[on_shell], log.contact_a[on_shell]]
    return np.bincount(log.contact_step[on_shell] - start_step, weights=friction * log.contact_force[on_shell] * slip,
                       minlength=log.steps - start_step)


def scrape_force(log: PhysicsLog, contents: Contents, rng: np.random.Generator, *, start_step: int,
                 n_samples: int, sample_rate: int) -> np.ndarray:
    """Force (n_samples,) on the shell from grains sliding along it, from ``start_step`` of ``log`` on."""
    power = friction_power(log, contents.material.friction, start_step=start_step)
    t = np.arange(n_samples) / sample_rate
    level = np.sqrt(np.interp(t, np.arange(len(power)) * log.dt, power))
    return SCRAPE_GAIN * level * rng.standard_normal(n_samples)
