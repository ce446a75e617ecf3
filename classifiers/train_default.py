"""Train the shipped sensing core: ``python -m classifiers.train_default --data DIR``.

``DIR`` is a dataset folder recorded by the project, best the env's own shakes (whole shakes over the grid
of angles and frequencies)::

    .venv/bin/python -m nico_shake_env.record --out data/sensing-train --protocol grid --shakes 18 \
        --handovers 6 --seed 1 --workers 2
    .venv/bin/python -m classifiers.train_default --data data/sensing-train

One hand-over per capsule (where a capsule has two or more) is held out for validation (early stopping) and
for the calibration report: accuracy, expected calibration error, weight MAE and NLL after 1, 2, 4 and 8
shakes, printed and stored in the checkpoint's ``metrics``. Writes ``classifiers/checkpoints/default.pt``
(or ``--out``), with the dataset manifest's sha256 and the simulator version it was recorded with (None for
robot or imported audio) in its fingerprint.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from nico_shake_env.capsules import MATERIALS
from nico_shake_env.dataset import recorded_sim_version

from .checkpoint import sim_version
from .data import load_clips
from .features import FeatureSettings
from .sensing import DEFAULT_CHECKPOINT, SensingCore
from .train import evaluate_streaming, train_streaming

__all__ = ["main", "split_by_handover"]


def split_by_handover(groups: list[str], capsules: list[str], seed: int = 0) -> tuple[list[int], list[int]]:
    """(train, held-out) clip indices: one random hand-over group of each capsule that has two or more."""
    rng = np.random.default_rng(seed)
    by_capsule: dict[str, list[str]] = {}
    for g, c in zip(groups, capsules, strict=True):
        if g not in by_capsule.setdefault(c, []):
            by_capsule[c].append(g)
    held = {gs[int(rng.integers(len(gs)))] for gs in by_capsule.values() if len(gs) > 1}
    train = [i for i, g in enumerate(groups) if g not in held]
    val = [i for i, g in enumerate(groups) if g in held]
    return train, val


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(prog="python -m classifiers.train_default", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--out", type=Path, default=DEFAULT_CHECKPOINT)
    ap.add_argument("--max-epochs", type=int, default=40)
    ap.add_argument("--max-shakes", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    data = load_clips(args.data, labels=MATERIALS)
    recorded = recorded_sim_version(data.info)
    if recorded is not None and recorded != sim_version():
        raise SystemExit(f"{args.data} was recorded with simulator version {recorded}, this simulator is "
                         f"{sim_version()}: re-record it (python -m nico_shake_env.record ...)")
    settings = FeatureSettings(sample_rate=data.sample_rate)
    tr, va = split_by_handover([c.group for c in data.clips], data.capsules, args.seed)
    if not va:
        raise SystemExit(f"{args.data}: needs two or more hand-overs of a capsule to hold one out")
    train = [data.clips[i] for i in tr]
    val = [data.clips[i] for i in va]
    print(f"{len(train)} training clips, {len(val)} held-out clips ({len({c.group for c in val})} hand-overs)")
    result = train_streaming(train, val, settings, max_shakes=args.max_shakes, max_epochs=args.max_epochs,
                             seed=args.seed, log=print)
    calibration = evaluate_streaming(result.model, val, settings, ks=(1, 2, 4, 8))
    metrics = {"calibration": calibration, "history": result.history, "train_seconds": result.seconds,
               "train_clips": len(train), "heldout_clips": len(val)}
    print(json.dumps(calibration, indent=2))
    trained_on = {"data_sha256": data.manifest_sha256, "sim_version": recorded}
    core = SensingCore(result.model, settings, fingerprint=trained_on)
    path = core.save(args.out, metrics=metrics)
    print(f"trained in {result.seconds:.0f} s; wrote {path}")
    return metrics


if __name__ == "__main__":
    main()
