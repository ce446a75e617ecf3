"""How well a sensing core hears a dataset it never heard: ``python -m classifiers.report --data DIR [--out DIR]``.

For the shipped core or ``--checkpoint PT`` (its own label set: the dataset's materials must be among them), on
every clip of ``DIR`` or, with ``--split take --test-takes LIST``, on those takes alone (the takes
``train_default --test-takes`` held out of the same import):

- the target's error in its name and unit (:func:`~classifiers.train_streaming.recording_errors`): per clip
  heard alone over every clip, per recording after all its clips, and after k clips for every k a recording has,
  with the number of recordings each k covers;
- after 1, 2, 4 and 8 shakes (``--shakes``) of one recording (8 random orders each, movements mixed): accuracy
  and expected calibration error (for a core of two labels or more), target MAE and NLL, and the recordings each
  count covers (a count longer than some recordings says so);
- with two labels or more, the accuracy per movement and shake count, where n shakes are n clips of ONE movement
  from ONE recording, as a fixed policy hears them, and ``accumulation``: whether accuracy ever falls by more
  than 0.02 from one shake count to the next, or ends below its start;
- ``--gain-bands W``: the figures after 1, 2, 4 and 8 shakes per band of width W of the noise gain each hand-over
  was recorded at (``record --noise-gain``); ``--noise-gains LIST``: the accuracy and MAE after one shake with the
  paper's external noise mixed into every clip at each gain (as its Fig. 4).

With ``--out`` all go to ``report.json``: ``{"target": {"name", "unit"}, "unit", "mae_per_clip", "clips",
"mae_per_recording", "recordings", "mae_after_k", "by_shakes", "by_movement", "accumulation", "by_gain_band",
"by_noise_gain", "labels", "test_takes", "data", "checkpoint"}``. Clips the core trained on are refused, named:
those of a checkpoint's ``metrics.trained_on`` (the same audio imported again included), or for a checkpoint
without it its training manifest.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np

from nico_shake_env.audio.mixing import ExternalNoise
from nico_shake_env.cli import ArgumentParser, at_least, gain_list, int_list, refuses_bad_input

from .clips import featurize
from .data import load_clips, subset
from .sensing import DEFAULT_CHECKPOINT, SensingCore
from .splits import add_split_options, take_indices, test_takes
from .train_streaming import accuracy_by_movement, evaluate_streaming, recording_errors

__all__ = ["MAX_DROP", "SHA_PREFIX", "accumulation", "by_gain_band", "by_noise_gain", "main", "movement_table",
           "print_target_errors"]

MAX_DROP = 0.02  # evidence accumulates: accuracy may fall at most this much from one shake count to the next
SHA_PREFIX = 12  # hex digits of each training clip's sha256 a checkpoint keeps (48 bits: a chance match is ~1e-6)


def accumulation(by_movement: dict, max_drop: float = MAX_DROP) -> dict:
    """Does hearing more shakes of one movement ever hurt? From ``{movement: {str(k): accuracy}}``.

    Returns
    -------
    dict: ``max_drop`` (the largest fall from k - 1 to k shakes, 0 if none) and ``where`` (``"<movement> k-1->k"``),
    ``ends_below_start`` (movements whose last count is below their first), and ``holds``: no fall above
    ``max_drop`` and no movement ending below its start.
    """
    worst, where, below = 0.0, None, []
    for movement, row in by_movement.items():
        ks = sorted(int(k) for k in row)
        for a, b in zip(ks, ks[1:], strict=False):
            if row[str(a)] - row[str(b)] > worst:
                worst, where = row[str(a)] - row[str(b)], f"{movement} {a}->{b}"
        if ks and row[str(ks[-1])] < row[str(ks[0])]:
            below.append(movement)
    return {"max_drop": worst, "where": where, "ends_below_start": below,
            "holds": worst <= max_drop + 1e-12 and not below}


def movement_table(by_movement: dict) -> str:
    """``{movement: {str(k): accuracy}}`` as a markdown table, a row per movement, a column per shake count."""
    ks = sorted({int(k) for row in by_movement.values() for k in row})
    lines = ["| movement | " + " | ".join(str(k) for k in ks) + " |", "|---|" + "---|" * len(ks)]
    for movement, row in by_movement.items():
        cells = [f"{row[str(k)]:.3f}" if str(k) in row else "" for k in ks]
        lines.append(f"| {movement or '(unknown)'} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def by_gain_band(core, data, width: float, ks) -> dict:
    """:func:`evaluate_streaming`'s figures per band ``[i * width, (i + 1) * width)`` of the noise gain each clip
    was recorded at: ``{"0.00-0.05": {str(k): {...}}, ...}``, the bands that hold clips, in order."""
    gains = np.asarray(data.noise_gains, dtype=float)
    if not np.isfinite(gains).any():
        raise ValueError("--gain-bands: the dataset stores no noise gain per clip (record it with --noise-gain)")
    bands = np.floor(gains / width + 1e-9).astype(int)
    out = {}
    for b in sorted(set(bands[np.isfinite(gains)].tolist())):
        members = [c for c, m in zip(data.clips, bands == b, strict=True) if m]
        out[f"{b * width:.2f}-{(b + 1) * width:.2f}"] = evaluate_streaming(core.model, members, core.features, ks=ks)
    return out


def by_noise_gain(core, data, gains, seed: int = 0) -> dict:
    """Accuracy and target MAE after one shake with the paper's external noise mixed into every clip at each of
    ``gains`` (one noise Generator from ``seed`` per gain): ``{"0.1": {"accuracy", "mae", "n"}, ...}``."""
    out = {}
    for g in gains:
        noise, rng = ExternalNoise(g), np.random.default_rng(seed)
        mixed = [c._replace(audio=noise.mix(c.audio, rng, data.sample_rate)) for c in data.clips]
        r = evaluate_streaming(core.model, mixed, core.features, ks=(1,))["1"]
        out[f"{g:g}"] = {"accuracy": r["accuracy"], "mae": r["target_mae"], "n": r["n"]}
    return out


def print_target_errors(errors: dict, target) -> None:
    """:func:`~classifiers.train_streaming.recording_errors`' figures as lines, in the ``target``'s name and unit."""
    name, unit = target.name, target.unit
    if not errors["clips"]:
        print(f"no {name} values in these clips: no {name} error")
        return
    print(f"{name} ({unit}) MAE: {errors['mae_per_clip']:.2f} per clip over all {errors['clips']} clips; "
          f"{errors['mae_per_recording']:.2f} per recording after all its clips, over {errors['recordings']} "
          f"recordings\n| clips heard | {name} MAE ({unit}) | recordings |\n|---|---|---|")
    for k, row in errors["mae_after_k"].items():
        print(f"| {k} | {row['mae']:.2f} | {row['recordings']} of {errors['recordings']} |")


def _overlap(core_path: Path | None, data, heard: np.ndarray) -> list[str]:
    """The clip ids among ``heard`` (indices into ``data``) whose audio the checkpoint's training heard (its
    ``metrics.trained_on``; a checkpoint without one is checked by its manifest's sha256 alone)."""
    from .checkpoint import load_checkpoint

    if core_path is None:
        with resources.as_file(DEFAULT_CHECKPOINT) as path:
            payload = load_checkpoint(path)
    else:
        payload = load_checkpoint(core_path)
    trained = payload["metrics"].get("trained_on")
    if trained is None:
        same = payload["fingerprint"].get("data_sha256") == data.manifest_sha256
        return [data.clip_ids[i] for i in heard] if same else []
    seen = set(trained["clip_sha256_prefixes"])
    return [data.clip_ids[i] for i in heard if data.sha256s[i][:SHA_PREFIX] in seen]


@refuses_bad_input
def main(argv: list[str] | None = None) -> dict:
    ap = ArgumentParser(prog="python -m classifiers.report", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="the dataset folder to hear")
    ap.add_argument("--checkpoint", type=Path, default=None, help="the core (default: the shipped core)")
    add_split_options(ap, "to report on (those the checkpoint's --test-takes held out)")
    ap.add_argument("--shakes", default="1,2,4,8",
                    help="comma-separated numbers of shakes for the accuracy and calibration (default: %(default)s)")
    ap.add_argument("--max-shakes", type=int, default=8,
                    help="the per-movement table's longest run (default: %(default)s)")
    ap.add_argument("--gain-bands", type=float, default=None, metavar="W",
                    help="the figures per band of width W of each clip's recorded noise gain, e.g. 0.05 "
                         "(default: none)")
    ap.add_argument("--noise-gains", default=None, metavar="LIST",
                    help="one-shake accuracy and MAE with external noise mixed in at each gain, e.g. 0,0.05,0.1 "
                         "(default: none)")
    ap.add_argument("--out", type=Path, default=None, help="folder to write report.json into (default: print only)")
    args = ap.parse_args(argv)
    ks = tuple(int_list("--shakes", args.shakes))
    at_least("--max-shakes", args.max_shakes)
    tested = test_takes(args)
    core = SensingCore.load(args.checkpoint) if args.checkpoint else SensingCore.load_default()
    try:
        data = load_clips(args.data, labels=core.labels)
    except ValueError as e:
        raise ValueError(f"{e} (the core's labels)") from None
    if data.sample_rate != core.features.sample_rate:
        raise ValueError(f"{args.data} is at {data.sample_rate} Hz, the core hears {core.features.sample_rate} Hz")
    heard = take_indices(data.takes, tested) if tested else np.arange(len(data.clips))
    if overlap := _overlap(args.checkpoint, data, heard):
        raise ValueError(f"{args.data}: {len(overlap)} of the {len(heard)} clips to report on are clips the core "
                         f"was trained on (the same audio), e.g. {', '.join(overlap[:3])}: report on clips it never "
                         "heard (--split take --test-takes with the takes its training held out)")
    data = subset(data, heard)
    feats = featurize(data.clips, core.features)
    errors = recording_errors(core.model, data.clips, core.features, feats=feats)
    print_target_errors(errors, data.target)
    many = len(core.labels) > 1  # a core of one label is always right: no accuracy, no calibration
    by_shakes = evaluate_streaming(core.model, data.clips, core.features, ks=ks, feats=feats)
    if not many:
        by_shakes = {k: {f: v for f, v in r.items() if f not in ("accuracy", "ece")} for k, r in by_shakes.items()}
    by_movement = accuracy_by_movement(core.model, data.clips, core.features, max_shakes=args.max_shakes,
                                       feats=feats) if many else None
    name, unit = data.target.name, data.target.unit
    recordings = len({c.group for c in data.clips})
    columns = {**({"accuracy": "accuracy", "ece": "ECE"} if many else {}),
               **({"target_mae": f"{name} MAE ({unit})", "target_nll": f"{name} NLL"} if errors["clips"] else {})}
    print("\nafter k shakes of one recording (8 random orders each, movements mixed):\n| shakes | "
          + "".join(f"{c} | " for c in columns.values()) + "sequences |\n|---|" + "---|" * (len(columns) + 1))
    for k in ks:
        r = by_shakes[str(k)]
        if r["n"]:
            print(f"| {k} | " + "".join(f"{r[c]:.3f} | " for c in columns) + f"{r['n']} |")
        if r["recordings"] < recordings:
            print(f"  ({k} shakes: {r['recordings']} of the {recordings} recordings have {k} clips or more; the "
                  "others are not in this row)")
    grows = None
    if many:
        print("\naccuracy after n shakes of one movement from one recording:\n" + movement_table(by_movement))
        grows = accumulation(by_movement)
        print(f"largest fall from one shake count to the next: {grows['max_drop']:.3f} ({grows['where']}); "
              f"ending below the start: {grows['ends_below_start'] or 'none'}")
    bands = by_gain_band(core, data, args.gain_bands, ks) if args.gain_bands else None
    if bands:
        print("\nby recorded noise gain (accuracy / ECE after k shakes):\n| gain | "
              + " | ".join(f"{k} shakes" for k in ks) + " |\n|---|" + "---|" * len(ks))
        for band, row in bands.items():
            print(f"| {band} | " + " | ".join(f"{row[str(k)]['accuracy']:.3f} / {row[str(k)]['ece']:.3f}"
                                              if row[str(k)]["n"] else "" for k in ks) + " |")
    noisy = by_noise_gain(core, data, gain_list("--noise-gains", args.noise_gains)) if args.noise_gains else None
    if noisy:
        print(f"\none shake with external noise mixed in:\n| gain | accuracy | {name} MAE ({unit}) |\n"
              "|---|---|---|\n" + "\n".join(f"| {g} | {r['accuracy']:.3f} | {r['mae']:.2f} |"
                                             for g, r in noisy.items()))
    report = {"data": str(args.data), "checkpoint": str(args.checkpoint or DEFAULT_CHECKPOINT),
              "labels": list(core.labels), "target": data.target.to_dict(), "unit": unit, "test_takes": tested,
              **errors, "by_shakes": by_shakes, "by_movement": by_movement, "accumulation": grows,
              "by_gain_band": bands, "by_noise_gain": noisy}
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
        print(f"written to {args.out / 'report.json'}")
    return report


if __name__ == "__main__":
    main()
