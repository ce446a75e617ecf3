"""Sequential against parallel TPE: the same small search with one worker and with ``--workers``.

Both search the paper's space for the material net on split 0 of a paper-protocol dataset, from the same seed,
each in a fresh study. Prints per search the wall seconds, the best validation loss and the best loss after
each trial, and the ratios (parallel against sequential).

    python benchmarks/tpe_parallel.py --data data/paper --out runs/tpe-parallel [--trials 16] [--workers 2]
        [--max-epochs 2] [--executor local|ray]
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import torch

from classifiers.data import load_clips
from classifiers.paper import make_split
from classifiers.tpe import run_tpe
from nico_shake_env.cli import ArgumentParser
from nico_shake_env.parallel import EXECUTORS


def main(argv: list[str] | None = None) -> dict:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--trials", type=int, default=16)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-epochs", type=int, default=2)
    parser.add_argument("--executor", choices=EXECUTORS, default="local")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    data = load_clips(args.data)
    train, val, _ = make_split(data, "random", np.random.default_rng(args.seed))
    results = {}
    for name, workers in (("sequential", 1), ("parallel", args.workers)):
        out = args.out / name
        shutil.rmtree(out, ignore_errors=True)  # a fresh study each time
        out.mkdir(parents=True)
        res = run_tpe(data.clips, train, val, n_trials=args.trials, out=out, study_name="tpe-parallel",
                      workers=workers, executor=args.executor if workers > 1 else "local",
                      n_classes=len(data.labels), sample_rate=data.sample_rate, task="material", level=False,
                      channels="mix", max_epochs=args.max_epochs, seed=args.seed)
        results[name] = res
        print(f"{name} ({res['workers']} at once): {res['trials']} trials in {res['seconds']:.0f} s, best val loss "
              f"{res['best_value']:.4f} at trial {res['best_trial']}, {res['best_params']}")
        print("  best after each trial: " + " ".join(f"{v:.3f}" for v in np.minimum.accumulate(res["values"])))
    seq, par = results["sequential"], results["parallel"]
    print(f"parallel / sequential: wall time {par['seconds'] / seq['seconds']:.2f}, "
          f"best val loss {par['best_value'] / seq['best_value']:.2f}")
    (args.out / "tpe_parallel.json").write_text(json.dumps(results, indent=2) + "\n")
    return results


if __name__ == "__main__":
    main()
