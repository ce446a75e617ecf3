"""What a core trained on the simulator is worth to a classifier of real audio, from the command line::

    python -m classifiers.pretraining_study --data DIR --init PT [--seeds 3] [--out DIR]

``DIR`` is an imported dataset whose takes (the manifest's ``handover``) are recorded apart. Leave one take
out: each take is the test take once, and streaming cores are trained on every choice of 1, 2, ... of the
remaining takes, from scratch and from ``--init`` (its encoder and integrator kept, fresh heads for the
dataset's labels; both arms use its feature settings), for each seed. Early stopping watches clips of the
training takes: one clip of each training recording that has two or more, drawn by the seed.

The figure is the accuracy on single test clips (one shake). Its 95% interval is a bootstrap over the
test recordings (the groups), resampled within each material; the difference sim-pretrained minus scratch
is paired on the same resampled recordings. Writes ``pretraining.json`` and ``pretraining.md`` to ``--out``.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from nico_shake_env.cli import ArgumentParser, refuses_bad_input
from nico_shake_env.stats import group_bootstrap, percentile_interval

from .clips import featurize
from .data import LoadedData, load_clips
from .sensing import SensingCore
from .train_streaming import clip_probabilities, train_streaming

__all__ = ["ARMS", "main", "validation_clips"]

ARMS = ("scratch", "sim-pretrained")


def validation_clips(groups: np.ndarray, train: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One random clip of each training group that has two or more: the early-stopping clips (indices)."""
    held = [rng.choice(members) for g in np.unique(groups[train]) if len(members := train[groups[train] == g]) > 1]
    return np.sort(np.asarray(held, dtype=int))


def _runs(data: LoadedData, seeds: int):
    """(test take, training takes, seed) of the study, in order."""
    takes = sorted(set(data.takes))
    for test in takes:
        rest = [t for t in takes if t != test]
        for r in range(1, len(rest) + 1):
            for chosen in itertools.combinations(rest, r):
                for seed in range(seeds):
                    yield test, chosen, seed


@refuses_bad_input
def main(argv: list[str] | None = None) -> dict:
    ap = ArgumentParser(prog="python -m classifiers.pretraining_study", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="an imported dataset with two or more takes")
    ap.add_argument("--init", type=Path, required=True, help="the simulator-trained streaming checkpoint")
    ap.add_argument("--seeds", type=int, default=3, help="training seeds per choice of takes (default %(default)s)")
    ap.add_argument("--max-epochs", type=int, default=40,
                    help="at most this many epochs a core; early stopping ends sooner (default %(default)s)")
    ap.add_argument("--out", type=Path, default=Path("runs/pretraining"),
                    help="the folder for pretraining.json and .md (default %(default)s)")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default %(default)s)")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    data = load_clips(args.data)
    if len(set(data.takes)) < 2:
        raise ValueError(f"{args.data}: needs two or more takes (the manifest's handover column)")
    sim = SensingCore.load(args.init)
    settings = sim.features
    if data.sample_rate != settings.sample_rate:
        raise ValueError(f"{args.data} is at {data.sample_rate} Hz, {args.init} hears {settings.sample_rate} Hz")
    feats = featurize(data.clips, settings)
    takes, groups = np.asarray(data.takes), np.array([c.group for c in data.clips])
    material = np.array([c.material for c in data.clips])
    runs = list(_runs(data, args.seeds))
    records: list[dict] = []
    for test, chosen, seed in tqdm(runs, desc="trainings", unit="pair"):
        on_train = np.flatnonzero(np.isin(takes, chosen))
        val = validation_clips(groups, on_train, np.random.default_rng(seed))
        train = np.setdiff1d(on_train, val)
        test_idx = np.flatnonzero(takes == test)
        for arm in ARMS:
            result = train_streaming([data.clips[i] for i in train], [data.clips[i] for i in val], settings,
                                     n_classes=len(data.labels), init=sim.model if arm != "scratch" else None,
                                     max_epochs=args.max_epochs, seed=seed)
            probs = clip_probabilities(result.model, [feats[i] for i in test_idx])
            records += [{"arm": arm, "test_take": test, "train_takes": list(chosen), "seed": seed,
                         "clip": int(i), "correct": bool(p.argmax() == material[i]),
                         "epochs": len(result.history)} for i, p in zip(test_idx, probs, strict=True)]
    table = _table(records, groups, material, np.random.default_rng(0))
    out = {"data": str(args.data), "manifest_sha256": data.manifest_sha256, "init": str(args.init),
           "init_fingerprint": sim.fingerprint, "labels": list(data.labels), "seeds": args.seeds,
           "clips": len(data.clips), "takes": sorted(set(data.takes)), "table": table, "records": records}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "pretraining.json").write_text(json.dumps(out, indent=2) + "\n")
    md = _markdown(table, sim.fingerprint)
    (args.out / "pretraining.md").write_text(md + "\n")
    print(md)
    return out


def _table(records: list[dict], groups: np.ndarray, material: np.ndarray, rng: np.random.Generator) -> list[dict]:
    """Per number of training takes: each arm's accuracy and the paired difference, with 95% intervals."""
    rows = []
    for r in sorted({len(x["train_takes"]) for x in records}):
        chosen = [x for x in records if len(x["train_takes"]) == r]
        keys = sorted({(x["test_take"], tuple(x["train_takes"]), x["seed"], x["clip"]) for x in chosen})
        where = {k: j for j, k in enumerate(keys)}
        correct = np.zeros((len(ARMS), len(keys)))
        for x in chosen:
            correct[ARMS.index(x["arm"]), where[(x["test_take"], tuple(x["train_takes"]), x["seed"], x["clip"])]] = \
                x["correct"]
        clip = np.array([k[3] for k in keys])
        boot = group_bootstrap(correct, groups[clip], material[clip], rng, resamples=2000)
        diff = boot[:, 1] - boot[:, 0]
        row = {"train_takes": r, "trainings_per_arm": len({k[:3] for k in keys}), "test_clips": len(keys)}
        for a, arm in enumerate(ARMS):
            row[arm] = {"accuracy": float(correct[a].mean()), "ci95": percentile_interval(boot[:, a])}
        row["difference"] = {"mean": float(correct[1].mean() - correct[0].mean()),
                             "ci95": percentile_interval(diff)}
        rows.append(row)
    return rows


def _markdown(table: list[dict], init_fingerprint: dict) -> str:
    sim = init_fingerprint.get("sim_version")
    lines = [f"Accuracy on single clips of the held-out take (95% bootstrap over test recordings); sim-pretrained: "
             f"the core trained on simulator version {sim} audio (fingerprint {init_fingerprint.get('id')}).", "",
             "| training takes | trainings per arm | scratch | sim-pretrained | pretrained - scratch |",
             "|---|---|---|---|---|"]
    fmt = lambda d, key: f"{d[key]:.3f} [{d['ci95'][0]:.3f}, {d['ci95'][1]:.3f}]"  # noqa: E731
    for row in table:
        lines.append(f"| {row['train_takes']} | {row['trainings_per_arm']} | {fmt(row['scratch'], 'accuracy')} | "
                     f"{fmt(row['sim-pretrained'], 'accuracy')} | {fmt(row['difference'], 'mean'):s} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
