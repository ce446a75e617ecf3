"""The catalogue of baselines the benchmark plays against a learned policy: fixed ``n`` shakes (1 .. budget), a belief
threshold ``tau``, a sequential probability ratio stop, NICO's vote rule and its rounds rule, each at every movement
of the env's grid (``fixed-3@45deg-1.5Hz``), greedy information gain with confusions fitted on the agent's data
(``infogain``), the rule per fill heard (``fill-rules``), on a task whose conditions change the rule per observed
condition bin (``cost_per_second-rules-4``, ``room_level_dbfs-rules-8``), and random."""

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

__all__ = ["COST", "LOG_RATIOS", "ONE_MOVEMENT", "THRESHOLDS", "TRUTH", "condition_edges", "condition_key",
           "condition_range", "condition_rules", "fill_rules", "one_movement", "rules"]

COST = "cost_per_second"  # the one condition whose bins are priced, not counted (see analyses._choose_bins)
TRUTH = {"room_level_dbfs": "noise_gain"}  # the truth behind an observed condition, which only oracles know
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
    """The ``info`` key of the observed condition that changes from episode to episode on ``env``: the cost per
    second on NicoShakeHurried-v0, the room's level on NicoShakeNoisyRoom-v0 (None: none does)."""
    return getattr(env.unwrapped, "changing_condition", None)


def condition_range(env) -> tuple[float, float]:
    """The range (low, high) of ``env``'s costs per second."""
    inner = env.unwrapped
    return inner.cost_per_second * 10.0 ** -inner.cost_spread, inner.cost_per_second * 10.0 ** inner.cost_spread


def condition_edges(env, key: str, bins: int, values) -> list[float]:
    """The inner edges of ``bins`` bins of the condition ``key`` (an :class:`~policies.Episode` field): the cost per
    second's equal on a log scale over :func:`condition_range`, as it is drawn; any other's (the room's level, the
    noise gain) at the quantiles of ``values`` (the agent data's: as many rooms in every bin)."""
    if key == COST:
        low, high = np.log10(condition_range(env))
        return (10.0 ** np.linspace(low, high, bins + 1)[1:-1]).tolist()
    return np.quantile(np.asarray(values, dtype=float), np.arange(1, bins) / bins).tolist()


def condition_rules(one_movement_rules: list, key: str, edges: list[float], by_bin: list[str]) -> ConditionRulePolicy:
    """The :class:`~policies.ConditionRulePolicy` playing rule ``by_bin[b]`` (names) in bin ``b`` of ``edges``."""
    by_name = {p.name: p for p in one_movement_rules}
    return ConditionRulePolicy(key, edges, [by_name[n] for n in by_bin])
