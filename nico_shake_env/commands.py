"""What the arm is told to do: one :class:`ShakeCommand` per env step, and the env's action grids."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "ANGLE_RANGE_DEG",
    "COUNT_RANGE",
    "DEFAULT_ANGLES_DEG",
    "DEFAULT_COUNTS",
    "DEFAULT_FREQUENCIES_HZ",
    "DUTY",
    "FREQUENCY_RANGE_HZ",
    "MX64_NO_LOAD_SPEED_RAD_S",
    "WRIST_SPEED_RAD_S",
    "ShakeCommand",
]

# The wrist tilt of the paper's two movements is 0 or 90 degrees; anything between is allowed.
ANGLE_RANGE_DEG = (0.0, 90.0)
# The elbow strokes 27 degrees (NICO demo: 89 -> 116) and, as in the demo at 0.3 of full speed and ~1 Hz,
# moves for half of each stroke's time: speed = 4 * 27 deg * f. At 0.5 Hz that is 0.9 rad/s (slower shakes
# barely jolt the contents); at 2 Hz 3.8 rad/s, 57 % of the MX-64's 6.6 rad/s (63 rpm) no-load speed, about
# what it holds under the forearm's load before its torque falls off.
FREQUENCY_RANGE_HZ = (0.5, 2.0)
COUNT_RANGE = (1, 8)

# How the arm moves, on the robot and in the simulator alike.
MX64_NO_LOAD_SPEED_RAD_S = 6.6  # Robotis MX-64 e-manual: 63 rpm (6.597 rad/s) no-load at 12 V, which it rounds to 6.6
DUTY = 0.5  # the elbow moves for half of each stroke's time, as in NICO's demo (0.3 of full speed at ~1 Hz)
WRIST_SPEED_RAD_S = 4.0  # the wrist's tilt between movements

DEFAULT_ANGLES_DEG = (0.0, 45.0, 90.0)
DEFAULT_FREQUENCIES_HZ = (0.75, 1.0, 1.5)
DEFAULT_COUNTS = (1, 2)


@dataclass(frozen=True)
class ShakeCommand:
    """Tilt the wrist by ``angle_deg``, then whip the elbow ``count`` times at ``frequency_hz``.

    One shake is one up-and-down cycle of the elbow and lasts ``1 / frequency_hz`` seconds.
    """

    angle_deg: float = 0.0
    frequency_hz: float = 1.0
    count: int = 1

    def __post_init__(self) -> None:
        _check_range("angle_deg", self.angle_deg, ANGLE_RANGE_DEG)
        _check_range("frequency_hz", self.frequency_hz, FREQUENCY_RANGE_HZ)
        if isinstance(self.count, bool) or int(self.count) != self.count:
            raise ValueError(f"ShakeCommand.count must be an integer in {COUNT_RANGE}, got {self.count!r}")
        _check_range("count", self.count, COUNT_RANGE)
        object.__setattr__(self, "angle_deg", float(self.angle_deg))
        object.__setattr__(self, "frequency_hz", float(self.frequency_hz))
        object.__setattr__(self, "count", int(self.count))

    @property
    def duration_s(self) -> float:
        """Seconds of shaking: ``count / frequency_hz``."""
        return self.count / self.frequency_hz

    @property
    def movement(self) -> str:
        """The movement, without the count, as results name it: ``"45deg-1.5Hz"``."""
        return f"{self.angle_deg:g}deg-{self.frequency_hz:g}Hz"


def _check_range(name: str, value: float, bounds: tuple[float, float]) -> None:
    lo, hi = bounds
    try:
        ok = math.isfinite(value) and lo <= value <= hi
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"ShakeCommand.{name} must be in [{lo}, {hi}], got {value!r}")
