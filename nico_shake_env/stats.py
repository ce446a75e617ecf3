"""Statistics of the benchmark: paired differences with a hand-over bootstrap, and aggregates over seeds.

Every policy plays the same episodes, so a comparison is paired: the difference of two policies' returns
(or successes) episode by episode. Episodes of one hand-over share its clips, so more episodes of the same
hand-overs narrow an episode-level interval without adding information; the bootstrap here resamples whole
hand-overs, within each capsule (stratified), as rliable resamples runs within tasks. Over a sweep, the runs of
one benchmark share its grasps, so an interval over runs alone knows nothing of the grasps' noise:
:func:`seeds_and_grasps_bootstrap` resamples both.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from nico_shake_env.bootstrap import group_bootstrap

__all__ = ["iqm", "paired_bootstrap", "seed_summary", "seeds_and_grasps_bootstrap"]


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
    means = group_bootstrap(diffs, groups, strata, np.random.default_rng(seed), resamples)[:, 0]
    low, high = _ci(means)
    return float(diffs.mean()), (low, high)


def seeds_and_grasps_bootstrap(diffs: np.ndarray, groups: Sequence, strata: Sequence, *, resamples: int = 10_000,
                               seed: int = 0) -> tuple[float, tuple[float, float]]:
    """Mean of paired differences over training seeds and episodes, and its bootstrap 95 % interval over both.

    Parameters
    ----------
    diffs : (S, n) per-episode differences, policy minus baseline, of S training seeds on the same n episodes (the
        episodes of every benchmark data seed, one after another).
    groups, strata : (n,) as :func:`paired_bootstrap`'s, e.g. ``(data seed, capsule, hand-over)`` and
        ``(data seed, capsule)``.

    Returns
    -------
    (mean, (low, high)): each resample draws S training seeds with replacement and the grasps as
    :func:`paired_bootstrap` does, so the interval holds for a new training seed on new grasps.
    """
    diffs = np.atleast_2d(np.asarray(diffs, dtype=float))
    rng = np.random.default_rng(seed)
    per_seed = group_bootstrap(diffs, groups, strata, rng, resamples)  # (resamples, S), on the same grasps
    drawn = rng.integers(len(diffs), size=(resamples, len(diffs)))
    means = np.take_along_axis(per_seed, drawn, axis=1).mean(axis=1)
    return float(diffs.mean()), tuple(_ci(means))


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
