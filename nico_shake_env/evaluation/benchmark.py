"""``python evaluate.py --model PATH --out DIR``: the learned policy against every rule, on the same episodes.

The task's canonical datasets (:mod:`nico_shake_env.jobs.data`, shipped as shake embeddings) play two parts:

- the **agent's training data** choose: the information-gain policy's confusion models are fitted there, the rule
  per fill heard picks its rules there, and the "best rule" is the rule with the highest mean return there;
- the **benchmark data** (clips neither the sensing core nor the agent heard) only measure: every policy plays
  the same episodes, each recorded hand-over of each capsule ``--episodes-per-handover`` times with its seeds.

The rules are fixed ``n`` shakes (1 .. budget), a belief threshold ``tau``, a probability ratio stop, NICO's vote
rule and its rounds rule, each at every movement of the grid (``fixed-3@45deg-1.5Hz``), greedy information gain
(``infogain``), the rule per fill heard (``fill-rules``: one shake as the best of those rules, then the rule chosen
for the material it names), on a task whose cost changes the rule per cost bin (its bins counted on the validation
data) and random (:mod:`.baselines`).
For the learned policy, ``paired`` holds its mean difference of return and of accuracy against each of them with
a paired bootstrap 95 % interval that resamples whole hand-overs within each capsule (:mod:`nico_shake_env.stats`).

Writes ``benchmark.json``, ``benchmark.md``, ``confusions.json`` (fitted on the agent's data) and plots; with
``--noise-gains`` one set per gain (``g0.1/`` ...).
"""

from __future__ import annotations

import inspect
from pathlib import Path

import gymnasium as gym
import torch

from policies.learned import model_config

from .. import DEFAULT_ENV_ID
from ..cli import ArgumentParser, gain_list
from ..jobs.cli import parse_pairs
from ..jobs.data import TASK, data_path
from .analyses import analyse, choose_rules
from .play import measure
from .report import markdown, write

__all__ = ["agent_env_kwargs", "main"]


def agent_env_kwargs(model: Path | None) -> dict:
    """The env id and arguments the agent was trained with (its ``config.json``), except where its data came
    from: the benchmark plays every policy by the rules the agent learned."""
    if model is None:
        return {}
    config, where = model_config(model), Path(model).parent / "config.json"
    if not config:
        return {}
    kwargs = config.get("env_kwargs", {})
    if not isinstance(kwargs, dict):
        raise ValueError(f"{where}: field 'env_kwargs' must be a dict of the env's arguments, got {kwargs!r}")
    env_id = config.get("env_id", DEFAULT_ENV_ID)
    if env_id not in _NICO_IDS:
        raise ValueError(f"{where}: field 'env_id' {env_id!r} is not a NicoShake id; valid: {', '.join(_NICO_IDS)}")
    kept = {k: v for k, v in kwargs.items() if k not in ("backend", "dataset", "noise_gain", "noise_dir", "capsules")}
    return {"env_id": f"nico_shake_env:{env_id}", **kept}


_NICO_IDS = tuple(sorted(i for i in gym.registry if i.startswith("NicoShake")))


def _check_task(task: dict) -> None:
    """Refuse env arguments (``--env-kwargs``, the agent's config.json) the env's class does not take."""
    from ..envs import env_class

    env_id = str(task.get("env_id", DEFAULT_ENV_ID)).removeprefix("nico_shake_env:")
    if env_id not in _NICO_IDS:
        raise ValueError(f"--env-kwargs env_id {env_id!r} is not a NicoShake id; valid: {', '.join(_NICO_IDS)}")
    taken = [name for name in inspect.signature(env_class(env_id)).parameters if name != "self"]
    if unknown := [k for k in task if k != "env_id" and k not in taken]:
        raise ValueError(f"--env-kwargs {unknown}: not arguments of {env_id}; it takes {', '.join(taken)}")


def main(argv: list[str] | None = None) -> dict:
    parser = ArgumentParser(prog="evaluate.py", description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=None, help="a train_agent.py model.zip (optional)")
    parser.add_argument("--trust-pickles", action="store_true",
                        help="load the model zip and vecnormalize.pkl the Stable-Baselines3 way, which RUNS CODE "
                             "from the files: only for files you trust (default: loaded without running any)")
    parser.add_argument("--out", type=Path, default=Path("runs/benchmark"))
    parser.add_argument("--dataset", type=Path, default=None,
                        help="benchmark data (default: the canonical benchmark)")
    parser.add_argument("--agent-data", type=Path, default=None,
                        help="the agent's training data, where rules are chosen (default: the canonical agent-train)")
    parser.add_argument("--episodes-per-handover", type=int, default=4)
    parser.add_argument("--capsules", default=None, help="comma-separated ids (default: all the dataset holds)")
    parser.add_argument("--noise-gains", default="0", help="comma-separated external noise gains, e.g. 0,0.05,0.1")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                        help="the task's arguments (default: the agent's, from its config.json; else the env's)")
    args = parser.parse_args(argv)
    # every input is checked before anything is played
    if args.model is not None and not args.model.is_file():
        raise ValueError(f"--model {args.model}: no such file")
    if args.out.is_file():
        raise ValueError(f"--out {args.out} is a file; it must be a folder (or a new one)")
    if args.episodes_per_handover < 1:
        raise ValueError(f"--episodes-per-handover must be an integer >= 1, got {args.episodes_per_handover}")
    gains = gain_list("--noise-gains", args.noise_gains)
    task = {**agent_env_kwargs(args.model), **parse_pairs(args.env_kwargs)}
    _check_task(task)
    torch.set_num_threads(1)
    env_id = str(task.get("env_id", TASK)).removeprefix("nico_shake_env:")
    data = args.dataset or data_path(env_id, "benchmark")
    agent_data = args.agent_data or data_path(env_id, "agent-train")
    capsules = args.capsules.split(",") if args.capsules else None
    models = {"learned": args.model} if args.model is not None else {}
    results = {}
    for gain in gains:
        common = {"noise_gain": gain, "capsules": capsules, "episodes": args.episodes_per_handover}
        confusions, best_rule = choose_rules(agent_data, task, seed=args.seed + 1,
                                             validation_data=data_path(env_id, "validation"), **common)
        rows, runs, plan = measure(data, agent_data, task, confusions, best_rule, models, seed=args.seed,
                                   trust=args.trust_pickles, **common)
        result, runs = analyse(rows, runs, plan, best_rule, learned="learned" if models else None, noise_gain=gain,
                               env_kwargs=task)  # the agent's rules every policy played by (its config.json)
        write(result, runs, confusions, args.out if gain == 0 else args.out / f"g{gain:g}")
        print(f"noise gain {gain:g}:\n{markdown(result)}")
        results[gain] = result
    return results
