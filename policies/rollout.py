"""Running any policy on an env over a schedule of capsules and seeds."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from .base import Policy

__all__ = ["Episode", "rollout", "schedule"]


@dataclass(frozen=True)
class Episode:
    """What happened in one episode."""

    capsule: str
    material: str
    predicted: str
    correct: bool
    weight_g: float
    predicted_weight_g: float
    shakes: int
    seconds: float
    ret: float
    commands: tuple  # (angle_deg, frequency_hz, count) of every shaking step


def schedule(capsules: Sequence[str], episodes_per_capsule: int, *, seed: int = 0) -> list[tuple[str, int]]:
    """Each capsule equally often, each episode with its own seed: [(capsule_id, seed)]."""
    return [(c, seed + 1000 * k + i) for k in range(episodes_per_capsule) for i, c in enumerate(capsules)]


def rollout(policy: Policy, env, plan: Sequence[tuple[str, int]]) -> list[Episode]:
    """Run ``policy`` once per (capsule, seed) of ``plan``; the env resets with that seed and capsule."""
    inner = env.unwrapped
    out = []
    for capsule, seed in plan:
        obs, info = env.reset(seed=seed, options={"capsule": capsule})
        policy.reset()
        ret, commands, done = 0.0, [], False
        while not done:
            action = policy.act(obs, info)
            command = inner.decode_action(action)
            if command is not None:
                commands.append((command.angle_deg, command.frequency_hz, command.count))
            obs, reward, terminated, truncated, info = env.step(action)
            ret += reward
            done = terminated or truncated
        out.append(Episode(capsule, info["material"], info["predicted_material"], bool(info.get("is_success")),
                           info["weight_g"], info["predicted_weight_g"], info["shakes"], info["seconds"], ret,
                           tuple(commands)))
    return out
