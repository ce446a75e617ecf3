"""Milliseconds per streaming update of the sensing core (features included) on one CPU thread.

    .venv/bin/python benchmarks/streaming_speed.py [--checkpoint PATH] [--repeats 300]

Without a checkpoint it times an untrained :class:`StreamingNet` of the default sizes (the timing does not
depend on the weights). Prints the median and 90th percentile of one ``SensingCore.update`` on a fresh
625 ms shake, its MFCC share, and the paper's GRU 491/99 over the same frames for comparison.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from classifiers import FeatureSettings, PaperMaterialNet, SensingCore, StreamingNet, mfcc
from nico_shake_env.cli import ArgumentParser, add_json_option, write_json


def _time(fn, repeats: int) -> np.ndarray:
    fn()
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return np.array(out) * 1e3


def main(argv=None) -> dict:
    ap = ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", default=None)
    ap.add_argument("--repeats", type=int, default=300)
    add_json_option(ap)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    if args.checkpoint:
        core = SensingCore.load(args.checkpoint)
    else:
        settings = FeatureSettings()
        core = SensingCore(StreamingNet(settings.n_features), settings)
    rng = np.random.default_rng(0)
    clips = [(0.05 * rng.standard_normal((30_000, 2))).astype(np.float32) for _ in range(16)]
    it = iter(range(10**9))

    def update():
        i = next(it)
        if i % 8 == 0:
            core.reset()
        core.update(clips[i % len(clips)])

    upd = _time(update, args.repeats)
    feat = _time(lambda: mfcc(clips[0], core.features), args.repeats)
    paper = PaperMaterialNet(21).eval()
    x = torch.from_numpy(mfcc(clips[0], FeatureSettings.paper_material()))[None]
    lengths = torch.tensor([x.shape[1]])
    with torch.inference_mode():
        pap = _time(lambda: paper(x, lengths), max(30, args.repeats // 10))
    res = {"update_ms_median": float(np.median(upd)), "update_ms_p90": float(np.percentile(upd, 90)),
           "features_ms_median": float(np.median(feat)), "paper_gru_ms_median": float(np.median(pap)),
           "config": core.model.config}
    print(f"streaming update (625 ms shake, features included): median {res['update_ms_median']:.2f} ms, "
          f"p90 {res['update_ms_p90']:.2f} ms (budget 3 ms)")
    print(f"  of which MFCC: {res['features_ms_median']:.2f} ms; sizes {res['config']}")
    print(f"paper GRU 491 -> 99 over the same {x.shape[1]} frames: {res['paper_gru_ms_median']:.2f} ms")
    write_json(res, args.json)
    return res


if __name__ == "__main__":
    main()
