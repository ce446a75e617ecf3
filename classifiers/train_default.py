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
rest movements mixed. ``--split take --test-takes LIST`` holds those takes out of training altogether, for
``classifiers.report --split take --test-takes LIST`` on the same dataset. Of the rest, one whole recording (a
hand-over or take) of every label, per capsule (one capsule id per count or weight is not needed), is held out
for early stopping (:func:`~classifiers.splits.core_split`). The report, on the test takes (else on those
validation recordings): the target's error per clip, per recording and after every k shakes
(:func:`~classifiers.train_streaming.recording_errors`); with two labels or more, accuracy, expected calibration
error, target MAE and NLL after 1, 2, 4 and 8 shakes and accuracy per movement and shake count; printed and
stored in the checkpoint's ``metrics``, with ``trained_on``: the manifest's sha256, the takes trained and
validated on and the tested ones, and the sha256 prefixes of every clip heard in training, which
``classifiers.report`` checks a test set against. Writes ``--out`` (never into the package), with the dataset
manifest's sha256 and the simulator version it was recorded with (None for robot or imported audio) in its
fingerprint. Shipping it as the env's core is committing it as ``classifiers/checkpoints/default.pt``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from nico_shake_env.cli import ArgumentParser, at_least, refuses_bad_input
from nico_shake_env.dataset import recorded_sim_version
from nico_shake_env.version import SIM_VERSION, check_same_simulator

from .clips import featurize
from .data import load_clips
from .features import FeatureSettings
from .report import SHA_PREFIX, accumulation, movement_table, print_target_errors
from .sensing import SensingCore
from .splits import add_split_options, core_split, test_takes
from .train_streaming import (
    RUN_SHARE,
    accuracy_by_movement,
    evaluate_streaming,
    recording_errors,
    train_streaming,
)

__all__ = ["main"]


@refuses_bad_input
def main(argv: list[str] | None = None) -> dict:
    ap = ArgumentParser(prog="python -m classifiers.train_default", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="the dataset folder to train on")
    ap.add_argument("--out", type=Path, default=Path("runs/sensing/default.pt"),
                    help="the checkpoint to write (default: %(default)s)")
    ap.add_argument("--overwrite", action="store_true", help="replace --out if it exists (default: refuse)")
    add_split_options(ap, "held out of training, for classifiers.report")
    ap.add_argument("--max-epochs", type=int, default=40,
                    help="at most this many epochs; early stopping ends sooner (default: %(default)s)")
    ap.add_argument("--max-shakes", type=int, default=8,
                    help="the longest training sequence, in shakes of one recording (default: %(default)s)")
    ap.add_argument("--run-share", type=float, default=RUN_SHARE,
                    help="share of training sequences that are runs of one movement (default: %(default)s)")
    ap.add_argument("--init", type=Path, default=None,
                    help="a streaming checkpoint (e.g. classifiers/checkpoints/default.pt) to start from "
                         "(default: from scratch)")
    ap.add_argument("--seed", type=int, default=0,
                    help="the seed of the validation recordings drawn, the sequences and the weights "
                         "(default: %(default)s)")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default: %(default)s)")
    ap.add_argument("--no-progress", action="store_true", help="print a line per epoch instead of a progress bar")
    args = ap.parse_args(argv)
    for option in ("max_epochs", "max_shakes", "threads"):
        at_least(f"--{option.replace('_', '-')}", getattr(args, option))
    tested_takes = test_takes(args)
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
    tr, va, te = core_split([c.group for c in data.clips], data.capsules, data.clips, data.takes,
                            np.random.default_rng(args.seed), tested_takes)
    train, val, test = ([data.clips[i] for i in idx] for idx in (tr, va, te))
    labels_held = {(c.material, float(c.weight_g)) for c in val}
    print(f"{len(train)} training clips; for early stopping {len(val)} clips of {len({c.group for c in val})} "
          f"whole recordings, {len(labels_held)} labels (material, {data.target.name}); "
          + (f"{len(test)} test clips of takes {tested_takes}, never trained on" if len(te) else "no test takes"))
    bar = None if args.no_progress else tqdm(total=args.max_epochs, desc="training", unit="epoch")

    def on_epoch(row: dict) -> None:
        bar.update(1)
        bar.set_postfix(epoch=row["epoch"], loss=f"{row['train_loss']:.3f}", val_loss=f"{row['val_loss']:.3f}")

    result = train_streaming(train, val, settings, max_shakes=args.max_shakes, run_share=args.run_share,
                             n_classes=len(data.labels), init=init.model if init else None,
                             max_epochs=args.max_epochs, seed=args.seed, log=print if bar is None else None,
                             on_epoch=None if bar is None else on_epoch)
    if bar is not None:
        bar.close()
    heard, where = (test, "test takes") if len(te) else (val, "validation recordings")
    feats = featurize(heard, settings)  # every report hears the same clips
    errors = recording_errors(result.model, heard, settings, feats=feats)
    metrics = {"reported_on": where, "target": data.target.to_dict(), "target_errors": errors,
               "history": result.history, "train_seconds": result.seconds, "train_clips": len(train),
               "heldout_clips": len(val), "test_clips": len(test), "run_share": args.run_share,
               "init": None if init is None else {"path": str(args.init), "fingerprint": init.fingerprint},
               "trained_on": {"data": str(args.data), "manifest_sha256": data.manifest_sha256, "split": args.split,
                              "train_takes": sorted({int(data.takes[i]) for i in tr}),
                              "validation_takes": sorted({int(data.takes[i]) for i in va}),
                              "test_takes": tested_takes,
                              "validation_recordings": sorted({data.clips[i].group for i in va}),
                              "clip_sha256_prefixes": sorted({data.sha256s[i][:SHA_PREFIX]
                                                              for i in np.concatenate([tr, va])})}}
    print(f"on the {where}:")
    print_target_errors(errors, data.target)
    if len(data.labels) > 1:
        metrics["calibration"] = evaluate_streaming(result.model, heard, settings, ks=(1, 2, 4, 8), feats=feats)
        metrics["by_movement"] = accuracy_by_movement(result.model, heard, settings, max_shakes=args.max_shakes,
                                                      feats=feats)
        metrics["accumulation"] = accumulation(metrics["by_movement"])
        print(json.dumps(metrics["calibration"], indent=2))
        print(movement_table(metrics["by_movement"]))
    trained_on = {"data_sha256": data.manifest_sha256, "sim_version": recorded}
    core = SensingCore(result.model, settings, data.labels, fingerprint=trained_on)
    path = core.save(args.out, metrics=metrics)
    print(f"trained in {result.seconds:.0f} s; wrote {path}")
    return metrics


if __name__ == "__main__":
    main()
