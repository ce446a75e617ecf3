"""The paper's experiments: ``python -m classifiers.paper --data DIR --out DIR [--task ...] [--split ...]``.

Per split: the material network (GRU 491 -> GRU 99, 21 MFCC) and the weight network (LSTM 376 -> LSTM 69,
27 MFCC; it regresses the dataset's target, grams unless ``dataset.json`` names another) are trained on the
training clips with batch 16 and early stopping (validation loss, patience 2) and tested on the held-out
clips. ``--task`` picks the nets (default both where the data has two or more materials and a target; a
one-material dataset trains the weight net only). The test side holds the paper's share of the clips (80 of
its 1080, about 7.4 %) at any size: 1000/80 for 1080 clips, 920/80/80 once the validation clips are carved
out of the training side (as many as the test side holds), so the test clips never steer training.

Splits (``--split``): ``random`` clips; ``handover`` whole hand-overs (one per capsule first, never a
capsule's last); ``recording`` leave one recording (group) out, one split per group; ``take`` whole takes
(the manifest's ``handover`` column, an import's ``take``) held out: ``--test-takes 4,5`` tests those
(``--splits`` times, the validation recordings drawn anew), without it one split per take. The sizes used
are printed and stored. ``--init PT`` starts the material net from a saved material net (``--save-material``
of a run on simulated data): its recurrent layers kept, a fresh head for the dataset's labels.

Writes to ``--out``: ``results.json`` (accuracy and target MAE per split with 95% intervals, per class with
intervals and per material; the confusion matrix over all splits as row shares and as test-clip counts; for the weight
task ``weight.unit``, ``weight.mae`` per clip and ``weight.group_mae`` per recording, its clips' predictions
averaged, both in the target's unit, and ``weight.mae_g`` when that is grams), ``table1_confusion.{md,csv}``,
``table2_weight.{md,csv}``, ``confusion.png``; with ``--save-material`` the first split's material net as
``material_net.pt``; with ``--noise-sweep`` also ``noise_sweep.{md,csv,png}`` (test clips mixed with
external noise at gain g = 0 ... 0.3 as the paper's Fig. 4); with ``--tpe N`` an Optuna TPE search over the
paper's space (:mod:`classifiers.tpe`; ``--workers`` trials at once), resumable from ``tpe.journal``, written to
``tpe.json``.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from nico_shake_env.cli import ArgumentParser, at_least, int_list, refuses_bad_input
from nico_shake_env.dataset import GRAMS, Target, recorded_sim_version
from nico_shake_env.parallel import EXECUTORS, ordered_map
from nico_shake_env.stats import t_interval

from .checkpoint import load_checkpoint, load_network, save_checkpoint
from .clips import featurize
from .data import LoadedData, load_clips
from .features import FeatureSettings
from .networks import PaperNet
from .splits import split_by_handover, take_indices
from .tpe import run_tpe
from .train_paper import predict_paper, train_paper

__all__ = ["NOISE_GAINS", "SPLITS", "TASKS", "SplitData", "choose_tasks", "group_mae", "main", "make_split",
           "run_split", "split_sizes"]

NOISE_GAINS = tuple(round(0.05 * i, 2) for i in range(7))  # 0 ... 0.3
PAPER_TOTAL, PAPER_TEST = 1080, 80
SPLITS = ("random", "handover", "recording", "take")
TASKS = ("material", "weight", "both")


def split_sizes(n: int) -> tuple[int, int]:
    """(train, test) clips of ``n``: the paper's proportions (1000 and 80 of its 1080) at any size, test >= 1."""
    test = max(1, round(n * PAPER_TEST / PAPER_TOTAL))
    return n - test, test


def make_split(data: LoadedData, mode: str, rng: np.random.Generator, fold: int = 0,
               test_takes: Sequence[int] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices (train, val, test). ``mode``: "random" clips, "handover" (whole groups, one per capsule first,
    by :func:`~classifiers.splits.split_by_handover`), "recording" (leave one group out: fold ``fold`` tests
    group ``fold``, one random other group validates), or "take" (``test_takes``, default the ``fold``-th
    take, tested; whole recordings of the other takes validate, as many clips as :func:`split_sizes` tests)."""
    n = len(data.clips)
    groups = np.array([c.group for c in data.clips])
    if mode == "take":
        names = sorted(set(data.takes))
        chosen = list(test_takes) if test_takes is not None else [names[fold % len(names)]]
        test = take_indices(data.takes, chosen)
        rest = np.setdiff1d(np.arange(n), test)
        if not len(rest):
            raise ValueError(f"test takes {chosen} leave no take to train on (the data's takes are {names})")
        train, val = split_by_handover(groups[rest], np.asarray(data.capsules)[rest], rng, split_sizes(n)[1])
        return rest[train], rest[val], test
    if mode == "recording":
        names = sorted(set(groups))
        test_group = names[fold % len(names)]
        others = [g for g in names if g != test_group]
        val_group = others[int(rng.integers(len(others)))]
        return (np.flatnonzero((groups != test_group) & (groups != val_group)), np.flatnonzero(groups == val_group),
                np.flatnonzero(groups == test_group))
    n_train, n_test = split_sizes(n)
    if mode == "random":
        perm = rng.permutation(n)
        test, rest = perm[:n_test], perm[n_test: n_test + n_train]
        return rest[n_test:], rest[:n_test], test
    if mode != "handover":
        raise ValueError(f"split must be one of {SPLITS}, got {mode!r}")
    capsules = np.asarray(data.capsules)
    rest, test = split_by_handover(groups, capsules, rng, n_test)
    train, val = split_by_handover(groups[rest], capsules[rest], rng, n_test)
    return rest[train], rest[val], test


def _summary(values: list[float]) -> dict:
    v = [float(x) for x in values]
    finite = [x for x in v if np.isfinite(x)]
    return {"mean": float(np.mean(finite)) if finite else None, "ci95": t_interval(v), "per_split": v}


def _finite(obj):
    """NaN and infinity -> None, so results.json is strict JSON."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _mixed(clips, idx, gain: float, seed: int) -> list:
    from nico_shake_env.audio.mixing import NoiseBank, mix_external

    if gain == 0:
        return [clips[i] for i in idx]
    bank, rng = NoiseBank.default(), np.random.default_rng(seed)
    out = []
    for i in idx:
        c = clips[i]
        out.append(c._replace(audio=mix_external(c.audio, bank.sample(len(c.audio), rng), gain)))
    return out


def _write_table(path: Path, header: list[str], rows: list[list], title: str) -> None:
    with path.with_suffix(".csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    fmt = lambda x: f"{x:.2f}" if isinstance(x, float) else ("" if x is None else str(x))  # noqa: E731
    lines = [f"# {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(x) for x in r) + " |" for r in rows]
    path.with_suffix(".md").write_text("\n".join(lines) + "\n")


def _plot_confusion(path: Path, conf: np.ndarray, labels: tuple[str, ...], accuracy: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    im = ax.imshow(conf, cmap="Blues", vmin=0, vmax=1)
    ax.set_xticks(range(len(labels)), labels, rotation=45, ha="right")
    ax.set_yticks(range(len(labels)), labels)
    for i in range(len(labels)):
        for j in range(len(labels)):
            if conf[i, j] >= 0.005:
                ax.text(j, i, f"{conf[i, j]:.2f}", ha="center", va="center", fontsize=7,
                        color="white" if conf[i, j] > 0.5 else "black")
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(f"material confusion (accuracy {accuracy:.3f})")
    fig.colorbar(im, ax=ax, fraction=0.046)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _plot_noise(path: Path, gains, acc, mae, target: Target) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.plot(gains, acc, "o-", color="tab:blue", label="material accuracy")
    ax.set_xlabel("noise gain g")
    ax.set_ylabel("accuracy", color="tab:blue")
    ax.set_ylim(0, 1.02)
    ax2 = ax.twinx()
    ax2.plot(gains, mae, "s--", color="tab:red", label=f"{target.name} MAE")
    ax2.set_ylabel(f"{target.name} MAE ({target.unit})", color="tab:red")
    ax.set_title("noise robustness (as the paper's Fig. 4)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def choose_tasks(task: str | None, data: LoadedData) -> tuple[str, ...]:
    """The nets to train: ``task`` ("material", "weight" or "both"), by default every one the data supports
    (material: two or more materials present; weight: a known target). Raises ``ValueError`` naming what is
    missing."""
    materials = sorted({data.labels[c.material] for c in data.clips})
    has = {"material": len(materials) >= 2, "weight": any(np.isfinite(c.weight_g) for c in data.clips)}
    wanted = ("material", "weight") if task in (None, "both") else (task,)
    if task is None:
        wanted = tuple(t for t in wanted if has[t]) or wanted
    if not has["material"] and "material" in wanted:
        raise ValueError(f"one material ({materials}): nothing to classify; use --task weight")
    if not has["weight"] and "weight" in wanted:
        raise ValueError(f"no clip has a known {data.target.name}: nothing to regress; use --task material")
    return wanted


def group_mae(pred: np.ndarray, truth: np.ndarray, groups: Sequence[str]) -> float:
    """Mean absolute error per group (recording): each group's clips' predictions averaged, against its mean
    target; pred, truth (N,), groups (N,)."""
    groups = np.asarray(groups)
    return float(np.mean([abs(pred[groups == g].mean() - truth[groups == g].mean()) for g in np.unique(groups)]))


def _load_init(path: Path, data: LoadedData) -> tuple[PaperNet, FeatureSettings]:
    """A saved material net and its features, for ``--init``."""
    payload = load_checkpoint(path)
    model = load_network(payload)
    if not isinstance(model, PaperNet) or model.is_regressor:
        raise ValueError(f"{path} holds no paper material net (a {payload['kind']!r} network); make one with "
                         "`python -m classifiers.paper --save-material` on simulated data")
    if payload["features"].sample_rate != data.sample_rate:
        raise ValueError(f"{path} hears {payload['features'].sample_rate} Hz, the data are at {data.sample_rate} Hz")
    return model, payload["features"]


@dataclass(frozen=True)
class SplitData:
    """What every split of one run shares: the features, labels and settings (sent once per split)."""

    tasks: tuple[str, ...]
    f_mat: list | None
    f_wgt: list | None
    mat_y: np.ndarray
    w_y: np.ndarray
    n_cls: int
    init: PaperNet | None
    max_epochs: int
    seed: int
    gains: tuple[float, ...]
    clips: list | None  # for mixing noise into the test clips (the noise sweep)
    fs_mat: FeatureSettings
    fs_wgt: FeatureSettings


def run_split(job: tuple) -> dict:
    """Train and test the nets of one split: ``job`` = (SplitData, split index, train, val, test indices, log).

    Returns ``{"seconds", "noise": {gain: (accuracy, MAE)}, "pred" (test predictions or None), "pred_weight",
    "material_net"}``; the same whichever process or node runs it.
    """
    d, s, tr, va, te, log = job
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    va = va if len(va) else tr  # no hand-over left for validation: early stopping watches the training clips
    mat_model = w_model = None
    if "material" in d.tasks:
        mat_model, _ = train_paper([d.f_mat[i] for i in tr], d.mat_y[tr], [d.f_mat[i] for i in va], d.mat_y[va],
                                   task="material", n_classes=d.n_cls, init=d.init, max_epochs=d.max_epochs,
                                   seed=d.seed + s, log=log)
    wtr, wva, wte = (np.array([i for i in ix if np.isfinite(d.w_y[i])], dtype=int) for ix in (tr, va, te))
    if "weight" in d.tasks and len(wtr) and len(wva):
        w_model, _ = train_paper([d.f_wgt[i] for i in wtr], d.w_y[wtr], [d.f_wgt[i] for i in wva], d.w_y[wva],
                                 task="weight", max_epochs=d.max_epochs, seed=d.seed + s, log=log)
    seconds = time.perf_counter() - t0
    noise, preds = {}, {}
    for g in d.gains:
        test_clips = _mixed(d.clips, te, g, seed=d.seed * 1000 + s) if g else None
        a = m = float("nan")
        if mat_model is not None:
            preds[g] = predict_paper(mat_model, featurize(test_clips, d.fs_mat) if g else [d.f_mat[i] for i in te]
                                     ).argmax(1)
            a = float((preds[g] == d.mat_y[te]).mean())
        if w_model is not None and len(wte):
            test_w = [c for c, k in zip(test_clips, np.isfinite(d.w_y[te]), strict=True) if k] if g else None
            pw = predict_paper(w_model, featurize(test_w, d.fs_wgt) if g else [d.f_wgt[i] for i in wte])
            preds[("weight", g)] = pw
            m = float(np.abs(pw - d.w_y[wte]).mean())
        noise[g] = (a, m)
    return {"seconds": seconds, "noise": noise, "pred": preds.get(0.0), "pred_weight": preds.get(("weight", 0.0)),
            "material_net": mat_model if s == 0 else None}


@refuses_bad_input
def main(argv: list[str] | None = None) -> dict:
    ap = ArgumentParser(prog="python -m classifiers.paper", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="dataset folder (nico_shake_env.dataset)")
    ap.add_argument("--out", type=Path, required=True, help="the folder for results.json, the tables and the plot")
    ap.add_argument("--task", choices=TASKS, default=None,
                    help="the nets to train (default: both where the data has both, else the one it has)")
    ap.add_argument("--splits", type=int, default=15, help="train/test splits, each its own nets (default %(default)s)")
    ap.add_argument("--split", choices=SPLITS, default="random",
                    help="recording: leave one recording (group) out, one split per group, --splits ignored; "
                         "take: whole takes held out (default %(default)s)")
    ap.add_argument("--test-takes", default=None, metavar="LIST",
                    help="with --split take: the takes to test, e.g. 4,5 (default: one split per take)")
    ap.add_argument("--init", type=Path, default=None, help="a material net (--save-material) to start from")
    ap.add_argument("--save-material", action="store_true", help="write the first split's material net")
    ap.add_argument("--noise-sweep", action="store_true",
                    help="test at each external-noise gain 0-0.3 as the paper's Fig. 4 (default: no noise)")
    ap.add_argument("--tpe", type=int, default=0, metavar="N",
                    help="TPE trials, --workers at once (resumable; default 0: no search)")
    ap.add_argument("--tpe-task", choices=("material", "weight"), default="material",
                    help="the net whose hyperparameters TPE searches (default %(default)s)")
    ap.add_argument("--max-epochs", type=int, default=50,
                    help="at most this many epochs a net; early stopping ends sooner (default %(default)s)")
    ap.add_argument("--level", action="store_true",
                    help="append the pre-normalisation level channel (default: the paper's MFCC alone)")
    ap.add_argument("--channels", choices=("mix", "both"), default="mix",
                    help="MFCC of the two ears' mix, or of each ear (default %(default)s)")
    ap.add_argument("--seed", type=int, default=0, help="the splits' and the nets' seed (default %(default)s)")
    ap.add_argument("--threads", type=int, default=1,
                    help="torch threads of this process (a split uses 1; default %(default)s)")
    ap.add_argument("--workers", type=int, default=1,
                    help="splits (or TPE trials) trained at once (default %(default)s)")
    ap.add_argument("--executor", choices=EXECUTORS, default="local",
                    help="local processes, or Ray tasks (pip install 'nico-shake[scale]'; default %(default)s)")
    ap.add_argument("--ray-address", default=None, help="a running Ray cluster (default: start Ray here)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar or log lines (default: show them)")
    args = ap.parse_args(argv)
    if args.test_takes is not None and args.split != "take":
        ap.error("--test-takes is for --split take")
    if args.tpe < 0:
        ap.error(f"--tpe must be 0 (no search) or a number of trials, got {args.tpe}")
    for option in ("splits", "max_epochs", "threads", "workers"):
        at_least(f"--{option.replace('_', '-')}", getattr(args, option))
    test_takes = None if args.test_takes is None else int_list("--test-takes", args.test_takes, minimum=0)
    torch.set_num_threads(args.threads)
    log = (lambda s: None) if args.quiet else (lambda s: tqdm.write(s))
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    data = load_clips(args.data)
    labels, clips, target = data.labels, data.clips, data.target
    try:
        tasks = choose_tasks(args.task, data)
    except ValueError as e:
        raise ValueError(f"{args.data}: {e}") from None
    n_cls = len(labels)
    init, fs_init = _load_init(args.init, data) if args.init else (None, None)
    fs_mat = fs_init or FeatureSettings(sample_rate=data.sample_rate, n_mfcc=21, level=args.level,
                                        channels=args.channels)
    fs_wgt = FeatureSettings(sample_rate=data.sample_rate, n_mfcc=27, level=args.level, channels=args.channels)
    log(f"{len(clips)} clips, {n_cls} materials, tasks {', '.join(tasks)}; features ...")
    f_mat = featurize(clips, fs_mat) if "material" in tasks else None
    f_wgt = featurize(clips, fs_wgt) if "weight" in tasks else None
    mat_y = np.array([c.material for c in clips])
    w_y = np.array([c.weight_g for c in clips], dtype=float)
    groups = np.array([c.group for c in clips])
    tpe = None
    if args.tpe:
        tr, va, _ = make_split(data, args.split, np.random.default_rng(args.seed))
        tpe = run_tpe(clips, tr, va, n_trials=args.tpe, out=out, study_name=f"paper-{args.tpe_task}-{args.split}",
                      workers=args.workers, executor=args.executor, address=args.ray_address, n_classes=n_cls,
                      sample_rate=data.sample_rate, task=args.tpe_task, level=args.level, channels=args.channels,
                      max_epochs=args.max_epochs, seed=args.seed)
        log(f"TPE best {tpe['best_params']} (val loss {tpe['best_value']:.4f}, {tpe['trials']} trials, "
            f"{tpe['workers']} at once, {tpe['seconds']:.0f} s)")

    if args.split == "recording":
        args.splits = len(set(groups))
    elif args.split == "take" and test_takes is None:
        args.splits = len(set(data.takes))
    try:  # every split's generator from (seed, split index): a split is the same whoever runs it
        splits = [make_split(data, args.split, np.random.default_rng([args.seed, s]), fold=s, test_takes=test_takes)
                  for s in range(args.splits)]
    except ValueError as e:
        raise ValueError(f"{args.data}: {e}") from None
    sizes = [{"train": len(tr), "val": len(va), "test": len(te)} for tr, va, te in splits]
    log(f"split sizes: {sizes[0]['train']} train, {sizes[0]['val']} validation, {sizes[0]['test']} test clips")
    shared = SplitData(tasks, f_mat, f_wgt, mat_y, w_y, n_cls, init, args.max_epochs, args.seed,
                       NOISE_GAINS if args.noise_sweep else (0.0,), clips if args.noise_sweep else None, fs_mat, fs_wgt)
    bar = tqdm(total=args.splits, desc="splits", unit="split", disable=args.quiet)
    in_process = args.executor == "local" and args.workers <= 1  # only then can a split show its epochs here
    jobs = [(shared, s, *split, bar.set_postfix_str if in_process else None) for s, split in enumerate(splits)]
    conf_counts = np.zeros((n_cls, n_cls))
    acc, mae, gmae, base, seconds = [], [], [], [], []
    per_class: dict[str, list[float]] = {m: [] for m in labels}
    per_mat_mae: dict[str, list[float]] = {m: [] for m in labels}
    noise = {g: {"accuracy": [], "mae": []} for g in NOISE_GAINS}
    runs = ordered_map(run_split, jobs, workers=args.workers, executor=args.executor, address=args.ray_address)
    for s, ((tr, va, te), r) in enumerate(zip(splits, runs, strict=True)):
        bar.update()
        if len(va) == 0:
            log(f"split {s}: no hand-over left for validation; early stopping watched the training clips")
        if s == 0 and args.save_material and r["material_net"] is not None:
            save_checkpoint(out / "material_net.pt", r["material_net"], fs_mat, labels,
                            data_sha256=data.manifest_sha256, sim=recorded_sim_version(data.info),
                            metrics={"split_sizes": sizes[0]})
        seconds.append(r["seconds"])
        for g, (a, m) in r["noise"].items():
            noise[g]["accuracy"].append(a)
            noise[g]["mae"].append(m)
        acc.append(r["noise"][0.0][0])
        mae.append(r["noise"][0.0][1])
        pred, pw = r["pred"], r["pred_weight"]
        wtr, wte = (np.array([i for i in ix if np.isfinite(w_y[i])], dtype=int) for ix in (tr, te))
        if pred is not None:
            np.add.at(conf_counts, (mat_y[te], pred), 1)
            for k, name in enumerate(labels):
                sel = mat_y[te] == k
                per_class[name].append(float((pred[sel] == k).mean()) if sel.any() else float("nan"))
        if pw is not None:
            gmae.append(group_mae(pw, w_y[wte], groups[wte]))
            base.append(float(np.abs(w_y[wte] - w_y[wtr].mean()).mean()))
            for k, name in enumerate(labels):
                sel = mat_y[wte] == k
                per_mat_mae[name].append(float(np.abs(pw[sel] - w_y[wte][sel]).mean()) if sel.any() else float("nan"))
        figures = [f"accuracy {acc[-1]:.3f}"] if pred is not None else []
        figures += [f"{target.name} MAE {mae[-1]:.3g} {target.unit}"] if pw is not None else []
        log(f"split {s + 1}/{args.splits}: {', '.join(figures)} ({seconds[-1]:.0f} s)")
    bar.close()

    present = [k for k in range(n_cls) if (mat_y == k).any()]  # tables and plot show the materials in the data
    results = {
        "data": str(args.data), "manifest_sha256": data.manifest_sha256, "clips": len(clips), "split": args.split,
        "splits": args.splits, "test_takes": test_takes, "tasks": list(tasks), "split_sizes": sizes[0],
        "split_sizes_per_split": sizes, "labels": list(labels), "target": target.to_dict(),
        "max_epochs": args.max_epochs, "init": None if args.init is None else str(args.init),
        "features": {"material": fs_mat.to_dict(), "weight": fs_wgt.to_dict()},
        "seconds_per_split": _summary(seconds), "tpe": tpe, "material": None, "weight": None,
    }
    if "material" in tasks:
        conf = conf_counts / np.maximum(conf_counts.sum(1, keepdims=True), 1)
        results["material"] = {
            "accuracy": _summary(acc)["mean"], "accuracy_ci95": t_interval(acc), "accuracy_per_split": acc,
            "per_class_accuracy": {m: _summary(v)["mean"] for m, v in per_class.items()},
            "per_class_accuracy_ci95": {m: t_interval(v) for m, v in per_class.items()},
            "confusion": conf.tolist(), "confusion_counts": conf_counts.astype(int).tolist()}
        _write_table(out / "table1_confusion", ["true \\ predicted", *[labels[j] for j in present]],
                     [[labels[i], *[float(conf[i, j]) for j in present]] for i in present],
                     f"Table I: material confusion, rows true (accuracy {results['material']['accuracy']:.3f})")
        _plot_confusion(out / "confusion.png", conf[np.ix_(present, present)], tuple(labels[k] for k in present),
                        results["material"]["accuracy"])
    if "weight" in tasks:
        weight = {"unit": target.unit, "name": target.name, "mae": _summary(mae)["mean"], "mae_ci95": t_interval(mae),
                  "mae_per_split": mae, "group_mae": _summary(gmae)["mean"], "group_mae_ci95": t_interval(gmae),
                  "group_mae_per_split": gmae, "baseline_mae": _summary(base)["mean"],
                  "baseline_mae_ci95": t_interval(base),
                  "per_material_mae": {m: _summary(v)["mean"] for m, v in per_mat_mae.items()}}
        if target.unit == GRAMS.unit:
            weight |= {"mae_g": weight["mae"], "mae_g_ci95": weight["mae_ci95"], "mae_g_per_split": mae,
                       "baseline_mae_g": weight["baseline_mae"], "baseline_mae_g_ci95": weight["baseline_mae_ci95"],
                       "per_material_mae_g": weight["per_material_mae"]}
        results["weight"] = weight
        values = {m: sorted({c.weight_g for c in clips if labels[c.material] == m and np.isfinite(c.weight_g)})
                  for m in labels}
        unit = target.unit
        _write_table(out / "table2_weight", ["material", f"{target.name}_{unit}", f"mae_{unit}"],
                     [[m, " / ".join(f"{w:g}" for w in values[m]), weight["per_material_mae"][m]]
                      for m in (labels[k] for k in present)]
                     + [["all", "", weight["mae"]], ["all, per recording", "", weight["group_mae"]],
                        ["guess the mean", "", weight["baseline_mae"]]],
                     f"Table II: {target.name} regression, mean absolute error per material ({unit})")
    if args.noise_sweep:
        results["noise_sweep"] = {str(g): {"accuracy": _summary(v["accuracy"]), "mae": _summary(v["mae"])}
                                  for g, v in noise.items()}
        rows = [[g, results["noise_sweep"][str(g)]["accuracy"]["mean"], results["noise_sweep"][str(g)]["mae"]["mean"]]
                for g in NOISE_GAINS]
        _write_table(out / "noise_sweep", ["noise_gain", "accuracy", f"{target.name}_mae_{target.unit}"], rows,
                     f"Accuracy and {target.name} MAE against the external noise gain g")
        _plot_noise(out / "noise_sweep.png", [r[0] for r in rows],
                    [np.nan if r[1] is None else r[1] for r in rows],
                    [np.nan if r[2] is None else r[2] for r in rows], target)
    (out / "results.json").write_text(json.dumps(_finite(results), indent=2, allow_nan=False) + "\n")
    summary = [f"accuracy {results['material']['accuracy']:.3f}"] if results["material"] else []
    if results["weight"]:
        summary.append(f"{target.name} MAE {results['weight']['mae']:.3g} {target.unit} per clip, "
                       f"{results['weight']['group_mae']:.3g} per recording (guess the mean: "
                       f"{results['weight']['baseline_mae']:.3g})")
    log(f"{'; '.join(summary)}; written to {out}")
    return results


if __name__ == "__main__":
    main()
