"""Impact events from MuJoCo's contact log.

MuJoCo's soft contact lasts milliseconds, 20-100x longer than a real grain's Hertz contact, and raw contact
onsets chatter. So an impact is a contact *onset* between a proxy grain and the shell or another proxy, and
only its impulse (the contact force summed over the first ``WINDOW_S``) is taken from MuJoCo. Contacts are
critically damped in the model (no rebound), so the impulse is the effective mass times the approach speed,
plus the weight carried meanwhile, which we subtract; an onset counts only after the pair has been apart for
``MIN_GAP_S`` and when its speed exceeds ``min_speed``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene import CONTACT_SOLREF
from .shaker import PhysicsLog

__all__ = ["MIN_SPEED", "Impacts", "extract_impacts"]

MIN_SPEED = 0.08  # m/s: slower onsets are a resting or rolling grain re-touching, not an audible impact
# longer than one critically damped contact's main pulse: 1.5 of its time constant, three physics steps (9 ms)
WINDOW_S = 1.5 * CONTACT_SOLREF[0]
MIN_GAP_S = 0.006  # a pair must have been apart this long for a new contact to be a new impact
GRAVITY = 9.81


@dataclass(frozen=True)
class Impacts:
    """Proxy impacts, each with ``time_s``, grain ``a``, partner ``b`` (-1 = shell), ``speed`` (m/s)."""

    time_s: np.ndarray
    a: np.ndarray
    b: np.ndarray
    speed: np.ndarray

    def __len__(self) -> int:
        return len(self.time_s)

    @property
    def on_shell(self) -> np.ndarray:
        return self.b < 0


def extract_impacts(
    log: PhysicsLog, proxy_mass: float, *, start_step: int = 0, min_speed: float = MIN_SPEED
) -> Impacts:
    """Impacts whose onset lies at or after ``start_step``; times are seconds from that step."""
    window = max(1, round(WINDOW_S / log.dt))
    key = (log.contact_a + 1) * 1024 + (log.contact_b + 1)
    order = np.lexsort((log.contact_step, key))
    key, step, force = key[order], log.contact_step[order], log.contact_force[order]
    # A pair's contact is new where the previous row is another pair or an earlier, non-adjacent step.
    new = np.ones(len(key), dtype=bool)
    gap = max(1, round(MIN_GAP_S / log.dt))
    new[1:] = (key[1:] != key[:-1]) | (step[1:] > step[:-1] + gap)
    run = np.cumsum(new) - 1
    onset = np.flatnonzero(new)
    within = step - step[onset][run] < window
    impulse = np.bincount(run[within], weights=force[within] * log.dt, minlength=len(onset))
    a = key[onset] // 1024 - 1
    b = key[onset] % 1024 - 1
    m_eff = np.where(b < 0, proxy_mass, proxy_mass / 2)
    speed = impulse / m_eff - GRAVITY * window * log.dt
    # A contact present at the log's first step was made before it: a continuing contact, not an onset.
    keep = (speed >= min_speed) & (step[onset] >= start_step) & (step[onset] > 0)
    t = (step[onset][keep] - start_step) * log.dt
    order = np.argsort(t, kind="stable")
    return Impacts(t[order], a[keep][order], b[keep][order], speed[keep][order])
