"""Statistics of the benchmark: paired differences with a hand-over bootstrap, and aggregates over seeds.

Every policy plays the same episodes, so a comparison is paired: the difference of two policies' returns
(or successes) episode by episode. Episodes of one hand-over share its clips, so more episodes of the same
hand-overs narrow an episode-level interval without adding information; the bootstrap here resamples whole
hand-overs, within each capsule (stratified), as rliable resamples runs within tasks.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["iqm", "paired_bootstrap", "seed_summary"]


def paired_bootstrap(diffs: Sequence[float], groups: Sequence, strata: Sequence, *, resamples: int = 10_000,
                     seed: int = 0) -> tuple[float, tuple[float, float]]:
    """Mean of the paired ``diffs`` and its bootstrap 95 % interval.

    Parameters
    ----------
    diffs : (n,) per-episode differences, policy minus baseline, on the same episodes.
    groups : (n,) the unit resampled, e.g. ``(capsule, hand-over)`` of each episode.
    strata : (n,) the stratum of each group, e.g. its capsule: every resample keeps each stratum's number
        of groups, drawing them with replacement from that stratum.

    Returns
    -------
    (mean, (low, high)): the mean over all episodes and the 2.5 and 97.5 percentiles of the resampled means.
    """
    diffs = np.asarray(diffs, dtype=float)
    if not (len(diffs) == len(groups) == len(strata)) or len(diffs) == 0:
        raise ValueError(f"diffs, groups and strata must be non-empty and of one length, got {len(diffs)}, "
                         f"{len(groups)}, {len(strata)}")
    keys = list(dict.fromkeys(groups))
    index = {g: i for i, g in enumerate(keys)}
    gi = np.array([index[g] for g in groups])
    sums = np.bincount(gi, weights=diffs, minlength=len(keys))
    counts = np.bincount(gi, minlength=len(keys)).astype(float)
    stratum_of = {}
    for g, s in zip(groups, strata, strict=True):
        if stratum_of.setdefault(g, s) != s:
            raise ValueError(f"group {g!r} lies in two strata ({stratum_of[g]!r} and {s!r})")
    rng = np.random.default_rng(seed)
    total_sum = np.zeros(resamples)
    total_count = np.zeros(resamples)
    for stratum in dict.fromkeys(stratum_of.values()):
        members = np.array([index[g] for g in keys if stratum_of[g] == stratum])
        drawn = members[rng.integers(len(members), size=(resamples, len(members)))]
        total_sum += sums[drawn].sum(axis=1)
        total_count += counts[drawn].sum(axis=1)
    low, high = _ci(total_sum / total_count)
    return float(diffs.mean()), (low, high)


def iqm(values: Sequence[float]) -> float:
    """Interquartile mean, as rliable computes it: ``scipy.stats.trim_mean(values, 0.25)``."""
    from scipy.stats import trim_mean

    if len(values) == 0:
        raise ValueError("iqm of no values")
    return float(trim_mean(np.asarray(values, dtype=float), 0.25))


def seed_summary(values: Sequence[float], *, resamples: int = 10_000, seed: int = 0) -> dict:
    """Mean and IQM of per-run results (one value per training seed x data seed), each with a bootstrap 95 %
    interval over runs: ``{"n", "mean", "mean_ci95", "iqm", "iqm_ci95"}``."""
    x = np.asarray(values, dtype=float)
    rng = np.random.default_rng(seed)
    drawn = x[rng.integers(len(x), size=(resamples, len(x)))]
    from scipy.stats import trim_mean

    iqms = trim_mean(drawn, 0.25, axis=1)
    return {"n": len(x), "mean": float(x.mean()), "mean_ci95": _ci(drawn.mean(axis=1)),
            "iqm": iqm(x), "iqm_ci95": _ci(iqms)}


def _ci(samples: np.ndarray) -> list[float]:
    return [float(v) for v in np.percentile(samples, [2.5, 97.5])]
