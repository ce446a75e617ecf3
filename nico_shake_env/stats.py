"""Every interval and test the project uses, on numpy and scipy alone: Wilson's interval of a proportion, Student's t
interval of a mean, the stratified group bootstrap and the paired and the seeds-and-grasps bootstraps built on it,
the interquartile mean, and the top-class calibration error.

**Why groups.** Records of one group share what made them (the episodes of one hand-over its clips, a recording's
clips its take), so more records of the same groups narrow a record-level interval without adding information:
the bootstraps here resample whole groups, within each stratum (e.g. each capsule), as rliable resamples runs
within tasks. Every policy plays the same episodes, so a comparison is paired: the difference of two policies'
returns (or successes) episode by episode. Over a sweep the runs of one benchmark share its grasps, so an interval
over runs alone knows nothing of the grasps' noise: :func:`seeds_and_grasps_bootstrap` resamples both.

**Why n - 1 of n.** A stratum holds few groups (the benchmark's capsules 2 or 4 hand-overs each), and drawing ``n``
of ``n`` groups gives a variance ``(n - 1) / n`` of the unbiased one: intervals 29 % too narrow with 2 hand-overs
a capsule. So each stratum draws ``n - 1`` groups and weighs them by ``n / (n - 1)``, the rescaling bootstrap of
Rao & Wu (1988, JASA 83:231) that R's ``survey`` package calls ``subbootstrap``: its variance of a stratified mean
of groups is the unbiased one (of a record-weighted mean, to first order). A stratum of one group tells nothing of
the spread: it is kept whole in every resample.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.stats import t as student_t
from scipy.stats import trim_mean

__all__ = ["expected_calibration_error", "group_bootstrap", "iqm", "paired_bootstrap", "percentile_interval",
           "seed_summary", "seeds_and_grasps_bootstrap", "t_interval", "wilson_interval"]


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion ``successes / n``; (nan, nan) for n = 0."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (centre - half, centre + half)


def t_interval(values: Sequence[float]) -> list[float | None]:
    """Student-t 95 % interval of the mean of ``values`` (n,), its non-finite ones left out; [None, None] for
    fewer than 2."""
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if len(v) < 2:
        return [None, None]
    half = float(student_t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))
    return [float(v.mean() - half), float(v.mean() + half)]


def percentile_interval(samples: np.ndarray) -> list[float]:
    """The 2.5 and 97.5 percentiles of resampled statistics ``samples`` (R,): a bootstrap's 95 % interval."""
    return [float(v) for v in np.percentile(samples, [2.5, 97.5])]


def group_bootstrap(values: np.ndarray, groups: Sequence, strata: Sequence, rng: np.random.Generator,
                    resamples: int = 10_000) -> np.ndarray:
    """Means of ``values`` over resamples of whole groups, drawn with replacement within each stratum.

    Parameters
    ----------
    values : (A, N) per arm (or policy, or difference), one score per record; (N,) is one arm.
    groups : (N,) each record's group (e.g. its hand-over), the unit resampled.
    strata : (N,) each record's stratum (e.g. its capsule): a stratum of ``n >= 2`` groups draws ``n - 1`` of
        them with replacement, each weighed ``n / (n - 1)`` (module doc); one of a single group keeps it.
    rng : draws the resamples.

    Returns
    -------
    (resamples, A): each arm's record-weighted mean in each resample, all arms on the same resampled groups.
    """
    values = np.atleast_2d(np.asarray(values, dtype=float))
    if not (values.shape[1] == len(groups) == len(strata)) or values.shape[1] == 0:
        raise ValueError(f"values, groups and strata must be non-empty and of one length, got {values.shape[1]}, "
                         f"{len(groups)}, {len(strata)}")
    keys = list(dict.fromkeys(groups))
    index = {g: i for i, g in enumerate(keys)}
    gi = np.array([index[g] for g in groups])
    sums = np.stack([np.bincount(gi, weights=v, minlength=len(keys)) for v in values])  # (A, G)
    counts = np.bincount(gi, minlength=len(keys)).astype(float)
    stratum_of = {}
    for g, s in zip(groups, strata, strict=True):
        if stratum_of.setdefault(g, s) != s:
            raise ValueError(f"group {g!r} lies in two strata ({stratum_of[g]!r} and {s!r})")
    total_sum = np.zeros((resamples, len(values)))
    total_count = np.zeros(resamples)
    for stratum in dict.fromkeys(stratum_of.values()):
        members = np.array([index[g] for g in keys if stratum_of[g] == stratum])
        n = len(members)
        k = max(n - 1, 1)  # a stratum of one group keeps it (drawing from one value takes nothing from rng)
        drawn = members[rng.integers(n, size=(resamples, k))]
        total_sum += n / k * sums[:, drawn].sum(axis=2).T
        total_count += n / k * counts[drawn].sum(axis=1)
    return total_sum / total_count[:, None]


def paired_bootstrap(diffs: Sequence[float], groups: Sequence, strata: Sequence, *, resamples: int = 10_000,
                     seed: int = 0) -> tuple[float, tuple[float, float]]:
    """Mean of the paired ``diffs`` and its bootstrap 95 % interval.

    Parameters
    ----------
    diffs : (n,) per-episode differences, policy minus baseline, on the same episodes.
    groups : (n,) the unit resampled, e.g. ``(capsule, hand-over)`` of each episode.
    strata : (n,) the stratum of each group, e.g. its capsule: every resample keeps each stratum's number
        of groups, drawing them with replacement from that stratum (:func:`group_bootstrap`).

    Returns
    -------
    (mean, (low, high)): the mean over all episodes and the 2.5 and 97.5 percentiles of the resampled means.
    """
    diffs = np.asarray(diffs, dtype=float)
    means = group_bootstrap(diffs, groups, strata, np.random.default_rng(seed), resamples)[:, 0]
    low, high = percentile_interval(means)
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
    return float(diffs.mean()), tuple(percentile_interval(means))


def iqm(values: Sequence[float]) -> float:
    """Interquartile mean of ``values`` (n,), as rliable computes it: ``scipy.stats.trim_mean(values, 0.25)``."""
    if len(values) == 0:
        raise ValueError("iqm of no values")
    return float(trim_mean(np.asarray(values, dtype=float), 0.25))


def seed_summary(values: Sequence[float], *, resamples: int = 10_000, seed: int = 0) -> dict:
    """Mean and IQM of per-run results ``values`` (n,), one per training seed x data seed, each with a bootstrap
    95 % interval over runs: ``{"n", "mean", "mean_ci95", "iqm", "iqm_ci95"}``."""
    x = np.asarray(values, dtype=float)
    rng = np.random.default_rng(seed)
    drawn = x[rng.integers(len(x), size=(resamples, len(x)))]
    return {"n": len(x), "mean": float(x.mean()), "mean_ci95": percentile_interval(drawn.mean(axis=1)),
            "iqm": iqm(x), "iqm_ci95": percentile_interval(trim_mean(drawn, 0.25, axis=1))}


def expected_calibration_error(probs: np.ndarray, labels: np.ndarray, n_bins: int = 15) -> float:
    """ECE of the top-class confidence, over ``n_bins`` equal bins of it: probs (N, C), labels (N,) -> [0, 1]
    (nan for N = 0)."""
    probs, labels = np.asarray(probs), np.asarray(labels)
    if len(labels) == 0:
        return float("nan")
    conf, pred = probs.max(1), probs.argmax(1)
    correct = (pred == labels).astype(float)
    bins = np.minimum((conf * n_bins).astype(int), n_bins - 1)
    ece = 0.0
    for b in range(n_bins):
        sel = bins == b
        if sel.any():
            ece += sel.mean() * abs(correct[sel].mean() - conf[sel].mean())
    return float(ece)
