"""How well a sensing core hears a dataset it never heard: ``python -m classifiers.report --data DIR``.

Accuracy, expected calibration error, weight MAE and NLL after 1, 2, 4 and 8 shakes of one hand-over (8
random orders per hand-over), for the shipped core or ``--checkpoint PT``. Use it on recordings of another
seed (``data/benchmark``) or of the robot; the core's own training set is refused.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from nico_shake_env.capsules import MATERIALS

from .data import load_clips
from .sensing import SensingCore
from .train_streaming import evaluate_streaming

__all__ = ["main"]


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(prog="python -m classifiers.report", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--checkpoint", type=Path, default=None, help="default: the shipped core")
    ap.add_argument("--shakes", default="1,2,4,8", help="comma-separated numbers of shakes")
    args = ap.parse_args(argv)
    core = SensingCore.load(args.checkpoint) if args.checkpoint else SensingCore.load_default()
    data = load_clips(args.data, labels=MATERIALS)
    if core.fingerprint.get("data_sha256") == data.manifest_sha256:
        raise SystemExit(f"{args.data} is the dataset the core was trained on: report on clips it never heard")
    if data.sample_rate != core.features.sample_rate:
        raise SystemExit(f"{args.data} is at {data.sample_rate} Hz, the core hears {core.features.sample_rate} Hz")
    ks = tuple(int(k) for k in args.shakes.split(","))
    report = evaluate_streaming(core.model, data.clips, core.features, ks=ks)
    print("| shakes | accuracy | ECE | weight MAE (g) | weight NLL | sequences |\n|---|---|---|---|---|---|")
    for k in ks:
        r = report[str(k)]
        if r["n"]:
            print(f"| {k} | {r['accuracy']:.3f} | {r['ece']:.3f} | {r['weight_mae_g']:.2f} | "
                  f"{r['weight_nll']:.2f} | {r['n']} |")
    return report


if __name__ == "__main__":
    main()
