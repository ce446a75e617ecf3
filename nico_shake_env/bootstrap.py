"""The stratified group bootstrap that every interval of the project uses (the benchmark's paired differences,
the pretraining study's accuracies): records of one group share what made them, so whole groups are resampled,
within each stratum, as rliable resamples runs within tasks.

A stratum holds few groups (the benchmark's capsules 2 or 4 hand-overs each), and drawing ``n`` of ``n`` groups
gives a variance ``(n - 1) / n`` of the unbiased one: intervals 29 % too narrow with 2 hand-overs a capsule. So
each stratum draws ``n - 1`` groups and weighs them by ``n / (n - 1)``, the rescaling bootstrap of Rao & Wu
(1988, JASA 83:231) that R's ``survey`` package calls ``subbootstrap``: its variance of a stratified mean of
groups is the unbiased one (of a record-weighted mean, to first order). A stratum of one group tells nothing of
the spread: it is kept whole in every resample."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["group_bootstrap"]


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
