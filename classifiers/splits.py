"""Holding out whole hand-overs: the one split of clips by capsule and hand-over that trainings share, and the
sensing core's split (:func:`core_split`): test takes out, then a validation set of whole recordings of every
label."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np

from nico_shake_env.cli import int_list

__all__ = ["CORE_SPLITS", "add_split_options", "core_split", "label_keys", "split_by_handover", "take_indices",
           "test_takes"]

CORE_SPLITS = ("handover", "take")  # train_default's and report's --split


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


def label_keys(capsules: Sequence[str], clips: Sequence) -> list[str]:
    """Each clip's capsule and labels, ``"<capsule>|<material>|<target>"``: a validation set that holds a recording
    of every key holds one of every label, even where one capsule id names a whole dataset of counts or weights."""
    return [f"{capsule}|{c.material}|{float(c.weight_g)!r}" for capsule, c in zip(capsules, clips, strict=True)]


def take_indices(takes: Sequence[int], chosen: Sequence[int], option: str = "--test-takes") -> np.ndarray:
    """The indices of the clips of takes ``chosen`` (an error names ``option`` and the data's takes if one is
    not there)."""
    names = sorted(set(int(t) for t in takes))
    if unknown := sorted(set(chosen) - set(names)):
        raise ValueError(f"{option}: test takes {unknown} are not in the data, whose takes are {names}")
    return np.flatnonzero(np.isin(np.asarray(takes), list(chosen)))


def core_split(groups: Sequence[str], capsules: Sequence[str], clips: Sequence, takes: Sequence[int],
               rng: np.random.Generator, test_takes: Sequence[int] | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(train, validation, test) clip indices for the streaming core: the clips of ``test_takes`` tested (none
    without them); of the rest, one whole recording (group) of every key of :func:`label_keys` that has two or more
    held out for early stopping (:func:`split_by_handover`), or of every capsule where no key has two.

    Parameters
    ----------
    groups, capsules, clips, takes : sequences, length N
        Each clip's recording, capsule id, :class:`~classifiers.clips.Clip` and take (the manifest's ``handover``).
    """
    test = take_indices(takes, test_takes) if test_takes else np.array([], dtype=int)
    rest = np.setdiff1d(np.arange(len(groups)), test)
    if not len(rest):
        raise ValueError(f"--test-takes {list(test_takes)} leave no take to train on")
    groups, capsules = np.asarray(groups)[rest], np.asarray(capsules)[rest]
    for keys in (np.asarray(label_keys(capsules, [clips[i] for i in rest])), capsules):
        kept, held = split_by_handover(groups, keys, rng)
        if len(held):
            return rest[kept], rest[held], test
    raise ValueError("no capsule has two or more recordings outside the test takes: none can be held out for early "
                     "stopping")


def add_split_options(parser, tested: str) -> None:
    """``--split`` and ``--test-takes``, as ``classifiers.paper`` takes them; ``tested`` says what the test takes
    are for in this command."""
    parser.add_argument("--split", choices=CORE_SPLITS, default="handover",
                        help="handover: every take is used; take: the takes of --test-takes are held out (default: "
                             "%(default)s)")
    parser.add_argument("--test-takes", default=None, metavar="LIST",
                        help=f"with --split take, the takes (the manifest's handover column) {tested}, e.g. "
                             "21,22,23,24,25 (default: none)")


def test_takes(args) -> list[int] | None:
    """The takes ``--test-takes`` names (None without it), refused without ``--split take`` and the reverse."""
    if args.test_takes is None:
        if args.split == "take":
            raise ValueError("--split take: give the takes to hold out with --test-takes, e.g. --test-takes 4,5")
        return None
    if args.split != "take":
        raise ValueError("--test-takes is for --split take")
    return int_list("--test-takes", args.test_takes, minimum=0)
