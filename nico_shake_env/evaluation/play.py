"""Playing policies on a plan of episodes, through :mod:`policies.rollout`: a replay env of a dataset, its plan of
(capsule, hand-over, seed), every baseline and model on it, and each policy's row (:func:`.report.summarise`)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

from policies import Episode, LearnedPolicy, rollout, rollout_one_movement, schedule

from .. import DEFAULT_ENV_ID, ShakeCommand
from ..backends import ReplayBackend
from .baselines import one_movement, rules
from .report import summarise

__all__ = ["episode_plan", "learned_policies", "learned_rows", "measure", "play", "replay_env"]


def replay_env(data: Path, **kwargs):
    """A replay env of the dataset ``data``: ``kwargs`` are the env's arguments, ``env_id`` among them (default
    :data:`nico_shake_env.DEFAULT_ENV_ID`)."""
    env = gym.make(kwargs.pop("env_id", f"nico_shake_env:{DEFAULT_ENV_ID}"), backend="replay", dataset=str(data),
                   **kwargs)
    if not isinstance(env.unwrapped.backend, ReplayBackend):
        raise ValueError(f"the benchmark replays a dataset; this env's backend is {env.unwrapped.backend.name!r}")
    return env


def episode_plan(env, episodes: int, seed: int) -> list[tuple[str, int, int]]:
    """Every recorded hand-over of every capsule of ``env``'s dataset, ``episodes`` times: [(capsule, hand-over,
    seed)]."""
    return schedule(env.unwrapped.capsule_ids, episodes, seed=seed, handovers=env.unwrapped.backend.handovers)


def learned_policies(env, models: dict[str, Path], trust: bool = False) -> list[LearnedPolicy]:
    """The policies of ``models`` ({name: model.zip}), each checked against ``env``'s spaces before its weights are
    read; ``trust``: loaded the SB3 way, which runs the code the files hold (:class:`~policies.LearnedPolicy`)."""
    return [LearnedPolicy(path, name=name, env=env, trust=trust) for name, path in models.items()]


def play(env, policies: list, plan) -> dict[str, list[Episode]]:
    """Every policy on the same ``plan``: {name: episodes}. The one-movement rules of a movement are read off one
    trajectory per episode (:func:`~policies.rollout.rollout_one_movement`), the others rolled out one by one."""
    by_command: dict[ShakeCommand, list] = {}
    for policy in one_movement(policies):
        by_command.setdefault(policy.command, []).append(policy)
    runs = {}
    for command, group in by_command.items():
        runs.update(rollout_one_movement(group, env, plan, command))
    for policy in policies:
        if policy.name not in runs:
            runs[policy.name] = rollout(policy, env, plan)
    return {p.name: runs[p.name] for p in policies}


def _check_benchmark_data(env, data: Path, agent_data: Path) -> None:
    """Refuse a benchmark that would flatter: clips heard twice in an episode, the core's or the agent's clips."""
    backend = env.unwrapped.backend
    fresh = backend.repetitions()
    if fresh < env.unwrapped.shake_budget:
        raise ValueError(f"{data} holds only {fresh} clips of some hand-over's movement, fewer than the shake budget "
                         f"({env.unwrapped.shake_budget}): a fixed policy would hear clips twice; record more shakes "
                         "per hand-over")
    sha = backend.dataset.manifest_sha256
    if (env.unwrapped.sensing.fingerprint or {}).get("data_sha256") == sha:
        raise ValueError(f"{data} is the dataset the sensing core was trained on: benchmark on other clips")
    if Path(agent_data).resolve() == Path(data).resolve():
        raise ValueError(f"{data} is the agent's training data: benchmark on other clips")


def learned_rows(data: Path, task: dict, models: dict[str, Path], *, noise_gain: float = 0.0, capsules=None,
                 episodes: int = 4, seed: int = 1, trust: bool = False) -> dict[str, dict]:
    """Each model of ``models`` alone on every hand-over of ``data``, ``episodes`` times (with ``seed``, the
    episodes :func:`~nico_shake_env.evaluation.analyses.choose_rules` plays on the agent's data): the agents on their
    own training data (how much of what they learnt holds on grasps they never heard), or on validation data (the
    search). Rows by name; ``trust`` as :func:`learned_policies` takes it."""
    env = replay_env(data, noise_gain=noise_gain, capsules=capsules, **task)
    plan = episode_plan(env, episodes, seed)
    rows = {p.name: summarise(p, rollout(p, env, plan)) for p in learned_policies(env, models, trust)}
    env.close()
    return rows


def measure(data: Path, agent_data: Path, task: dict, confusions: dict, best_rule: dict, models: dict[str, Path], *,
            noise_gain: float = 0.0, capsules=None, episodes: int = 4, seed: int = 0, trust: bool = False):
    """On the benchmark data: every baseline (the rule per fill heard with ``best_rule``'s choice) and every model
    of ``models`` ({name: model.zip}, loaded with ``trust`` as :func:`learned_policies` takes it) on the same
    episodes.

    Returns (rows by name, episodes by name, the plan of (capsule, hand-over, seed))."""
    env = replay_env(data, noise_gain=noise_gain, capsules=capsules, **task)
    _check_benchmark_data(env, data, agent_data)
    plan = episode_plan(env, episodes, seed)
    policies = rules(env, confusions, best_rule) + learned_policies(env, models, trust)
    runs = play(env, policies, plan)
    env.close()
    return {p.name: summarise(p, runs[p.name]) for p in policies}, runs, plan
