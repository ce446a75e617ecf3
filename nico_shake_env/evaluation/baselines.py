"""The catalogue of baselines the benchmark plays against a learned policy: fixed ``n`` shakes (1 .. budget), a belief
threshold ``tau`` and NICO's vote rule, each at every movement of the env's grid (``fixed-3@45deg-1.5Hz``), greedy
information gain with confusions fitted on the agent's data (``infogain``), the rule per fill heard (``fill-rules``)
and random."""

from __future__ import annotations

from policies import FillRulePolicy, FixedPolicy, InfoGainPolicy, RandomPolicy, ThresholdPolicy, VotePolicy

from .. import ShakeCommand

__all__ = ["ONE_MOVEMENT", "THRESHOLDS", "fill_rules", "one_movement", "rules"]

THRESHOLDS = (0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99)
ONE_MOVEMENT = (FixedPolicy, ThresholdPolicy, VotePolicy)  # the rules that shake one movement until they commit


def rules(env, confusions: dict, fill: dict | None = None) -> list:
    """Every baseline on ``env``: the one-movement rules at every movement of its grid, with ``fill``
    (``{"opening", "by_material"}``: rule names, as :func:`~nico_shake_env.evaluation.analyses.choose_rules` picks
    them) the rule per fill heard, information gain with ``confusions`` ({(angle, freq): (K, K)}) and random."""
    inner = env.unwrapped
    out = []
    for angle, freq in sorted({(c.angle_deg, c.frequency_hz) for c in inner.commands}):
        command = ShakeCommand(angle, freq, 1)
        out += [FixedPolicy(env, n, command) for n in range(1, inner.shake_budget + 1)]
        out += [ThresholdPolicy(env, tau, command) for tau in THRESHOLDS]
        out.append(VotePolicy(env, command=command))
    if fill is not None:
        out.append(fill_rules(out, fill))
    return [*out, InfoGainPolicy(env, confusions), RandomPolicy(env, seed=0)]


def one_movement(policies: list) -> list:
    """The policies of :data:`ONE_MOVEMENT` kinds among ``policies``, in their order."""
    return [p for p in policies if isinstance(p, ONE_MOVEMENT)]


def fill_rules(one_movement_rules: list, fill: dict) -> FillRulePolicy:
    """The :class:`~policies.FillRulePolicy` of ``fill``'s rule names (``{"opening", "by_material"}``), made of the
    policies ``one_movement_rules``."""
    by_name = {p.name: p for p in one_movement_rules}
    return FillRulePolicy(by_name[fill["opening"]], {m: by_name[n] for m, n in fill["by_material"].items()})

