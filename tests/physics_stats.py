"""The margin of a physical-sense test: its effect, the bound the physics justifies, a standard error and z.

MuJoCo's contacts are chaotic, so every machine draws its own shakes. A test asserts only ``effect > bound``; the
effect is pooled over enough independent units (hand-overs across seeds and capsules) that on the machine it was
sized on it clears the bound by at least 3 standard errors, so that it holds on others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Effect", "assert_exceeds", "paired"]


@dataclass(frozen=True)
class Effect:
    effect: float
    bound: float
    se: float

    @property
    def z(self) -> float:
        return (self.effect - self.bound) / self.se

    def __str__(self) -> str:
        return f"effect={self.effect:.4g} bound={self.bound:.4g} se={self.se:.3g} z={self.z:.1f}"


def paired(a, b, bound: float = 0.0) -> Effect:
    """``mean(a - b)`` over units drawn in pairs (``a[i]`` and ``b[i]`` from the same seed), its standard error
    from the spread of the differences."""
    d = np.asarray(a, float) - np.asarray(b, float)
    return Effect(float(d.mean()), bound, float(d.std(ddof=1) / np.sqrt(len(d))))


def assert_exceeds(effect: Effect, label: str = "") -> None:
    """Print ``effect`` (``pytest -s`` shows it) and assert that it exceeds its bound."""
    line = f"{label} {effect}".strip()
    print(line)
    assert effect.effect > effect.bound, line
