"""Holding out whole hand-overs: the one split of clips by capsule and hand-over that trainings share."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np

__all__ = ["split_by_handover"]


def split_by_handover(groups: Sequence[str], capsules: Sequence[str], rng: np.random.Generator,
                      max_clips: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(kept, held) clip indices: whole hand-overs held out, never a capsule's last one.

    Groups are taken in random order, first at most one per capsule, then (only with ``max_clips``) more of
    the capsules that still have two or more, until ``max_clips`` clips are held. Every capsule held out
    keeps a hand-over in ``kept``, so splitting ``kept`` again (test, then validation) leaves every held-out
    capsule trained on.

    Parameters
    ----------
    groups, capsules : sequences of str, length N
        Each clip's hand-over group and capsule id.
    max_clips : int, optional
        Stop once this many clips are held; None: one hand-over of each capsule that has two or more.

    Returns
    -------
    kept, held : np.ndarray [shape=(n,), dtype=int]
        Together a partition of ``range(N)``.
    """
    groups = np.asarray(groups, dtype=str)
    names, first = np.unique(groups, return_index=True)
    capsule_of = dict(zip(names, np.asarray(capsules, dtype=str)[first], strict=True))
    size = Counter(groups.tolist())
    left = Counter(capsule_of.values())
    order = [names[i] for i in rng.permutation(len(names))]
    held, taken, count = [], set(), 0
    for one_per_capsule in (True,) if max_clips is None else (True, False):
        for g in order:
            capsule = capsule_of[g]
            if max_clips is not None and count >= max_clips:
                break
            if g in held or left[capsule] < 2 or (one_per_capsule and capsule in taken):
                continue
            held.append(g)
            taken.add(capsule)
            left[capsule] -= 1
            count += size[g]
    is_held = np.isin(groups, held)
    return np.flatnonzero(~is_held), np.flatnonzero(is_held)
