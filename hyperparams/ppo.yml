# rl-zoo3 hyperparameters for NicoShake-v1 (python -m rl_zoo3.train --algo ppo --env NicoShake-v1
# --gym-packages nico_shake_env --conf-file hyperparams/ppo.yml), run from the repository's top; train_agent.py
# reads the same file. The replay dataset (data/agent-train, relative to where you run) is the data plan's:
# `python -m nico_shake_env.jobs.data` records it (train_agent.py does on first use); without it, drop env_kwargs to
# train on the simulator itself (25 env steps/s against 7000 on replay: docs/machinery.md).
NicoShake-v1: &nicoshake
  n_envs: 4
  n_timesteps: !!float 1e5  # about 3.5 minutes on one core of the 2-core machine, its clips' embeddings computed beforehand
  policy: 'MlpPolicy'
  # chosen by `python -m nico_shake_env.jobs.search --trials 20 --validation-data data/validation-s30 --confirm 4
  # --confirm-seeds 3`:
  # its trial 18, whose 3 new agents returned 0.676 on the validation data (0.669, 0.680, 0.678); trial 16, the best
  # single trial (0.697), returned 0.656 with the same 3 new seeds, and the search's starting point (the values
  # ppo_belief_noise.yml keeps) 0.649 (5 agents).
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  learning_rate: lin_0.000431
  ent_coef: 0.0015031781024756883
  gamma: 0.95
  gae_lambda: 1.0
  clip_range: 0.3
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    backend: replay
    dataset: data/agent-train
    # The shaking cost is the task's, fixed before any benchmark was looked at: the env's default of 0.05 per
    # second, the "Learning When to Stop" glance cost. The benchmark plays every policy at it.
    cost_per_second: 0.05

NicoShake-v0: *nicoshake
