"""Running any policy on an env over a schedule of episodes: (capsule, hand-over, seed)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from nico_shake_env import ShakeCommand

from .base import COMMIT, Policy, action_of

__all__ = ["ROBOT_KNOWS", "Episode", "robot_view", "rollout", "rollout_one_movement", "schedule"]

# what the robot knows of an episode: the belief and its predictions, the last shake's own evidence, its own shaking
# so far and what that cost, the room's level it heard; the true material, capsule, weight, hand-over and noise gain
# go only to oracles and to the scorer
ROBOT_KNOWS = ("shakes", "seconds", "cost_per_second", "probs", "predicted_material", "predicted_weight_g",
               "weight_std_g", "shake_log_probs", "room_level_dbfs", "shakes_clipped", "reward_shake")


@dataclass(frozen=True)
class Episode:
    """What happened in one episode."""

    capsule: str
    handover: int | None  # the recorded hand-over replayed; None on a live backend
    seed: int
    material: str
    predicted: str
    correct: bool
    weight_g: float
    predicted_weight_g: float
    shakes: int
    seconds: float
    ret: float
    commands: tuple  # (angle_deg, frequency_hz, count) of every shaking step
    cost_per_second: float  # the episode's
    noise_gain: float = 0.0  # the hand-over's external-noise gain (the truth: oracles and the scorer)
    room_level_dbfs: float = math.nan  # the room's level heard before the first shake (NaN: not measured)


def _episode(capsule: str, seed: int, info: dict, correct: bool, ret: float, commands: tuple) -> Episode:
    """The :class:`Episode` that ended with ``info``."""
    return Episode(capsule, info["handover"], seed, info["material"], info["predicted_material"], correct,
                   info["weight_g"], info["predicted_weight_g"], info["shakes"], info["seconds"], ret, commands,
                   info["cost_per_second"], info["noise_gain"], info.get("room_level_dbfs", math.nan))


def schedule(capsules: Sequence[str], episodes_per_handover: int, *, seed: int = 0,
             handovers: Callable[[str], Sequence[int]] | None = None) -> list[tuple[str, int | None, int]]:
    """Every capsule, each of its hand-overs (``handovers(capsule)``; without it handover None, a new hand-over at
    every load as live backends make) ``episodes_per_handover`` times, each episode with its own seed:
    [(capsule_id, handover, seed)]."""
    plan = []
    for k in range(episodes_per_handover):
        for i, c in enumerate(capsules):
            for j, h in enumerate(handovers(c) if handovers else (None,)):
                plan.append((c, h, seed + 100_000 * k + 100 * i + j))
    return plan


class _RobotInfo(dict):
    """An info of :data:`ROBOT_KNOWS` alone; asking it for anything else says so."""

    def __missing__(self, key):
        raise KeyError(f"info[{key!r}]: not what the robot knows; a policy's info holds {', '.join(ROBOT_KNOWS)} "
                       "(the answer goes only to oracles, kind 'oracle', and to the scorer)")


def robot_view(info: dict, policy) -> dict:
    """The ``info`` a policy acts on: all of it for an oracle (``kind == "oracle"``), else :data:`ROBOT_KNOWS`."""
    return info if getattr(policy, "kind", None) == "oracle" else _RobotInfo(
        {k: info[k] for k in ROBOT_KNOWS if k in info})


def rollout(policy: Policy, env, plan: Sequence[tuple[str, int | None, int]]) -> list[Episode]:
    """Run ``policy`` once per (capsule, hand-over, seed) of ``plan``; the env resets with them. The policy acts on
    the observation and :func:`robot_view` of the info; the episode is scored on all of it."""
    inner = env.unwrapped
    out = []
    for capsule, handover, seed in plan:
        obs, info = env.reset(seed=seed, options={"capsule": capsule, "handover": handover})
        policy.reset()
        ret, commands, done = 0.0, [], False
        while not done:
            action = policy.act(obs, robot_view(info, policy))
            command = inner.decode_action(action)
            if command is not None:
                commands.append((command.angle_deg, command.frequency_hz, command.count))
            obs, reward, terminated, truncated, info = env.step(action)
            ret += reward
            done = terminated or truncated
        out.append(_episode(capsule, seed, info, bool(info.get("is_success")), ret, tuple(commands)))
    return out


def rollout_one_movement(policies: Sequence[Policy], env, plan: Sequence[tuple[str, int | None, int]],
                         command: ShakeCommand) -> dict[str, list[Episode]]:
    """Policies that shake only with ``command`` until they commit, each on every episode of ``plan``, as
    :func:`rollout` would play them, from one trajectory per episode.

    Until it commits, such a policy does what the others do, so one run of the whole shake budget per episode
    serves them all: each policy's ``act`` is asked at every step of it, and committing after ``n`` shakes
    is read off it with :meth:`~nico_shake_env.envs.NicoShakeEnv.answer_terms`. A policy that asks for another
    action is an error. Returns {policy name: episodes}.
    """
    inner = env.unwrapped
    shake = action_of(env, command)
    out: dict[str, list[Episode]] = {p.name: [] for p in policies}
    for capsule, handover, seed in plan:
        obs, info = env.reset(seed=seed, options={"capsule": capsule, "handover": handover})
        steps = [(obs, info, 0.0, None)]  # (obs, info, reward of the step, reward committing then)
        terminated = False
        while not terminated:
            obs, reward, terminated, _, info = env.step(shake)
            terms = inner.answer_terms()
            steps.append((obs, info, reward, terms["reward_material"] + terms["reward_weight"]))
        last = len(steps) - 1  # the budget is spent there: the env committed with that shake
        for policy in policies:
            policy.reset()
            n = 0
            while n < last:
                action = policy.act(steps[n][0], robot_view(steps[n][1], policy))
                if action == COMMIT:
                    break
                if action != shake:
                    raise ValueError(f"{policy.name} asked for action {action}, not only {command}'s ({shake})")
                n += 1
            ret = 0.0
            for i in range(1, n + 1):  # summed as rollout sums them
                ret += steps[i][2]
            if n < last:
                ret += steps[n][3]
            info = steps[n][1]
            out[policy.name].append(_episode(capsule, seed, info, info["predicted_material"] == info["material"], ret,
                                             ((command.angle_deg, command.frequency_hz, command.count),) * n))
    return out
