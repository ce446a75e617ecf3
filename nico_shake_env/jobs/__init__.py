"""The main job's orchestration: the data plan and recording on first use (:mod:`.data`), rl-zoo3 hyperparameters
(:mod:`.zoo`), training (:mod:`.train`, with :mod:`.callbacks`), the multi-seed sweep (:mod:`.sweep`) and the search
of PPO's hyperparameters (:mod:`.search`). ``train_agent.py`` is a thin face over :func:`.train.main` (as
``evaluate.py`` over :func:`nico_shake_env.evaluation.benchmark.main`); ``python -m nico_shake_env.jobs.data``
records the default datasets."""
