"""The main job's orchestration: the data plan, recording on first use, rl-zoo3 hyperparameters, callbacks,
plots and the benchmark runner. ``train_agent.py`` and ``evaluate.py`` are thin faces over
:func:`jobs.train.main` and :func:`jobs.benchmark.main`; ``python -m jobs.data`` records the default datasets."""
