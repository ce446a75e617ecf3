"""A trained Stable-Baselines3 model as a policy, with its VecNormalize statistics when it has them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["ALGOS", "LearnedPolicy", "algo_class"]

ALGOS = ("ppo", "a2c", "dqn", "recurrent-ppo", "maskable-ppo")


def algo_class(name: str):
    """The SB3 (or sb3-contrib) class of ``name``, one of :data:`ALGOS`."""
    if name not in ALGOS:
        raise ValueError(f"unknown algorithm {name!r}; valid: {', '.join(ALGOS)}")
    if name in ("recurrent-ppo", "maskable-ppo"):
        import sb3_contrib

        return {"recurrent-ppo": sb3_contrib.RecurrentPPO, "maskable-ppo": sb3_contrib.MaskablePPO}[name]
    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "a2c": sb3.A2C, "dqn": sb3.DQN}[name]


class LearnedPolicy:
    """Acts with a saved model, deterministically.

    Parameters
    ----------
    path : path
        The model zip. Its algorithm is read from ``config.json`` beside it (as ``train_agent.py`` writes
        it) or given as ``algo``; ``vecnormalize.pkl`` beside it (``train_agent.py``) or in
        ``<env id>/`` beside it (rl-zoo3), if present, normalises observations.
    """

    kind = "learned"

    def __init__(self, path: str | Path, *, algo: str | None = None, name: str = "learned") -> None:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no model at {path}; train one with `python train_agent.py`")
        config = path.parent / "config.json"
        if algo is None:
            algo = json.loads(config.read_text())["algo"] if config.is_file() else "ppo"
        self.name = name
        self.algo = algo
        self.model = algo_class(algo).load(path, device="cpu")
        self._normalize = None
        for stats in (path.parent / "vecnormalize.pkl", path.parent / "NicoShake-v0" / "vecnormalize.pkl"):
            if stats.is_file():
                import pickle

                with stats.open("rb") as f:
                    self._normalize = pickle.load(f)
                break
        self.reset()

    def check_spaces(self, env) -> None:
        """Refuse an env whose observations or actions differ from the ones the model was trained on."""
        for what in ("observation_space", "action_space"):
            trained, here = getattr(self.model, what), getattr(env, what)
            if trained != here:
                raise ValueError(f"{self.name}: the model was trained with {what} {trained}, this env has {here}")

    def reset(self) -> None:
        self._state = None
        self._start = np.ones((1,), dtype=bool)

    def act(self, obs: np.ndarray, info: dict) -> int:
        if self._normalize is not None:
            obs = self._normalize.normalize_obs(obs)
        action, self._state = self.model.predict(obs, state=self._state, episode_start=self._start,
                                                 deterministic=True)
        self._start = np.zeros((1,), dtype=bool)
        return int(action)
