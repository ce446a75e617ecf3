"""Servo references for a :class:`ShakeCommand`: what the Dynamixel position controllers are asked to track.

A Dynamixel MX-64 in joint mode runs to its goal at the set moving speed and stops hard; we model that as a
speed-limited ramp with a high acceleration limit, so each turn of the elbow is the sharp deceleration that
makes the contents rattle. Servo timing is not perfect: every stroke draws a small jitter in speed, stroke
length and start time from the Generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..commands import DUTY, MX64_NO_LOAD_SPEED_RAD_S, WRIST_SPEED_RAD_S, ShakeCommand

__all__ = [
    "ELBOW_HIGH_DEG",
    "ELBOW_LOW_DEG",
    "ServoPlan",
    "plan_shakes",
]

ELBOW_LOW_DEG = 89.0  # NICO demo: the elbow strokes between about 89 and 116 degrees
ELBOW_HIGH_DEG = 116.0
ACCEL_RAD_S2 = 300.0  # the servo's hard stop at the goal (tuned: 6 ms from 1 Hz's 1.9 rad/s, 5 g at the capsule)
JITTER_SPEED = 0.06  # relative, per stroke
JITTER_STROKE_DEG = 1.5
JITTER_START_S = 0.012  # servo bus and controller latency, per stroke
# A position servo does not move for an error inside its compliance margin: the MX-64 holds its goal to within a
# few of its 0.088-degree steps, and the simulated wrist settles to within 0.01 degree of its reference. A tilt
# smaller than this is no tilt (against a threshold of 1e-6 rad, that settling error would pre-roll every command).
WRIST_DEADBAND_RAD = np.radians(0.5)


@dataclass(frozen=True)
class ServoPlan:
    """Joint references at every physics step, in radians.

    ``elbow`` and ``wrist`` have shape (steps,); ``preroll`` steps tilt the wrist before the first shake and
    are not part of the audio; ``shake_starts`` (count + 1,) are the step indices where each shake begins,
    the last one being the end.
    """

    elbow: np.ndarray
    wrist: np.ndarray
    preroll: int
    shake_starts: np.ndarray


def _ramp(q0: float, q1: float, speed: float, n: int, dt: float) -> np.ndarray:
    """A speed- and acceleration-limited move from q0 to q1 over ``n`` steps (holding at q1 once there)."""
    t = np.arange(1, n + 1) * dt
    dist = abs(q1 - q0)
    t_acc = speed / ACCEL_RAD_S2
    d_acc = 0.5 * ACCEL_RAD_S2 * t_acc**2
    if 2 * d_acc > dist:  # never reaches full speed: a triangular profile
        t_acc = np.sqrt(dist / ACCEL_RAD_S2)
        speed = ACCEL_RAD_S2 * t_acc
        d_acc = dist / 2
    t_total = 2 * t_acc + (dist - 2 * d_acc) / speed
    s = np.where(
        t < t_acc,
        0.5 * ACCEL_RAD_S2 * t**2,
        np.where(
            t < t_total - t_acc,
            d_acc + speed * (t - t_acc),
            dist - 0.5 * ACCEL_RAD_S2 * np.clip(t_total - t, 0, None) ** 2,
        ),
    )
    return q0 + np.sign(q1 - q0) * np.minimum(s, dist)


def plan_shakes(
    command: ShakeCommand, *, wrist_now_rad: float, dt: float, rng: np.random.Generator
) -> ServoPlan:
    """References for ``command`` starting from the ear pose (elbow low) with the wrist at ``wrist_now_rad``."""
    wrist_goal = np.radians(command.angle_deg)
    tilt = abs(wrist_goal - wrist_now_rad)
    preroll = int(np.ceil((tilt / WRIST_SPEED_RAD_S + 0.15) / dt)) if tilt > WRIST_DEADBAND_RAD else 0
    low = np.radians(ELBOW_LOW_DEG)
    elbow = [np.full(preroll, low)]
    wrist = [_ramp(wrist_now_rad, wrist_goal, WRIST_SPEED_RAD_S, preroll, dt)] if preroll else []
    stroke_steps = int(round(0.5 / command.frequency_hz / dt))
    starts = [preroll]
    stroke = np.radians(ELBOW_HIGH_DEG - ELBOW_LOW_DEG)
    speed = 2 * stroke * command.frequency_hz / DUTY
    for _ in range(command.count):
        high = low + stroke + np.radians(rng.normal(0.0, JITTER_STROKE_DEG))
        for q0, q1 in ((low, high), (high, low)):
            delay = int(np.clip(rng.normal(0.0, JITTER_START_S), 0.0, 0.3 * stroke_steps * dt) / dt)
            v = min(speed * (1 + rng.normal(0.0, JITTER_SPEED)), MX64_NO_LOAD_SPEED_RAD_S)
            elbow.append(np.concatenate([np.full(delay, q0), _ramp(q0, q1, v, stroke_steps - delay, dt)]))
        starts.append(starts[-1] + 2 * stroke_steps)
    elbow = np.concatenate(elbow)
    wrist = np.concatenate(wrist + [np.full(len(elbow) - preroll, wrist_goal)])
    return ServoPlan(elbow, wrist, preroll, np.asarray(starts))
