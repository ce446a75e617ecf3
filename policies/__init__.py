"""Shaking policies for the NicoShake envs, all with ``reset()`` and ``act(obs, info) -> action``."""

from .base import COMMIT, Policy, action_of
from .infogain import InfoGainPolicy, fit_confusions
from .learned import ALGOS, LearnedPolicy, algo_class
from .rollout import Episode, rollout, rollout_one_movement, schedule
from .rules import (
    PAPER_COMMAND,
    ConditionRulePolicy,
    FillRulePolicy,
    FixedPolicy,
    RandomPolicy,
    RoundsPolicy,
    SprtPolicy,
    ThresholdPolicy,
    VotePolicy,
)

__all__ = [
    "ALGOS", "COMMIT", "PAPER_COMMAND", "ConditionRulePolicy", "Episode", "FillRulePolicy", "FixedPolicy",
    "InfoGainPolicy", "LearnedPolicy", "Policy", "RandomPolicy", "RoundsPolicy", "SprtPolicy", "ThresholdPolicy",
    "VotePolicy", "action_of", "algo_class",
    "fit_confusions", "rollout", "rollout_one_movement", "schedule",
]
