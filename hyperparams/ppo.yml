# rl-zoo3 hyperparameters for NicoShake-v1 (python -m rl_zoo3.train --algo ppo --env NicoShake-v1
# --gym-packages nico_shake_env --conf-file hyperparams/ppo.yml), run from the repository's top; train_agent.py
# reads the same file. backend: replay plays the canonical agent-train data (recordings/canonical); drop env_kwargs
# to train on the simulator itself (25 env steps/s against 7000 on replay: docs/machinery.md).
NicoShake-v1: &nicoshake
  n_envs: 4
  n_timesteps: !!float 1e5  # the leaderboard's budget for every algorithm
  policy: 'MlpPolicy'
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search --algo ppo --trials 8
  # --timesteps 50000 --confirm 2 --confirm-seeds 2` (results/leaderboard/NicoShake-v1/search/ppo.json):
  # its trial 2, whose 2 new agents returned 0.744 and 0.750 there (trial 0, the other confirmed, 0.731 and 0.733)
  n_steps: 128
  batch_size: 128
  n_epochs: 3
  learning_rate: lin_0.00154
  ent_coef: 0.016593599669624363
  gamma: 0.9
  gae_lambda: 0.8
  clip_range: 0.3
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    backend: replay
    # The shaking cost is the task's, fixed before any benchmark was looked at: the env's default of 0.05 per
    # second, the "Learning When to Stop" glance cost. The benchmark plays every policy at it.
    cost_per_second: 0.05

NicoShake-v0: *nicoshake
NicoShakeHurried-v0:
  <<: *nicoshake
  # chosen on the canonical validation data at this task's costs by `python -m nico_shake_env.jobs.search
  # --task NicoShakeHurried-v0 --algo ppo --trials 8 --timesteps 50000 --confirm 2 --confirm-seeds 2`
  # (results/leaderboard/NicoShakeHurried-v0/search/ppo.json): its trial 4, whose 2 new agents returned
  # 0.709 and 0.750 there (trial 5, the other confirmed, 0.750 and 0.690)
  learning_rate: lin_0.00127
  gamma: 0.9
  ent_coef: 0.00024136229178056752
  gae_lambda: 0.95
  policy_kwargs: "dict(net_arch=[64, 64])"
  n_steps: 256
  batch_size: 64
  n_epochs: 3
  clip_range: 0.2
NicoShakeNoisyRoom-v0:
  <<: *nicoshake
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search
  # --task NicoShakeNoisyRoom-v0 --algo ppo --trials 8 --timesteps 50000 --confirm 2 --confirm-seeds 2`
  # (results/leaderboard/NicoShakeNoisyRoom-v0/search/ppo.json): its trial 3, whose 2 new agents returned
  # 0.686 and 0.685 there (trial 4, the other confirmed, 0.654 and 0.614)
  learning_rate: lin_0.000567
  gamma: 1.0
  ent_coef: 0.026038288680044507
  gae_lambda: 0.95
  policy_kwargs: "dict(net_arch=[32, 32])"
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  clip_range: 0.2
