"""The catalogue of baselines the benchmark plays against a learned policy: fixed ``n`` shakes (1 .. budget), a belief
threshold ``tau``, a sequential probability ratio stop, NICO's vote rule and its rounds rule, each at every movement
of the env's grid (``fixed-3@45deg-1.5Hz``), greedy information gain with confusions fitted on the agent's data
(``infogain``), the rule per fill heard (``fill-rules``), on a task whose conditions change the rule per observed
condition (``cost_per_second-rules-4``), and random."""

from __future__ import annotations

import numpy as np

from policies import (
    ConditionRulePolicy,
    FillRulePolicy,
    FixedPolicy,
    InfoGainPolicy,
    RandomPolicy,
    RoundsPolicy,
    SprtPolicy,
    ThresholdPolicy,
    VotePolicy,
)

from .. import ShakeCommand

__all__ = ["LOG_RATIOS", "ONE_MOVEMENT", "THRESHOLDS", "condition_edges", "condition_key", "condition_range",
           "condition_rules",
           "fill_rules", "one_movement", "rules"]

THRESHOLDS = (0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99)
LOG_RATIOS = (1.0, 2.0, 3.0, 4.0, 6.0, 8.0)  # the probability ratio stop's thresholds on log(p1 / p2)
# the rules that shake one movement until they commit
ONE_MOVEMENT = (FixedPolicy, ThresholdPolicy, SprtPolicy, VotePolicy, RoundsPolicy)


def rules(env, confusions: dict, chosen: dict | None = None) -> list:
    """Every baseline on ``env``: the one-movement rules at every movement of its grid; with ``chosen`` (rule names,
    as :func:`~nico_shake_env.evaluation.analyses.choose_rules` picks them) the rule per fill heard and, where it
    holds ``conditions``, the rule per condition; information gain with ``confusions`` ({(angle, freq): (K, K)})
    and random."""
    inner = env.unwrapped
    out = []
    for angle, freq in sorted({(c.angle_deg, c.frequency_hz) for c in inner.commands}):
        command = ShakeCommand(angle, freq, 1)
        out += [FixedPolicy(env, n, command) for n in range(1, inner.shake_budget + 1)]
        out += [ThresholdPolicy(env, tau, command) for tau in THRESHOLDS]
        out += [SprtPolicy(env, a, command) for a in LOG_RATIOS]
        out += [VotePolicy(env, command=command), RoundsPolicy(env, command=command)]
    if chosen is not None:
        out.append(fill_rules(out, chosen))
        if chosen.get("conditions"):
            c = chosen["conditions"]
            out.append(condition_rules(out, c["key"], c["edges"], c["by_bin"]))
    return [*out, InfoGainPolicy(env, confusions), RandomPolicy(env, seed=0)]


def one_movement(policies: list) -> list:
    """The policies of :data:`ONE_MOVEMENT` kinds among ``policies``, in their order."""
    return [p for p in policies if isinstance(p, ONE_MOVEMENT)]


def fill_rules(one_movement_rules: list, fill: dict) -> FillRulePolicy:
    """The :class:`~policies.FillRulePolicy` of ``fill``'s rule names (``{"opening", "by_material"}``), made of the
    policies ``one_movement_rules``."""
    by_name = {p.name: p for p in one_movement_rules}
    return FillRulePolicy(by_name[fill["opening"]], {m: by_name[n] for m, n in fill["by_material"].items()})


def condition_key(env) -> str | None:
    """The ``info`` key of the condition that changes from episode to episode on ``env`` (None: none does)."""
    return "cost_per_second" if getattr(env.unwrapped, "cost_spread", 0.0) > 0 else None


def condition_range(env) -> tuple[float, float]:
    """The range (low, high) of ``env``'s changing condition: its costs per second."""
    inner = env.unwrapped
    return inner.cost_per_second * 10.0 ** -inner.cost_spread, inner.cost_per_second * 10.0 ** inner.cost_spread


def condition_edges(env, bins: int) -> list[float]:
    """The inner edges of ``bins`` equal bins over :func:`condition_range` (the cost per second: equal on a log
    scale)."""
    low, high = np.log10(condition_range(env))
    return (10.0 ** np.linspace(low, high, bins + 1)[1:-1]).tolist()


def condition_rules(one_movement_rules: list, key: str, edges: list[float], by_bin: list[str]) -> ConditionRulePolicy:
    """The :class:`~policies.ConditionRulePolicy` playing rule ``by_bin[b]`` (names) in bin ``b`` of ``edges``."""
    by_name = {p.name: p for p in one_movement_rules}
    return ConditionRulePolicy(key, edges, [by_name[n] for n in by_bin])
