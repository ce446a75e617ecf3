"""The paper's experiments: ``python -m classifiers.paper --data DIR --out DIR [--splits 15] [...]``.

Per split: the material network (GRU 491 -> GRU 99, 21 MFCC) and the weight network (LSTM 376 -> LSTM 69,
27 MFCC) are trained on the training clips with batch 16 and early stopping (validation loss, patience 2) and
tested on the held-out clips. The paper's split is 1000 training and 80 test clips of its 1080; a smaller
dataset keeps those proportions. The early-stopping validation clips are carved out of the training side
(as many as the test side holds), so the test clips never steer training. ``--split handover`` holds out
whole hand-overs (one per capsule first, never a capsule's last) instead of random clips.

Writes to ``--out``: ``results.json`` (accuracy and weight MAE per split with 95% intervals, per class and
per material; the confusion matrix over all splits as row shares and as test-clip counts),
``table1_confusion.{md,csv}``, ``table2_weight.{md,csv}``, ``confusion.png``; with ``--noise-sweep`` also
``noise_sweep.{md,csv,png}`` (test clips mixed with external noise at gain g = 0 ... 0.3 as the paper's
Fig. 4); with ``--tpe N`` an Optuna TPE search over the paper's space, resumable from ``tpe.sqlite3``,
written to ``tpe.json``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from pathlib import Path

import numpy as np
import torch

from .clips import featurize
from .data import LoadedData, load_clips
from .features import FeatureSettings
from .splits import split_by_handover
from .train_paper import predict_paper, train_paper

__all__ = ["NOISE_GAINS", "main", "make_split", "split_sizes"]

NOISE_GAINS = tuple(round(0.05 * i, 2) for i in range(7))  # 0 ... 0.3
PAPER_TOTAL, PAPER_TRAIN, PAPER_TEST = 1080, 1000, 80


def split_sizes(n: int) -> tuple[int, int]:
    """(train, test) clips: 1000/80 from 1080 or more clips, the same proportions below."""
    if n >= PAPER_TOTAL:
        return PAPER_TRAIN, PAPER_TEST
    test = max(1, round(n * PAPER_TEST / PAPER_TOTAL))
    return n - test, test


def make_split(data: LoadedData, mode: str, rng: np.random.Generator, fold: int = 0
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices (train, val, test). ``mode``: "random" clips, "handover" (whole groups, one per capsule first,
    by :func:`~classifiers.splits.split_by_handover`), or "recording" (leave one group out: fold ``fold`` tests
    group ``fold``, one random other group validates)."""
    n = len(data.clips)
    groups = np.array([c.group for c in data.clips])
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
        raise ValueError(f"split must be 'random', 'handover' or 'recording', got {mode!r}")
    capsules = np.asarray(data.capsules)
    rest, test = split_by_handover(groups, capsules, rng, n_test)
    train, val = split_by_handover(groups[rest], capsules[rest], rng, n_test)
    return rest[train], rest[val], test


def _ci95(values: list[float]) -> list[float | None]:
    """Student-t 95% interval of the mean over splits ([None, None] for fewer than 2)."""
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if len(v) < 2:
        return [None, None]
    from scipy.stats import t

    half = float(t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))
    return [float(v.mean() - half), float(v.mean() + half)]


def _summary(values: list[float]) -> dict:
    v = [float(x) for x in values]
    finite = [x for x in v if np.isfinite(x)]
    return {"mean": float(np.mean(finite)) if finite else None, "ci95": _ci95(v), "per_split": v}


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


def _plot_noise(path: Path, gains, acc, mae) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.plot(gains, acc, "o-", color="tab:blue", label="material accuracy")
    ax.set_xlabel("noise gain g")
    ax.set_ylabel("accuracy", color="tab:blue")
    ax.set_ylim(0, 1.02)
    ax2 = ax.twinx()
    ax2.plot(gains, mae, "s--", color="tab:red", label="weight MAE")
    ax2.set_ylabel("weight MAE (g)", color="tab:red")
    ax.set_title("noise robustness (as the paper's Fig. 4)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _run_tpe(args, data: LoadedData, out: Path, log) -> dict:
    import optuna

    rng = np.random.default_rng(args.seed)
    tr, va, _ = make_split(data, args.split, rng)
    cache: dict = {}

    def objective(trial) -> float:
        cell = trial.suggest_categorical("cell", ["gru", "lstm", "rnn"])
        h1 = trial.suggest_int("hidden1", 300, 700)
        h2 = trial.suggest_int("hidden2", 50, 100)
        n_mfcc = trial.suggest_int("n_mfcc", 13, 40)
        window = trial.suggest_categorical("window_s", [0.02, 0.025, 0.03, 0.04, 0.05])
        fs = FeatureSettings(sample_rate=data.sample_rate, window_s=window, hop_s=window / 2, n_mfcc=n_mfcc,
                             level=args.level, channels=args.channels)
        if fs not in cache:
            cache.clear()
            cache[fs] = featurize(data.clips, fs)
        feats = cache[fs]
        task = args.tpe_task
        y = [c.material if task == "material" else c.weight_g for c in data.clips]
        use_tr = [i for i in tr if task == "material" or np.isfinite(y[i])]
        use_va = [i for i in va if task == "material" or np.isfinite(y[i])]
        model, hist = train_paper([feats[i] for i in use_tr], [y[i] for i in use_tr], [feats[i] for i in use_va],
                                  [y[i] for i in use_va], task=task, hidden=(h1, h2), cell=cell,
                                  n_classes=len(data.labels), max_epochs=args.max_epochs, seed=args.seed)
        return min(h["val_loss"] for h in hist)

    storage = f"sqlite:///{(out / 'tpe.sqlite3').resolve()}"
    study = optuna.create_study(study_name=f"paper-{args.tpe_task}-{args.split}", storage=storage,
                                load_if_exists=True, direction="minimize",
                                sampler=optuna.samplers.TPESampler(seed=args.seed))
    done = len([t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE])
    if args.tpe - done > 0:
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        study.optimize(objective, n_trials=args.tpe - done)
    best = {"task": args.tpe_task, "trials": len(study.trials), "best_value": study.best_value,
            "best_params": study.best_params, "storage": storage}
    (out / "tpe.json").write_text(json.dumps(best, indent=2) + "\n")
    log(f"TPE best {best['best_params']} (val loss {best['best_value']:.4f}, {best['trials']} trials)")
    return best


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(prog="python -m classifiers.paper", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="dataset folder (nico_shake_env.dataset)")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--splits", type=int, default=15)
    ap.add_argument("--split", choices=("random", "handover", "recording"), default="random",
                    help="recording: leave one recording (group) out, one split per group, --splits ignored")
    ap.add_argument("--noise-sweep", action="store_true")
    ap.add_argument("--tpe", type=int, default=0, metavar="N", help="TPE trials (resumable; 0: no search)")
    ap.add_argument("--tpe-task", choices=("material", "weight"), default="material")
    ap.add_argument("--max-epochs", type=int, default=50)
    ap.add_argument("--level", action="store_true", help="append the pre-normalisation level channel")
    ap.add_argument("--channels", choices=("mix", "both"), default="mix")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    log = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    data = load_clips(args.data)
    labels, clips = data.labels, data.clips
    n_cls = len(labels)
    fs_mat = FeatureSettings(sample_rate=data.sample_rate, n_mfcc=21, level=args.level, channels=args.channels)
    fs_wgt = fs_mat.replace(n_mfcc=27)
    log(f"{len(clips)} clips, {n_cls} materials; features ...")
    f_mat, f_wgt = featurize(clips, fs_mat), featurize(clips, fs_wgt)
    mat_y = np.array([c.material for c in clips])
    w_y = np.array([c.weight_g for c in clips], dtype=float)
    tpe = _run_tpe(args, data, out, log) if args.tpe else None

    rng = np.random.default_rng(args.seed)
    conf_counts = np.zeros((n_cls, n_cls))
    acc, mae, base, seconds = [], [], [], []
    per_class: dict[str, list[float]] = {m: [] for m in labels}
    per_mat_mae: dict[str, list[float]] = {m: [] for m in labels}
    noise = {g: {"accuracy": [], "mae_g": []} for g in NOISE_GAINS}
    sizes = None
    if args.split == "recording":
        args.splits = len({c.group for c in clips})
    for s in range(args.splits):
        t0 = time.perf_counter()
        tr, va, te = make_split(data, args.split, rng, fold=s)
        sizes = {"train": len(tr), "val": len(va), "test": len(te)}
        if len(va) == 0:
            log(f"split {s}: no hand-over left for validation; early stopping watches the training clips")
            va = tr
        mat_model, _ = train_paper([f_mat[i] for i in tr], mat_y[tr], [f_mat[i] for i in va], mat_y[va],
                                   task="material", n_classes=n_cls, max_epochs=args.max_epochs, seed=args.seed + s)
        wtr, wva, wte = (np.array([i for i in ix if np.isfinite(w_y[i])], dtype=int) for ix in (tr, va, te))
        w_model = None
        if len(wtr) and len(wva):
            w_model, _ = train_paper([f_wgt[i] for i in wtr], w_y[wtr], [f_wgt[i] for i in wva], w_y[wva],
                                     task="weight", max_epochs=args.max_epochs, seed=args.seed + s)
        seconds.append(time.perf_counter() - t0)
        for g in NOISE_GAINS if args.noise_sweep else (0.0,):
            test_clips = _mixed(clips, te, g, seed=args.seed * 1000 + s)
            pm = predict_paper(mat_model, featurize(test_clips, fs_mat) if g else [f_mat[i] for i in te])
            pred = pm.argmax(1)
            a = float((pred == mat_y[te]).mean())
            m = float("nan")
            if w_model is not None and len(wte):
                sel = np.isfinite(w_y[te])
                test_w = [c for c, k in zip(test_clips, sel, strict=True) if k]
                pw = predict_paper(w_model, featurize(test_w, fs_wgt) if g else [f_wgt[i] for i in wte])
                m = float(np.abs(pw - w_y[wte]).mean())
            noise[g]["accuracy"].append(a)
            noise[g]["mae_g"].append(m)
            if g == 0.0:
                acc.append(a)
                mae.append(m)
                np.add.at(conf_counts, (mat_y[te], pred), 1)
                for k, name in enumerate(labels):
                    sel = mat_y[te] == k
                    per_class[name].append(float((pred[sel] == k).mean()) if sel.any() else float("nan"))
                if w_model is not None and len(wte):
                    base.append(float(np.abs(w_y[wte] - w_y[wtr].mean()).mean()))
                    for k, name in enumerate(labels):
                        sel = mat_y[wte] == k
                        per_mat_mae[name].append(float(np.abs(pw[sel] - w_y[wte][sel]).mean()) if sel.any()
                                                 else float("nan"))
        log(f"split {s + 1}/{args.splits}: accuracy {acc[-1]:.3f}, weight MAE {mae[-1]:.2f} g "
            f"({seconds[-1]:.0f} s)")

    conf = conf_counts / np.maximum(conf_counts.sum(1, keepdims=True), 1)
    present = [k for k in range(n_cls) if (mat_y == k).any()]  # tables and plot show the materials in the data
    results = {
        "data": str(args.data), "manifest_sha256": data.manifest_sha256, "clips": len(clips), "split": args.split,
        "splits": args.splits, "split_sizes": sizes, "labels": list(labels), "max_epochs": args.max_epochs,
        "features": {"material": fs_mat.to_dict(), "weight": fs_wgt.to_dict()},
        "material": {"accuracy": _summary(acc)["mean"], "accuracy_ci95": _ci95(acc), "accuracy_per_split": acc,
                     "per_class_accuracy": {m: _summary(v)["mean"] for m, v in per_class.items()},
                     "confusion": conf.tolist(), "confusion_counts": conf_counts.astype(int).tolist()},
        "weight": {"mae_g": _summary(mae)["mean"], "mae_g_ci95": _ci95(mae), "mae_g_per_split": mae,
                   "baseline_mae_g": _summary(base)["mean"], "baseline_mae_g_ci95": _ci95(base),
                   "per_material_mae_g": {m: _summary(v)["mean"] for m, v in per_mat_mae.items()}},
        "seconds_per_split": _summary(seconds),
        "tpe": tpe,
    }
    if args.noise_sweep:
        results["noise_sweep"] = {str(g): {"accuracy": _summary(v["accuracy"]), "mae_g": _summary(v["mae_g"])}
                                  for g, v in noise.items()}
        rows = [[g, results["noise_sweep"][str(g)]["accuracy"]["mean"], results["noise_sweep"][str(g)]["mae_g"]["mean"]]
                for g in NOISE_GAINS]
        _write_table(out / "noise_sweep", ["noise_gain", "accuracy", "weight_mae_g"], rows,
                     "Accuracy and weight MAE against the external noise gain g")
        _plot_noise(out / "noise_sweep.png", [r[0] for r in rows], [r[1] for r in rows],
                    [np.nan if r[2] is None else r[2] for r in rows])
    _write_table(out / "table1_confusion", ["true \\ predicted", *[labels[j] for j in present]],
                 [[labels[i], *[float(conf[i, j]) for j in present]] for i in present],
                 f"Table I: material confusion, rows true (accuracy {results['material']['accuracy']:.3f})")
    weights = {m: sorted({c.weight_g for c in clips if labels[c.material] == m and np.isfinite(c.weight_g)})
               for m in labels}
    _write_table(out / "table2_weight", ["material", "weights_g", "mae_g"],
                 [[m, " / ".join(f"{w:.1f}" for w in weights[m]), results["weight"]["per_material_mae_g"][m]]
                  for m in (labels[k] for k in present)] + [["all", "", results["weight"]["mae_g"]],
                                      ["guess the mean", "", results["weight"]["baseline_mae_g"]]],
                 "Table II: weight regression, mean absolute error per material (grams)")
    _plot_confusion(out / "confusion.png", conf[np.ix_(present, present)], tuple(labels[k] for k in present),
                    results["material"]["accuracy"])
    (out / "results.json").write_text(json.dumps(_finite(results), indent=2, allow_nan=False) + "\n")
    log(f"accuracy {results['material']['accuracy']:.3f}, weight MAE {results['weight']['mae_g']}, "
        f"baseline {results['weight']['baseline_mae_g']}; written to {out}")
    return results


if __name__ == "__main__":
    main()
