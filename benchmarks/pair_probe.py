"""Can the clips tell two materials apart at each movement, and does the sensing core hear it?

A linear probe per movement of the grid (a shrunk linear discriminant on standardised features), fitted on one
dataset's clips of the two materials and scored on each other dataset's clips by balanced accuracy over the two:
once on the sensing core's shake embeddings (what its belief is built from; the shipped core's, or those of
``--sensing PT``), once on log-mel statistics of the clip (mean, standard deviation and 95th percentile of 40 mel
bands of the two ears' mix: what the audio holds). A movement where the log-mel probe is well above the core's is
one where the core loses a cue the world has; a movement that is best on every test dataset is one a policy could
choose by.

    python benchmarks/pair_probe.py --train data/agent-train-8h --test data/benchmark-4h-s13,data/benchmark-4h-s14 \
        [--pair sand,sugar] [--sensing PT]
"""

from __future__ import annotations

from pathlib import Path

import librosa
import numpy as np

from nico_shake_env import ShakeCommand
from nico_shake_env.cli import ArgumentParser
from nico_shake_env.dataset import open_dataset
from nico_shake_env.envs import embeddings

SHRINK = 0.1  # share of the mean variance added to the covariance's diagonal


def clips(root: Path, pair: tuple[str, str], sensing: Path | None = None) -> dict[str, np.ndarray]:
    """The dataset's clips of the two materials: "embedding" (n, E) of the core (``sensing``'s checkpoint or the
    shipped one), "logmel" (n, 120), "label" (n,) 0 or 1 (the pair's order) and "movement" (n, 2): angle and
    frequency."""
    dataset = open_dataset(root)
    with np.load(embeddings.fill(root, sensing=sensing)) as saved:  # computed where not cached yet
        by_id = dict(zip(saved["clip_ids"], saved["embeddings"], strict=True))
    out: dict[str, list] = {"embedding": [], "logmel": [], "label": [], "movement": []}
    for i, row in enumerate(dataset.rows):
        if row.material not in pair:
            continue
        audio = dataset.audio(i)
        mel = np.log(librosa.feature.melspectrogram(y=audio.reshape(len(audio), -1).mean(axis=1), sr=row.sample_rate,
                                                    n_fft=1024, hop_length=480, n_mels=40) + 1e-10)
        out["embedding"].append(by_id[row.clip_id])
        out["logmel"].append(np.concatenate([mel.mean(axis=1), mel.std(axis=1), np.percentile(mel, 95, axis=1)]))
        out["label"].append(pair.index(row.material))
        out["movement"].append((row.angle_deg, row.frequency_hz))
    if missing := [m for m in pair if m not in {pair[label] for label in out["label"]}]:
        raise SystemExit(f"{root} holds no clips of {missing}: the probe needs both materials of --pair")
    return {k: np.asarray(v) for k, v in out.items()}


def fit(x: np.ndarray, y: np.ndarray):
    """A shrunk linear discriminant of features (n, d) and labels (n,) in {0, 1}: a function of (m, d) -> (m,)."""
    mean, std = x.mean(axis=0), x.std(axis=0) + 1e-9
    z = (x - mean) / std
    mu = [z[y == c].mean(axis=0) for c in (0, 1)]
    cov = np.cov(np.concatenate([z[y == c] - mu[c] for c in (0, 1)]), rowvar=False)
    cov += SHRINK * np.trace(cov) / len(cov) * np.eye(len(cov))
    w = np.linalg.solve(cov, mu[1] - mu[0])
    b = -w @ (mu[0] + mu[1]) / 2
    return lambda x_new: (((x_new - mean) / std) @ w + b > 0).astype(int)


def balanced_accuracy(predicted: np.ndarray, y: np.ndarray) -> float:
    return float(np.mean([np.mean(predicted[y == c] == c) for c in (0, 1)]))


def probe(train: dict, tests: list[dict], feature: str) -> dict[str, list[float]]:
    """{movement name: [balanced accuracy on each test dataset]}, one probe per movement fitted on ``train``."""
    out = {}
    for move in sorted(set(map(tuple, train["movement"]))):
        at = (train["movement"] == move).all(axis=1)
        predict = fit(train[feature][at], train["label"][at])
        scores = []
        for t in tests:
            there = (t["movement"] == move).all(axis=1)
            scores.append(balanced_accuracy(predict(t[feature][there]), t["label"][there]))
        out[ShakeCommand(*move, 1).movement] = scores
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train", type=Path, required=True, help="the dataset the probes are fitted on")
    ap.add_argument("--test", required=True, help="comma-separated datasets the probes are scored on")
    ap.add_argument("--pair", default="sand,sugar", help="two materials (default %(default)s)")
    ap.add_argument("--sensing", type=Path, default=None, help="a core's checkpoint (default: the shipped core)")
    args = ap.parse_args(argv)
    pair = tuple(args.pair.split(","))
    if len(pair) != 2:
        ap.error(f"--pair names two materials, got {args.pair!r}")
    tests = [Path(p) for p in args.test.split(",")]
    train, scored = clips(args.train, pair, args.sensing), [clips(p, pair, args.sensing) for p in tests]
    for path, t in zip([args.train, *tests], [train, *scored], strict=True):
        for move in set(map(tuple, train["movement"])):
            if len(set(t["label"][(t["movement"] == move).all(axis=1)])) < 2:
                ap.error(f"{path} has no clips of both {pair} at {ShakeCommand(*move, 1).movement}")
    results = {}
    core = args.sensing or "the shipped core"
    for feature, what in (("embedding", f"{core}'s shake embeddings"), ("logmel", "log-mel statistics")):
        results[feature] = probe(train, scored, feature)
        print(f"\n{pair[0]} against {pair[1]}, one shake, on {what}: balanced accuracy per movement "
              f"(fitted on {args.train})\n")
        print("| movement | " + " | ".join(p.name for p in tests) + " | mean |")
        print("|---" * (len(tests) + 2) + "|")
        for move, accs in results[feature].items():
            print(f"| {move} | " + " | ".join(f"{a:.2f}" for a in accs) + f" | {np.mean(accs):.2f} |")
    return results


if __name__ == "__main__":
    main()
