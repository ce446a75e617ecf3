"""Sample-rate conversion, the one place every reader of foreign audio goes through."""

from __future__ import annotations

from math import gcd

import numpy as np

__all__ = ["resample"]


def resample(audio: np.ndarray, sample_rate: int, target_rate: int) -> np.ndarray:
    """Polyphase resampling of ``audio`` [shape=(n, channels)] to ``target_rate``: float32 (m, channels).

    The identity (no copy) when the rates are equal. Rates must be positive integers.
    """
    for name, rate in (("sample_rate", sample_rate), ("target_rate", target_rate)):
        if int(rate) != rate or rate <= 0:
            raise ValueError(f"{name} must be a positive integer, got {rate!r}")
    if sample_rate == target_rate:
        return audio
    from scipy.signal import resample_poly  # here, not at import: a replay process at 48 kHz needs none of it

    g = gcd(int(sample_rate), int(target_rate))
    return resample_poly(audio, int(target_rate) // g, int(sample_rate) // g, axis=0).astype(np.float32)
