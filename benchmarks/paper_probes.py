"""Linear probes of a paper-protocol recording: how well the paper's features tell two materials apart and the weight.

The paper's networks take minutes a split and move by a few points from one training to the next; these probes take
seconds and repeat to the digit, so they show what a change to the simulator did to the audio. On the paper's
features (peak-normalised clips, MFCC of the two ears' mix, 30 ms window, 15 ms hop; 21 coefficients for the
material, 27 for the weight), each clip summarised by its frames' mean, standard deviation and 95th percentile, with
random ``--folds``-fold cross-validation over the clips (the paper's random splits):
- ``--pair``: a shrunk linear discriminant (``pair_probe.fit``), balanced accuracy over all clips and per movement;
- the weight: ridge regression on the standardised summaries and their squares, its mean absolute error against
  guessing the training folds' mean, over all clips and per material.

    python benchmarks/paper_probes.py data/paper [more datasets] [--pair glass,gravel] [--folds 10]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pair_probe import balanced_accuracy, fit

from classifiers.data import LoadedData, load_clips
from classifiers.features import FeatureSettings, mfcc
from nico_shake_env.cli import ArgumentParser

RIDGE = 30.0  # the ridge penalty on standardised features


def summaries(data: LoadedData, where: np.ndarray, n_mfcc: int) -> np.ndarray:
    """(n, 3 n_mfcc): for each clip where ``where`` (bool mask over ``data.clips``) holds, the mean, standard
    deviation and 95th percentile of its MFCC frames."""
    settings = FeatureSettings(data.sample_rate, n_mfcc=n_mfcc)
    frames = [mfcc(data.clips[i].audio, settings) for i in np.flatnonzero(where)]
    return np.array([np.concatenate([f.mean(axis=0), f.std(axis=0), np.percentile(f, 95, axis=0)]) for f in frames])


def folds(n: int, k: int, seed: int = 0) -> list[np.ndarray]:
    return np.array_split(np.random.default_rng(seed).permutation(n), k)


def pair_accuracy(x: np.ndarray, y: np.ndarray, k: int) -> float:
    """Balanced accuracy of the discriminant over ``k`` folds, its predictions pooled."""
    predicted = np.zeros(len(y), dtype=int)
    for test in folds(len(y), k):
        train = np.setdiff1d(np.arange(len(y)), test)
        predicted[test] = fit(x[train], y[train])(x[test])
    return balanced_accuracy(predicted, y)


def weight_errors(x: np.ndarray, y: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Absolute errors (n,) of the ridge regression and of guessing the training folds' mean."""
    error, baseline = np.zeros(len(y)), np.zeros(len(y))
    for test in folds(len(y), k):
        train = np.setdiff1d(np.arange(len(y)), test)
        z = (x - x[train].mean(axis=0)) / (x[train].std(axis=0) + 1e-9)
        z = np.hstack([z, z**2])
        mean = y[train].mean()
        w = np.linalg.solve(z[train].T @ z[train] + RIDGE * np.eye(z.shape[1]), z[train].T @ (y[train] - mean))
        error[test] = np.abs(z[test] @ w + mean - y[test])
        baseline[test] = np.abs(mean - y[test])
    return error, baseline


def main(argv: list[str] | None = None) -> None:
    ap = ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", nargs="+", type=Path, help="paper-protocol datasets")
    ap.add_argument("--pair", default="glass,gravel", help="two materials (default %(default)s)")
    ap.add_argument("--folds", type=int, default=10)
    args = ap.parse_args(argv)
    pair = tuple(args.pair.split(","))
    if len(pair) != 2:
        ap.error(f"--pair names two materials, got {args.pair!r}")
    for path in args.data:
        data = load_clips(path)
        material = np.array([data.labels[c.material] for c in data.clips])
        if missing := [m for m in pair if m not in material]:
            raise SystemExit(f"{path} holds no clips of {missing}: the probe needs both materials of --pair")
        movement = np.array([c.movement for c in data.clips])
        at = np.isin(material, pair)
        x = summaries(data, at, n_mfcc=21)
        y = (material[at] == pair[1]).astype(int)
        moves = {m: movement[at] == m for m in sorted(set(movement[at]))}
        per_move = ", ".join(f"{m} {pair_accuracy(x[sel], y[sel], args.folds):.3f}" for m, sel in moves.items())
        print(f"{path}: {pair[0]} against {pair[1]}, balanced accuracy {pair_accuracy(x, y, args.folds):.3f} "
              f"({per_move})")
        weight = np.array([c.weight_g for c in data.clips])
        known = np.isfinite(weight)
        if known.any():
            error, baseline = weight_errors(summaries(data, known, n_mfcc=27), weight[known], args.folds)
            per_material = ", ".join(f"{m} {error[material[known] == m].mean():.2f}"
                                     for m in sorted(set(material[known])))
            print(f"{path}: weight MAE {error.mean():.2f} g against {baseline.mean():.2f} for the mean, "
                  f"{error.mean() / baseline.mean():.3f}x ({per_material})")


if __name__ == "__main__":
    main()
