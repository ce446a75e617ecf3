"""``python -m nico_shake_env.jobs.search``: Optuna's TPE over an algorithm's hyperparameters, each trial scored on
validation data.

    python -m nico_shake_env.jobs.search --algo dqn --trials 8 --timesteps 50000 --confirm 2 --confirm-seeds 2
                                         [--validation-data DIR,...] [--agent-data DIR] [--workers 2]
                                         [--conf-file YML] [--out runs/search-dqn]

Each trial trains one agent on the agent's data (the canonical agent-train data unless ``--agent-data``; the yml's
hyperparameters with the trial's values, its seed the trial's number) and scores it by its mean return at the
task's cost on every hand-over of the validation datasets (the canonical validation data unless told), 4 episodes
each: hand-overs neither the agent nor the sensing core heard, as on a benchmark, but not the benchmark's. The sampler's
first half of the trials are random, the rest TPE's. The leaderboard's budget is the command above.

One agent's score is noisy (agents of one configuration differ by about 0.012 in mean return from seed to seed),
and the best of many trials is the luckiest as much as the best: so the ``--confirm`` best trials are trained again
with ``--confirm-seeds`` new seeds each (the same seeds for every one, so they are compared on paired seeds), and
the configuration whose new agents score best on average wins; the trial's own score, which chose it, is not part
of that average.

``W`` workers run trials at once on one Optuna journal file, ``OUT/search.journal`` (resumable), as
:mod:`classifiers.tpe` does; with ``W > 1`` the search is not reproducible trial for trial. Writes
``OUT/search.json`` (every trial's values and score, the confirmations and the best), ``OUT/best.yml`` (the yml's
entry with the best configuration's values, for ``--conf-file``), each trial's agent in ``OUT/trials/<number>/`` and
its confirmation agents in ``OUT/trials/<number>/seed<seed>/``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from classifiers.tpe import journal_storage, optimize_shared

from ..cli import ArgumentParser, refuses_bad_input
from ..envs import embeddings
from ..evaluation.play import learned_rows
from ..parallel import ordered_map
from .cli import parse_pairs
from .data import TASK_COST, data_path, data_sensing
from .zoo import CONF_FILES, ENV_ID, conf_file, read_hyperparams

__all__ = ["SearchJob", "main", "run_search_worker", "suggest"]

NET_ARCHS = ("dict(net_arch=[32, 32])", "dict(net_arch=[64, 64])", "dict(net_arch=[128, 128])")
QR_ARCHS = tuple(a.replace(")", ", n_quantiles=10)") for a in NET_ARCHS)  # rl-zoo3's 10: QR-DQN's 200 is 10x slower
LSTM_ARCHS = ("dict(lstm_hidden_size=32)", "dict(lstm_hidden_size=64)", "dict(lstm_hidden_size=128)")


def suggest(trial, algo: str = "ppo") -> dict:
    """The trial's hyperparameters of ``algo``, in rl-zoo3's notation (``lin_`` schedules, ``policy_kwargs`` as
    text), over ranges like rl-zoo3's own samplers' (``rl_zoo3.hyperparams_opt``), kept about as costly to train as
    ``hyperparams/ppo.yml`` (at most 10 epochs, 128 units), so that what wins fits in the main job's time."""
    lr = trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True)
    gamma = trial.suggest_categorical("gamma", [0.9, 0.95, 0.99, 1.0])
    if algo in ("dqn", "qrdqn"):
        return {
            "learning_rate": float(f"{lr:.3g}"), "gamma": gamma,
            "batch_size": trial.suggest_categorical("batch_size", [32, 64, 128]),
            "buffer_size": trial.suggest_categorical("buffer_size", [10_000, 50_000, 100_000]),
            "learning_starts": trial.suggest_categorical("learning_starts", [500, 2000, 5000]),
            "train_freq": trial.suggest_categorical("train_freq", [1, 4, 8]),
            "target_update_interval": trial.suggest_categorical("target_update_interval", [500, 1000, 5000]),
            "exploration_fraction": trial.suggest_float("exploration_fraction", 0.05, 0.5),
            "exploration_final_eps": trial.suggest_categorical("exploration_final_eps", [0.01, 0.05, 0.1]),
            "policy_kwargs": trial.suggest_categorical("policy_kwargs", QR_ARCHS if algo == "qrdqn" else NET_ARCHS),
        }
    common = {
        "learning_rate": f"lin_{lr:.3g}", "gamma": gamma,
        "ent_coef": trial.suggest_float("ent_coef", 1e-4, 0.05, log=True),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.8, 0.9, 0.95, 1.0]),
        "policy_kwargs": trial.suggest_categorical("policy_kwargs",
                                                   LSTM_ARCHS if algo == "recurrent-ppo" else NET_ARCHS),
    }
    if algo == "a2c":
        return {**common, "n_steps": trial.suggest_categorical("n_steps", [5, 8, 16, 32]),
                "vf_coef": trial.suggest_float("vf_coef", 0.2, 1.0)}
    return {**common,  # PPO and its recurrent and maskable variants
            "n_steps": trial.suggest_categorical("n_steps", [128, 256, 512]),
            "batch_size": trial.suggest_categorical("batch_size", [64, 128, 256]),  # divides n_steps x 4 envs
            "n_epochs": trial.suggest_categorical("n_epochs", [3, 5, 10]),
            "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3])}


@dataclass(frozen=True)
class SearchJob:
    """One worker's share of a search: the algorithm, where the agents train and are scored, and the shared study."""

    algo: str
    task: str  # the env id trained and scored
    agent_data: str
    validation: tuple[str, ...]
    conf: str | None
    timesteps: int | None
    env_kwargs: dict  # the task's arguments (the shaking cost among them), for training and scoring alike
    episodes: int
    out: str
    journal: str  # the Optuna journal file every worker shares
    n_trials: int  # the search's total
    seed: int
    worker: int


def _score(job: SearchJob, model: Path) -> list[float]:
    """The agent's mean return on each validation dataset."""
    task = {"env_id": f"nico_shake_env:{job.task}", **{k: v for k, v in job.env_kwargs.items() if k != "capsules"}}
    return [learned_rows(Path(v), task, {"learned": model}, episodes=job.episodes)["learned"]["mean_return"]
            for v in job.validation]


def _train_and_score(job: SearchJob, params: dict, seed: int, out: Path) -> list[float]:
    """Train one agent with ``params`` (unless ``out`` holds its model) and score it on the validation data."""
    from .train import train

    model = out / "model.zip"
    if not model.is_file():
        model = train(algo=job.algo, env_id=job.task, seed=seed, out=out, dataset=job.agent_data,
                      timesteps=job.timesteps, conf=job.conf,
                      hyperparams=params, env_kwargs=job.env_kwargs, progress_bar=False)
    return _score(job, model)


def _confirm(work: tuple[SearchJob, int, dict, int]) -> list[float]:
    """One confirmation agent: (job, trial number, its hyperparameters, seed) -> its scores by validation dataset."""
    job, number, params, seed = work
    return _train_and_score(job, params, seed, Path(job.out) / "trials" / str(number) / f"seed{seed}")


def run_search_worker(job: SearchJob) -> int:
    """Run trials of the shared study until it holds ``job.n_trials`` finished or running ones; returns how many
    this worker ran."""

    def objective(trial) -> float:
        params = suggest(trial, job.algo)
        scores = _train_and_score(job, params, trial.number, Path(job.out) / "trials" / str(trial.number))
        trial.set_user_attr("hyperparams", params)
        trial.set_user_attr("mean_return_by_dataset", scores)
        return float(np.mean(scores))

    return optimize_shared(job.journal, "agent", objective, n_trials=job.n_trials, seed=job.seed, worker=job.worker,
                           startup=max(job.n_trials // 2, 1))


@refuses_bad_input
def main(argv: list[str] | None = None) -> dict:
    import optuna
    import torch
    from optuna.trial import TrialState

    parser = ArgumentParser(prog="python -m nico_shake_env.jobs.search",
                            description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="ppo", choices=list(CONF_FILES))
    parser.add_argument("--task", default=ENV_ID, help="the env id trained and scored (default: %(default)s)")
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--validation-data", default=None,
                        help="comma-separated dataset folders to score on (default: the canonical validation data)")
    parser.add_argument("--timesteps", type=int, default=None, help="per trial (default: n_timesteps of the yml)")
    parser.add_argument("--episodes-per-handover", type=int, default=4)
    parser.add_argument("--conf-file", type=Path, default=None,
                        help="the yml searched from (default: the algorithm's in hyperparams/)")
    parser.add_argument("--workers", type=int, default=2, help="trials at once, one CPU each")
    parser.add_argument("--seed", type=int, default=0, help="the samplers' seed")
    parser.add_argument("--agent-data", type=Path, default=None, help="default: the canonical agent-train data")
    parser.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                        help="more of the task's arguments, for training and scoring alike (not the cost)")
    parser.add_argument("--confirm", type=int, default=3, metavar="K",
                        help="the K best trials trained again with new seeds; the best mean wins (0: the best trial)")
    parser.add_argument("--confirm-seeds", type=int, default=3, help="new seeds per confirmed trial")
    parser.add_argument("--out", type=Path, default=Path("runs/search"))
    args = parser.parse_args(argv)
    if args.trials < 1:
        parser.error(f"--trials must be at least 1, got {args.trials}")
    for option in ("workers", "episodes_per_handover") + (("timesteps",) if args.timesteps is not None else ()):
        if getattr(args, option) < 1:
            parser.error(f"--{option.replace('_', '-')} must be at least 1, got {getattr(args, option)}")
    if args.confirm < 0 or (args.confirm and args.confirm_seeds < 1):
        parser.error(f"--confirm {args.confirm} --confirm-seeds {args.confirm_seeds}: need K >= 0 and, with K, "
                     "at least one seed")
    extra = parse_pairs(args.env_kwargs)
    if "cost_per_second" in extra:
        parser.error("--env-kwargs: the search is at the task's cost, the env's default")
    torch.set_num_threads(1)
    conf = args.conf_file or conf_file(args.algo)
    agent_data = args.agent_data or data_path(args.task, "agent-train")
    validation = tuple(str(Path(v).resolve()) for v in (args.validation_data.split(",") if args.validation_data else
                                                         [data_path(args.task, "validation")]))
    if str(Path(agent_data).resolve()) in validation:
        parser.error("--validation-data: the agent's training data cannot validate it")
    for data in (agent_data, *validation):  # the workers read every clip's embedding instead of computing it
        embeddings.fill(data, workers=args.workers, sensing=data_sensing(args.task))
    args.out.mkdir(parents=True, exist_ok=True)
    journal = str((args.out / "search.journal").resolve())
    optuna.create_study(study_name="agent", storage=journal_storage(journal), load_if_exists=True, direction="maximize")
    read_hyperparams(conf, args.task)  # a yml without the task's entry fails now
    jobs = [SearchJob(args.algo, args.task, str(Path(agent_data).resolve()), validation,
                      None if conf is None else str(conf),
                      args.timesteps, {**extra, "cost_per_second": TASK_COST}, args.episodes_per_handover,
                      str(args.out.resolve()), journal, args.trials, args.seed, w) for w in range(max(args.workers, 1))]
    ran = list(ordered_map(run_search_worker, jobs, workers=args.workers))
    study = optuna.load_study(study_name="agent", storage=journal_storage(journal))
    trials = sorted(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)), key=lambda t: t.number)
    confirmed = _confirmations(jobs[0], sorted(trials, key=lambda t: -t.value)[:args.confirm],
                               range(args.trials, args.trials + args.confirm_seeds), args.workers)
    if confirmed:
        best = max(confirmed, key=lambda c: c["mean"])
        how = f"mean return {best['mean']:.3f} over seeds {best['seeds']}, the best of {len(confirmed)} confirmed,"
        best = {"number": best["number"], "value": best["mean"], "hyperparams": best["hyperparams"],
                "trial_value": best["trial_value"]}
    else:
        best = {"number": study.best_trial.number, "value": study.best_value,
                "hyperparams": study.best_trial.user_attrs["hyperparams"]}
        how = f"mean return {best['value']:.3f}"
    entry = {**read_hyperparams(conf, args.task), **best["hyperparams"]}
    (args.out / "best.yml").write_text(
        f"# nico_shake_env.jobs.search's best trial ({best['number']}, {how} on {', '.join(validation)}),\n"
        f"# over {conf}\n" + yaml.safe_dump({args.task: entry}, sort_keys=False))
    result = {"trials": [{"number": t.number, "value": t.value, **t.user_attrs} for t in trials],
              "confirmed": confirmed, "best": best,
              "task": args.task, "validation_data": list(validation), "agent_data": str(agent_data),
              "timesteps": args.timesteps,
              "trials_per_worker": ran, "conf_file": None if conf is None else str(conf)}
    (args.out / "search.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"best of {len(trials)} trials: {best['number']}, {how} on the validation data; "
          f"{args.out / 'best.yml'} trains it (--conf-file)")
    return result


def _confirmations(job: SearchJob, trials: list, seeds: range, workers: int) -> list[dict]:
    """The ``trials`` trained again with every one of ``seeds``: per trial its scores (mean over the validation
    datasets) by seed and their mean."""
    work = [(job, t.number, t.user_attrs["hyperparams"], seed) for t in trials for seed in seeds]
    scores = iter(list(ordered_map(_confirm, work, workers=workers)))
    out = []
    for t in trials:
        values = [float(np.mean(next(scores))) for _ in seeds]
        out.append({"number": t.number, "hyperparams": t.user_attrs["hyperparams"], "trial_value": t.value,
                    "seeds": list(seeds), "values": values, "mean": float(np.mean(values))})
    return out


if __name__ == "__main__":
    main()
