"""Train a streaming sensing core: ``python -m classifiers.train_default --data DIR [--out PT] [--init PT]``.

``DIR`` is a dataset folder. For the env's core, best the env's own shakes (whole shakes over the grid of
angles and frequencies, 72 per hand-over: 8 of each movement)::

    .venv/bin/python -m nico_shake_env.record --out data/sensing-train --protocol grid --shakes 72 \
        --handovers 8 --seed 1 --workers 2
    .venv/bin/python -m classifiers.train_default --data data/sensing-train --out runs/sensing/default.pt \
        --threads 2 --max-epochs 3

Any other dataset (an imported one) trains a core on its own label set, which the checkpoint records; the
env needs the ten materials. ``--init PT`` starts from a core trained on the simulator: its encoder and
integrator kept, fresh heads for the dataset's labels, its feature settings used.

Training sequences are shakes of one hand-over: a share ``--run-share`` of them runs of one movement, the
rest movements mixed. One hand-over per capsule (where a capsule has two or more; a take of an imported
material) is held out for validation (early stopping) and for the report: accuracy, expected calibration
error, target MAE and NLL after 1, 2, 4 and 8 shakes, and accuracy per movement and shake count, printed and
stored in the checkpoint's ``metrics``. Writes ``--out`` (default ``runs/sensing/default.pt`` under the
current directory, never into the package), with the dataset manifest's sha256 and the simulator version it
was recorded with (None for robot or imported audio) in its fingerprint. Shipping it as the env's core is
committing it as ``classifiers/checkpoints/default.pt``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from nico_shake_env.cli import ArgumentParser, at_least, refuses_bad_input
from nico_shake_env.dataset import recorded_sim_version
from nico_shake_env.version import SIM_VERSION, check_same_simulator

from .clips import featurize
from .data import load_clips
from .features import FeatureSettings
from .report import accumulation, movement_table
from .sensing import SensingCore
from .splits import split_by_handover
from .train_streaming import RUN_SHARE, accuracy_by_movement, evaluate_streaming, train_streaming

__all__ = ["main"]


@refuses_bad_input
def main(argv: list[str] | None = None) -> dict:
    ap = ArgumentParser(prog="python -m classifiers.train_default", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--out", type=Path, default=Path("runs/sensing/default.pt"), help="the checkpoint to write")
    ap.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    ap.add_argument("--max-epochs", type=int, default=40)
    ap.add_argument("--max-shakes", type=int, default=8)
    ap.add_argument("--run-share", type=float, default=RUN_SHARE,
                    help="share of training sequences that are runs of one movement (default %(default)s)")
    ap.add_argument("--init", type=Path, default=None,
                    help="a streaming checkpoint (e.g. classifiers/checkpoints/default.pt) to start from")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    for option in ("max_epochs", "max_shakes", "threads"):
        at_least(f"--{option.replace('_', '-')}", getattr(args, option))
    if args.out.is_dir():
        raise ValueError(f"--out {args.out}: is a folder; give the checkpoint file to write (e.g. "
                         f"{args.out / 'default.pt'})")
    if args.out.exists() and not args.overwrite:
        raise ValueError(f"--out {args.out}: exists; give --overwrite to replace it, or another --out")
    torch.set_num_threads(args.threads)
    data = load_clips(args.data)
    recorded = recorded_sim_version(data.info)
    try:
        check_same_simulator(recorded, SIM_VERSION, what="the live simulator's audio")
    except ValueError as e:
        raise ValueError(f"{args.data}: {e}") from None
    init = SensingCore.load(args.init) if args.init else None
    settings = init.features if init else FeatureSettings(sample_rate=data.sample_rate)
    if data.sample_rate != settings.sample_rate:
        raise ValueError(f"{args.data} is at {data.sample_rate} Hz, {args.init} hears {settings.sample_rate} Hz")
    tr, va = split_by_handover([c.group for c in data.clips], data.capsules, np.random.default_rng(args.seed))
    if not len(va):
        raise ValueError(f"{args.data}: needs two or more hand-overs of a capsule to hold one out")
    train = [data.clips[i] for i in tr]
    val = [data.clips[i] for i in va]
    print(f"{len(train)} training clips, {len(val)} held-out clips ({len({c.group for c in val})} hand-overs)")
    result = train_streaming(train, val, settings, max_shakes=args.max_shakes, run_share=args.run_share,
                             n_classes=len(data.labels), init=init.model if init else None,
                             max_epochs=args.max_epochs, seed=args.seed, log=print)
    feats_val = featurize(val, settings)  # both reports hear the same held-out clips
    calibration = evaluate_streaming(result.model, val, settings, ks=(1, 2, 4, 8), feats=feats_val)
    by_movement = accuracy_by_movement(result.model, val, settings, max_shakes=args.max_shakes, feats=feats_val)
    metrics = {"calibration": calibration, "by_movement": by_movement, "accumulation": accumulation(by_movement),
               "history": result.history,
               "train_seconds": result.seconds, "train_clips": len(train), "heldout_clips": len(val),
               "run_share": args.run_share, "target": data.target.to_dict(),
               "init": None if init is None else {"path": str(args.init), "fingerprint": init.fingerprint}}
    print(json.dumps(calibration, indent=2))
    print(movement_table(by_movement))
    trained_on = {"data_sha256": data.manifest_sha256, "sim_version": recorded}
    core = SensingCore(result.model, settings, data.labels, fingerprint=trained_on)
    path = core.save(args.out, metrics=metrics)
    print(f"trained in {result.seconds:.0f} s; wrote {path}")
    return metrics


if __name__ == "__main__":
    main()
