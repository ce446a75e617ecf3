"""SB3 callbacks of the training job."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import EvalCallback

__all__ = ["ShakeEvalCallback"]


class ShakeEvalCallback(EvalCallback):
    """SB3's EvalCallback that also logs mean shakes per episode (``eval/mean_shakes``) and keeps the learning
    curve: ``curve`` is a list of (timesteps, accuracy, mean shakes, mean return), one per evaluation."""

    def __init__(self, eval_env, out: Path, eval_freq: int, episodes: int) -> None:
        super().__init__(eval_env, n_eval_episodes=episodes, eval_freq=eval_freq, best_model_save_path=str(out),
                         log_path=str(out), deterministic=True)
        self.curve: list[tuple[int, float, float, float]] = []
        self._shakes: list[int] = []

    def _log_success_callback(self, locals_, globals_):
        super()._log_success_callback(locals_, globals_)
        if locals_["done"]:
            self._shakes.append(locals_["info"]["shakes"])

    def _on_step(self) -> bool:
        self._shakes = []
        evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        keep_going = super()._on_step()
        if evaluating and self._shakes:
            self.logger.record("eval/mean_shakes", float(np.mean(self._shakes)))
            self.curve.append((self.num_timesteps, float(np.mean(self._is_success_buffer)),
                               float(np.mean(self._shakes)), float(self.last_mean_reward)))
        return keep_going
