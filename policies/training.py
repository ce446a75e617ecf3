"""``python train_agent.py``: train a shaking policy on NicoShake-v0 with Stable-Baselines3.

Defaults need nothing but the repository: PPO with ``hyperparams/ppo.yml``, the shipped sensing core, and
a replay dataset that the job records from the simulator on first use (grid protocol, seed
:data:`AGENT_DATA_SEED`). The data stay apart: the sensing core was trained on clips of seed
:data:`SENSING_DATA_SEED`, the agent trains on seed 2, and ``evaluate.py`` benchmarks on seed
:data:`BENCHMARK_DATA_SEED`.

Writes to ``--out``: ``model.zip``, ``best_model.zip`` (by the eval callback), ``config.json`` (the exact
configuration), ``learning_curve.png``, ``checkpoints/`` and TensorBoard logs in ``tb/``.
"""

from __future__ import annotations

import argparse
import ast
import json
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
SENSING_DATA_SEED = 1  # data/sensing-train, see classifiers/train_default.py
AGENT_DATA_SEED = 2
BENCHMARK_DATA_SEED = 3
AGENT_DATA = REPO / "data" / "agent-train"
# 3 hand-overs (1620 clips) let PPO memorise the training clips' beliefs: 0.95 accuracy on them, 0.90 on the
# benchmark's. 5 hand-overs (2700 clips) close the gap (measured: 0.937 on the benchmark at 1.53 shakes).
AGENT_HANDOVERS = 5
HYPERPARAMS = REPO / "hyperparams"

__all__ = ["AGENT_DATA", "ensure_dataset", "main", "train"]


def ensure_dataset(path: Path, seed: int, *, handovers: int, workers: int = 2) -> Path:
    """Record the grid-protocol dataset ``path`` from the simulator unless it is complete already.

    The recorder runs in a child process, so the process that trains or benchmarks on the replayed clips never
    loads the simulator (MuJoCo and the synthesis, about 70 MiB of its 1.5 GiB budget).
    """
    import multiprocessing

    from nico_shake_env.record import record

    child = multiprocessing.get_context("spawn").Process(
        target=record, args=(path,), kwargs={"protocol": "grid", "shakes": 18, "handovers": handovers, "seed": seed,
                                             "workers": workers}, name="nico-shake-recorder")
    child.start()
    child.join()
    if child.exitcode != 0:
        raise RuntimeError(f"recording {path} failed (exit code {child.exitcode}); the recorder's error is above")
    return Path(path)


def _hyperparams(algo: str) -> dict:
    """rl-zoo3-style hyperparameters from ``hyperparams/<algo>.yml``; PPO's for the PPO variants; else none."""
    path = HYPERPARAMS / f"{algo.replace('-', '_')}.yml"
    if not path.is_file() and algo in ("recurrent-ppo", "maskable-ppo"):
        path = HYPERPARAMS / "ppo.yml"
    return dict(yaml.safe_load(path.read_text())["NicoShake-v0"]) if path.is_file() else {}


def _schedule(value):
    """rl-zoo3's ``lin_3e-4``: a linear schedule from 3e-4 to 0."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress: progress * start
    return value


ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "env_kwargs", "normalize")  # rl-zoo3's, not the algorithm's


def _expression(value):
    """rl-zoo3 writes dicts as Python expressions (``"dict(net_arch=[64])"``): evaluated with dict() only."""
    return eval(value, {"__builtins__": {}, "dict": dict}) if isinstance(value, str) else value


def _algo_kwargs(algo: str, params: dict) -> dict:
    """The algorithm's keyword arguments from rl-zoo3 hyperparameters; a key it does not take is an error."""
    import inspect

    from .learned import algo_class

    accepted = set(inspect.signature(algo_class(algo)).parameters) - {"policy", "env", "seed"}
    if unknown := sorted(set(params) - accepted - set(ZOO_KEYS)):
        raise ValueError(f"hyperparameters {unknown} are not arguments of {algo} (nor rl-zoo3's {list(ZOO_KEYS)})")
    kwargs = {k: _schedule(v) for k, v in params.items() if k in accepted}
    if "policy_kwargs" in kwargs:
        kwargs["policy_kwargs"] = _expression(kwargs["policy_kwargs"])
    return kwargs


def _normalize_kwargs(params: dict) -> dict | None:
    """rl-zoo3's ``normalize``: ``true`` or a dict of VecNormalize arguments; None when absent or false."""
    value = _expression(params.get("normalize", False))
    if value is False:
        return None
    return {} if value is True else dict(value)


def _eval_callback(eval_env, out: Path, eval_freq: int, episodes: int):
    from stable_baselines3.common.callbacks import EvalCallback

    class ShakeEvalCallback(EvalCallback):
        """SB3's EvalCallback; also logs accuracy (``is_success``) and mean shakes per episode."""

        def _log_success_callback(self, locals_, globals_):
            super()._log_success_callback(locals_, globals_)
            if locals_["done"]:
                self._shakes.append(locals_["info"]["shakes"])

        def _on_step(self) -> bool:
            self._shakes = []
            evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
            keep_going = super()._on_step()
            if evaluating and self._shakes:
                self.logger.record("eval/mean_shakes", float(np.mean(self._shakes)))
                self.curve.append((self.num_timesteps, float(np.mean(self._is_success_buffer)),
                                   float(np.mean(self._shakes)), float(self.last_mean_reward)))
            return keep_going

    callback = ShakeEvalCallback(eval_env, n_eval_episodes=episodes, eval_freq=eval_freq,
                                 best_model_save_path=str(out), log_path=str(out), deterministic=True)
    callback.curve = []
    return callback


def _plot_curve(curve: list, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, accuracy, shakes, reward = (np.array(c) for c in zip(*curve, strict=True))
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2))
    for ax, values, label in zip(axes, (reward, accuracy, shakes), ("mean return", "accuracy", "mean shakes"),
                                 strict=True):
        ax.plot(steps, values, marker="o")
        ax.set_xlabel("timesteps")
        ax.set_title(label)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def train(
    *,
    algo: str = "ppo",
    timesteps: int | None = None,
    n_envs: int | None = None,
    seed: int = 0,
    backend: str = "replay",
    dataset: str | Path | None = None,
    out: str | Path = "runs/agent",
    env_kwargs: dict | None = None,
    hyperparams: dict | None = None,
    eval_freq: int = 10_000,
    eval_episodes: int = 60,
    progress_bar: bool = True,
) -> Path:
    """Train and save a model; returns the path of ``model.zip``. ``hyperparams`` override the yml's."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    import nico_shake_env  # noqa: F401  (registers NicoShake-v0)

    from .learned import algo_class

    torch.set_num_threads(1)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = {**_hyperparams(algo), **(hyperparams or {})}
    algo_kwargs = _algo_kwargs(algo, params)  # an unknown hyperparameter fails now, before any data is recorded
    yml_kwargs = params.pop("env_kwargs", None) or {}
    kwargs = {**yml_kwargs, **(env_kwargs or {}), "backend": backend}
    if backend == "replay":
        # a folder named on the command line is relative to where you are, one in the hyperparameters file to
        # the repository (as rl-zoo3 runs from it)
        named = dataset or (env_kwargs or {}).get("dataset")
        data = Path(named).resolve() if named else REPO / yml_kwargs.get("dataset", AGENT_DATA)
        if data == AGENT_DATA:  # the default data: recorded on first use, resumed if interrupted
            ensure_dataset(data, AGENT_DATA_SEED, handovers=AGENT_HANDOVERS)
        kwargs["dataset"] = str(data)
    else:
        kwargs.pop("dataset", None)
    robot = backend == "nico"
    if robot and (n_envs or 1) != 1:
        raise ValueError("the real robot is one env: train with --n-envs 1 (and no separate evaluation env)")
    n_envs = 1 if robot else n_envs or int(params.get("n_envs", 4))
    timesteps = timesteps or int(float(params.get("n_timesteps", 2e5)))
    policy = "MlpLstmPolicy" if algo == "recurrent-ppo" else params.get("policy", "MlpPolicy")
    vec_cls = SubprocVecEnv if backend == "sim" else DummyVecEnv  # sim is slow: one process per env
    env = make_vec_env("NicoShake-v0", n_envs=n_envs, seed=seed, env_kwargs=kwargs, vec_env_cls=vec_cls)
    normalize = _normalize_kwargs(params)
    if normalize is not None:
        env = VecNormalize(env, gamma=params.get("gamma", 0.99), **normalize)
    model = algo_class(algo)(policy, env, seed=seed, device="cpu",
                             tensorboard_log=str(out / "tb"), verbose=0, **algo_kwargs)
    callbacks = [CheckpointCallback(max(50_000 // n_envs, 1), str(out / "checkpoints"), name_prefix="model")]
    evaluation = None
    if not robot:  # evaluating on the robot would need a second robot
        eval_env = make_vec_env("NicoShake-v0", n_envs=1, seed=seed + 10_000, env_kwargs=kwargs)
        if normalize is not None:  # statistics synced from the training env by EvalCallback
            eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
        evaluation = _eval_callback(eval_env, out, max(eval_freq // n_envs, 1), eval_episodes)
        callbacks.append(evaluation)
    start = time.perf_counter()
    model.learn(total_timesteps=timesteps, callback=CallbackList(callbacks), progress_bar=progress_bar)
    seconds = time.perf_counter() - start
    path = out / "model.zip"
    model.save(path)
    if normalize is not None:
        env.save(str(out / "vecnormalize.pkl"))  # LearnedPolicy applies it
    config = {"algo": algo, "timesteps": timesteps, "n_envs": n_envs, "seed": seed, "env_id": "NicoShake-v0",
              "env_kwargs": kwargs, "policy": policy, "hyperparams": params,
              "train_seconds": seconds, "data_seeds": {"sensing": SENSING_DATA_SEED, "agent": AGENT_DATA_SEED,
                                                       "benchmark": BENCHMARK_DATA_SEED},
              "eval_curve": evaluation.curve if evaluation else []}
    (out / "config.json").write_text(json.dumps(config, indent=2) + "\n")
    if evaluation and evaluation.curve:
        _plot_curve(evaluation.curve, out / "learning_curve.png")
    env.close()
    if evaluation:
        evaluation.eval_env.close()
    print(f"trained {algo} for {timesteps} steps in {seconds:.0f} s; model in {path}")
    return path


def _parse_pairs(items: list[str]) -> dict:
    """``key=value`` pairs; values are Python literals where they parse, strings otherwise."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"--env-kwargs and --hyperparams take key=value pairs, got {item!r}")
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            out[key] = value
    return out


def main(argv: list[str] | None = None) -> Path:
    from .learned import ALGOS

    parser = argparse.ArgumentParser(prog="train_agent.py", description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="ppo", choices=ALGOS)
    parser.add_argument("--timesteps", type=int, default=None, help="default: n_timesteps of the hyperparams")
    parser.add_argument("--n-envs", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--backend", default="replay", choices=("replay", "sim", "nico"))
    parser.add_argument("--dataset", type=Path, default=None, help="replay dataset (default: recorded on first use)")
    parser.add_argument("--out", type=Path, default=Path("runs/agent"))
    parser.add_argument("--eval-freq", type=int, default=10_000)
    parser.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--hyperparams", nargs="*", default=[], metavar="KEY=VALUE",
                        help="override hyperparams/<algo>.yml, e.g. n_steps=512 normalize=True")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    return train(algo=args.algo, timesteps=args.timesteps, n_envs=args.n_envs, seed=args.seed, backend=args.backend,
                 dataset=args.dataset, out=args.out, env_kwargs=_parse_pairs(args.env_kwargs),
                 hyperparams=_parse_pairs(args.hyperparams),
                 eval_freq=args.eval_freq, progress_bar=not args.no_progress)
