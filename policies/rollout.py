"""Running any policy on an env over a schedule of episodes: (capsule, hand-over, seed)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from .base import Policy

__all__ = ["Episode", "rollout", "schedule"]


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


def schedule(capsules: Sequence[str], episodes_per_handover: int, *, seed: int = 0,
             handovers: Callable[[str], Sequence[int]] | None = None) -> list[tuple[str, int | None, int]]:
    """Every capsule, each of its hand-overs (``handovers(capsule)``; None: a new grasp, as live backends have)
    ``episodes_per_handover`` times, each episode with its own seed: [(capsule_id, handover, seed)]."""
    plan = []
    for k in range(episodes_per_handover):
        for i, c in enumerate(capsules):
            for j, h in enumerate(handovers(c) if handovers else (None,)):
                plan.append((c, h, seed + 100_000 * k + 100 * i + j))
    return plan


def rollout(policy: Policy, env, plan: Sequence[tuple[str, int | None, int]]) -> list[Episode]:
    """Run ``policy`` once per (capsule, hand-over, seed) of ``plan``; the env resets with them."""
    inner = env.unwrapped
    out = []
    for capsule, handover, seed in plan:
        obs, info = env.reset(seed=seed, options={"capsule": capsule, "handover": handover})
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
        out.append(Episode(capsule, info["handover"], seed, info["material"], info["predicted_material"],
                           bool(info.get("is_success")), info["weight_g"], info["predicted_weight_g"], info["shakes"],
                           info["seconds"], ret, tuple(commands)))
    return out
