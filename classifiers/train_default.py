"""Train the env's sensing core: ``python -m classifiers.train_default --data DIR [--out PT]``.

``DIR`` is a dataset folder recorded by the project, best the env's own shakes (whole shakes over the grid
of angles and frequencies)::

    .venv/bin/python -m nico_shake_env.record --out data/sensing-train --protocol grid --shakes 18 \
        --handovers 6 --seed 1 --workers 2
    .venv/bin/python -m classifiers.train_default --data data/sensing-train --out runs/sensing/default.pt

One hand-over per capsule (where a capsule has two or more) is held out for validation (early stopping) and
for the calibration report: accuracy, expected calibration error, weight MAE and NLL after 1, 2, 4 and 8
shakes, printed and stored in the checkpoint's ``metrics``. Writes ``--out`` (default
``runs/sensing/default.pt`` under the current directory, never into the package), with the dataset
manifest's sha256 and the simulator version it was recorded with (None for robot or imported audio) in its
fingerprint. Shipping it as the env's core is committing it as ``classifiers/checkpoints/default.pt``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from nico_shake_env.capsules import MATERIALS
from nico_shake_env.dataset import recorded_sim_version
from nico_shake_env.version import SIM_VERSION, check_same_simulator

from .data import load_clips
from .features import FeatureSettings
from .sensing import SensingCore
from .splits import split_by_handover
from .train_streaming import evaluate_streaming, train_streaming

__all__ = ["main"]


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(prog="python -m classifiers.train_default", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--out", type=Path, default=Path("runs/sensing/default.pt"), help="the checkpoint to write")
    ap.add_argument("--max-epochs", type=int, default=40)
    ap.add_argument("--max-shakes", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    data = load_clips(args.data, labels=MATERIALS)
    recorded = recorded_sim_version(data.info)
    try:
        check_same_simulator(recorded, SIM_VERSION, what="the live simulator's audio")
    except ValueError as e:
        raise SystemExit(f"{args.data}: {e}") from None
    settings = FeatureSettings(sample_rate=data.sample_rate)
    tr, va = split_by_handover([c.group for c in data.clips], data.capsules, np.random.default_rng(args.seed))
    if not len(va):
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
