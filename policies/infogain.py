"""Greedy information gain: shake where the next shake is expected to tell the most, stop when it is not worth it.

A confusion model per movement, ``P(core's one-shake prediction | true material)``, fitted on data the
benchmark does not use, turns the core's belief into a forecast of what one more shake at each movement
would say. Each step the policy takes the movement with the largest expected fall in the entropy of the
belief, and commits instead when one-step value of information is below that shake's cost:
``(1 + wrong_penalty) * (E[max p'] - max p) < cost_per_second / frequency``, at the episode's cost
(``info["cost_per_second"]``). The answer is always the core's.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from nico_shake_env import MATERIALS, ShakeCommand

from .base import COMMIT, action_of

__all__ = ["InfoGainPolicy", "fit_confusions"]


def _entropy(p: np.ndarray) -> np.ndarray:
    """Shannon entropy (nats) along the last axis."""
    return -np.sum(np.where(p > 0, p * np.log(np.where(p > 0, p, 1.0)), 0.0), axis=-1)


def fit_confusions(env, plan: Sequence[tuple], *, prior: float = 1.0) -> dict[tuple[float, float], np.ndarray]:
    """Per movement of ``env``'s grid, the row-normalised counts of (true material, one-shake prediction) over
    ``plan``'s (capsule, hand-over, seed) episodes of one shake each, plus ``prior`` pseudo-counts per cell:
    {(angle, freq): (K, K)}.

    Play it on the agent's training data only: the benchmark must not choose anything.
    """
    inner = env.unwrapped
    moves = sorted({(c.angle_deg, c.frequency_hz) for c in inner.commands})
    k = len(MATERIALS)
    out = {}
    for move in moves:
        counts = np.full((k, k), prior)
        action = action_of(env, ShakeCommand(*move, 1))
        for capsule, handover, seed in plan:
            _, info = env.reset(seed=seed, options={"capsule": capsule, "handover": handover})
            _, _, _, _, info = env.step(action)
            counts[MATERIALS.index(info["material"]), MATERIALS.index(info["predicted_material"])] += 1
        out[move] = counts / counts.sum(axis=1, keepdims=True)
    return out


class InfoGainPolicy:
    """Greedy expected information gain over the grid's movements, with a one-step value-of-information stop.

    Parameters
    ----------
    env : the env it plays (its grid and ``wrong_penalty``).
    confusions : {(angle_deg, frequency_hz): (K, K) array}, rows the true material, columns the prediction.
    """

    kind = "infogain"
    name = "infogain"

    def __init__(self, env, confusions: dict[tuple[float, float], np.ndarray]) -> None:
        inner = env.unwrapped
        self.moves = sorted(confusions)
        self._actions = [action_of(env, ShakeCommand(*m, 1)) for m in self.moves]
        self._models = np.stack([np.asarray(confusions[m], dtype=float) for m in self.moves])  # (M, K, K)
        self._seconds = np.array([1.0 / f for _, f in self.moves])  # one shake of each
        self._gain_weight = 1.0 + inner.wrong_penalty

    def reset(self) -> None:
        pass

    def choose(self, probs: np.ndarray, cost_per_second: float) -> tuple[int, float, float]:
        """For belief ``probs`` (K,) at ``cost_per_second``: (index of the best movement, its expected entropy fall,
        its value of information in reward units minus its cost)."""
        joint = probs[None, :, None] * self._models  # (M, K true, K predicted)
        predictive = joint.sum(axis=1)  # (M, K): P(next prediction)
        posterior = joint / np.maximum(predictive[:, None, :], 1e-300)  # (M, K true | predicted)
        expected_entropy = np.sum(predictive * _entropy(np.moveaxis(posterior, 1, 2)), axis=1)
        gain = _entropy(probs) - expected_entropy
        best = int(np.argmax(gain))
        rise = np.sum(predictive[best] * posterior[best].max(axis=0)) - probs.max()
        return best, float(gain[best]), float(self._gain_weight * rise - cost_per_second * self._seconds[best])

    def act(self, obs: np.ndarray, info: dict) -> int:
        best, _, net_value = self.choose(np.asarray(info["probs"], dtype=float), info["cost_per_second"])
        return self._actions[best] if net_value > 0 else COMMIT

    # ---- saving what was fitted --------------------------------------------------------------------------
    @staticmethod
    def save_confusions(confusions: dict[tuple[float, float], np.ndarray], path: str | Path) -> Path:
        rows = [{"movement": list(m), "confusion": np.asarray(c).tolist()} for m, c in sorted(confusions.items())]
        Path(path).write_text(json.dumps({"materials": list(MATERIALS), "models": rows}) + "\n")
        return Path(path)

    @staticmethod
    def load_confusions(path: str | Path) -> dict[tuple[float, float], np.ndarray]:
        data = json.loads(Path(path).read_text())
        if data.get("materials") != list(MATERIALS):
            raise ValueError(f"{path}: confusions over {data.get('materials')}, not {list(MATERIALS)}")
        return {tuple(r["movement"]): np.array(r["confusion"]) for r in data["models"]}
