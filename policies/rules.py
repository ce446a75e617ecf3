"""Hand-written shaking policies: fixed shaking, a belief threshold, a sequential probability ratio stop, NICO's vote
rule and its rounds rule on the robot, a rule per fill heard, a rule per condition, and random."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nico_shake_env import ShakeCommand

from .base import COMMIT, action_of

__all__ = ["PAPER_COMMAND", "ConditionRulePolicy", "FillRulePolicy", "FixedPolicy", "RandomPolicy", "RoundsPolicy",
           "SprtPolicy", "ThresholdPolicy", "VotePolicy"]

PAPER_COMMAND = ShakeCommand(0.0, 1.0, 1)  # the paper's movement: wrist at 0 degrees, about 1 Hz


class _OneCommand:
    """A policy that shakes with one command until its rule says commit; named ``<rule>@<movement>``."""

    def __init__(self, env, command: ShakeCommand, rule: str) -> None:
        self.env, self.command = env, command
        self._action = action_of(env, command)
        self.name = f"{rule}@{command.movement}"

    def reset(self) -> None:
        pass


class FixedPolicy(_OneCommand):
    """Shake ``n`` times with one command, then commit (n = 1 is the paper's single-clip protocol)."""

    kind = "fixed"

    def __init__(self, env, n: int, command: ShakeCommand = PAPER_COMMAND) -> None:
        super().__init__(env, command, f"fixed-{n}")
        self.n = n

    def act(self, obs: np.ndarray, info: dict) -> int:
        return COMMIT if info["shakes"] >= self.n else self._action


class ThresholdPolicy(_OneCommand):
    """Shake until the top material probability reaches ``tau``, then commit (Lepora et al. 2013)."""

    kind = "threshold"

    def __init__(self, env, tau: float, command: ShakeCommand = PAPER_COMMAND) -> None:
        super().__init__(env, command, f"threshold-{tau:g}")
        self.tau = tau

    def act(self, obs: np.ndarray, info: dict) -> int:
        return COMMIT if info["shakes"] > 0 and float(np.max(info["probs"])) >= self.tau else self._action


class SprtPolicy(_OneCommand):
    """A sequential probability ratio stop (Wald 1945; SPRT-TANDEM, Ebihara et al. 2021): shake until the log
    ratio of the belief's top two materials, ``log(p1 / p2)``, reaches ``log_ratio``, then commit."""

    kind = "sprt"

    def __init__(self, env, log_ratio: float, command: ShakeCommand = PAPER_COMMAND) -> None:
        super().__init__(env, command, f"sprt-{log_ratio:g}")
        self.log_ratio = log_ratio

    def act(self, obs: np.ndarray, info: dict) -> int:
        if info["shakes"] == 0:
            return self._action
        second, first = np.sort(np.asarray(info["probs"], dtype=float))[-2:]
        return COMMIT if np.log(max(first, 1e-300)) - np.log(max(second, 1e-300)) >= self.log_ratio else self._action


class RoundsPolicy(_OneCommand):
    """NICO's rule on the robot: rounds of ``size`` shakes; after a round, commit if its shakes heard alone all name
    one material (``info["shake_log_probs"]``) or the belief's top material is at least ``ratio`` times as likely as
    the second; else another round."""

    kind = "rounds"

    def __init__(self, env, size: int = 3, ratio: float = 50.0, command: ShakeCommand = PAPER_COMMAND) -> None:
        super().__init__(env, command, f"rounds-{size}x{ratio:g}")
        self.size, self.ratio = size, ratio
        self.reset()

    def reset(self) -> None:
        self._alone: list[int] = []

    def act(self, obs: np.ndarray, info: dict) -> int:
        if info["shakes"] > len(self._alone):
            self._alone.append(int(np.argmax(info["shake_log_probs"])))
        n = len(self._alone)
        if n == 0 or n % self.size:
            return self._action
        second, first = np.sort(np.asarray(info["probs"], dtype=float))[-2:]
        agree = len(set(self._alone[-self.size:])) == 1
        return COMMIT if agree or first >= self.ratio * second else self._action


class VotePolicy(_OneCommand):
    """NICO's demo rule: three shakes, answer if the last ``votes`` predictions agree, else shake again.

    The demo classified every clip on its own; here a vote is the streaming belief's top material after
    each shake, so later votes also carry the earlier shakes' evidence.
    """

    kind = "vote"

    def __init__(self, env, votes: int = 3, command: ShakeCommand = PAPER_COMMAND) -> None:
        super().__init__(env, command, f"vote-{votes}")
        self.votes = votes
        self.reset()

    def reset(self) -> None:
        self._history: list[str] = []

    def act(self, obs: np.ndarray, info: dict) -> int:
        if info["shakes"] > len(self._history):
            self._history.append(info["predicted_material"])
        last = self._history[-self.votes:]
        return COMMIT if len(last) == self.votes and len(set(last)) == 1 else self._action


class FillRulePolicy:
    """Shake once as ``opening`` would, then go on as the rule of ``by_material`` for the material the belief names
    after that shake: each fill shaken its own way, with the fill heard rather than given (the fill oracle of
    :func:`nico_shake_env.evaluation.analyses.fill_oracle` is given it). The rules are policies of the same env; a
    rule that would commit after one shake commits then, and a material without a rule (not among those it was
    chosen on) goes on with the opening rule."""

    kind = "fill-rules"
    name = "fill-rules"

    def __init__(self, opening, by_material: dict) -> None:
        self.opening, self.by_material = opening, by_material
        self.reset()

    def reset(self) -> None:
        self._rule = None
        for rule in (self.opening, *self.by_material.values()):
            rule.reset()

    def act(self, obs: np.ndarray, info: dict) -> int:
        if info["shakes"] == 0:
            return self.opening.act(obs, info)
        if self._rule is None:
            self._rule = self.by_material.get(info["predicted_material"], self.opening)
        return self._rule.act(obs, info)


class ConditionRulePolicy:
    """A rule per observed condition: the episode's ``info[key]`` (its cost per second, say) falls in one of the
    bins that ``edges`` (increasing, the bins' inner bounds) cut, and the episode is played by that bin's rule of
    ``rules`` (policies of the same env, one per bin), chosen when the condition is first seen."""

    kind = "condition-rules"

    def __init__(self, key: str, edges, rules: list, name: str | None = None) -> None:
        if len(rules) != len(edges) + 1:
            raise ValueError(f"{len(edges)} inner bin edges cut {len(edges) + 1} bins, not {len(rules)}")
        self.key, self.edges, self.rules = key, np.asarray(edges, dtype=float), list(rules)
        self.name = name or f"{key}-rules-{len(rules)}"
        self.reset()

    def reset(self) -> None:
        self._rule = None

    def act(self, obs: np.ndarray, info: dict) -> int:
        if self._rule is None:
            self._rule = self.rules[int(np.searchsorted(self.edges, info[self.key], side="right"))]
            self._rule.reset()
        return self._rule.act(obs, info)


@dataclass
class RandomPolicy:
    """Uniform over the env's actions (commit included), from its own seeded Generator."""

    env: object
    seed: int = 0
    kind: str = "random"
    name: str = "random"

    def __post_init__(self) -> None:
        self._n = int(self.env.action_space.n)
        self._rng = np.random.default_rng(self.seed)

    def reset(self) -> None:
        pass

    def act(self, obs: np.ndarray, info: dict) -> int:
        return int(self._rng.integers(self._n))
