# rl-zoo3 hyperparameters of DQN for NicoShake-v1 (rl-zoo3's dqn.yml format; train_agent.py --algo dqn reads it).
# Tuned for the leaderboard (docs/leaderboard.md), from rl-zoo3's DQN values for small tasks.
NicoShake-v1: &nicoshake
  n_envs: 1
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search --algo dqn --trials 8
  # --timesteps 50000 --confirm 2 --confirm-seeds 2` (results/leaderboard/NicoShake-v1/search/dqn.json):
  # its trial 6, whose 2 new agents returned 0.746 and 0.754 there (trial 5, the other confirmed, 0.694 and 0.729)
  learning_rate: 0.000104
  batch_size: 128
  buffer_size: 50000
  learning_starts: 2000
  gamma: 0.99
  target_update_interval: 500
  train_freq: 8
  gradient_steps: 1
  exploration_fraction: 0.2745659783742222
  exploration_final_eps: 0.01
  policy_kwargs: "dict(net_arch=[32, 32])"
  env_kwargs:
    backend: replay
    cost_per_second: 0.05

NicoShake-v0: *nicoshake
NicoShakeHurried-v0:
  <<: *nicoshake
  # chosen on the canonical validation data at this task's costs by `python -m nico_shake_env.jobs.search
  # --task NicoShakeHurried-v0 --algo dqn --trials 8 --timesteps 50000 --confirm 2 --confirm-seeds 2`
  # (results/leaderboard/NicoShakeHurried-v0/search/dqn.json): its trial 3, whose 2 new agents returned
  # 0.705 and 0.721 there (trial 0, the other confirmed, 0.691 and 0.702)
  learning_rate: 0.00239
  gamma: 0.99
  batch_size: 128
  buffer_size: 50000
  learning_starts: 500
  train_freq: 8
  target_update_interval: 500
  exploration_fraction: 0.3447029234704934
  exploration_final_eps: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
NicoShakeNoisyRoom-v0:
  <<: *nicoshake
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search
  # --task NicoShakeNoisyRoom-v0 --algo dqn --trials 8 --timesteps 50000 --confirm 2 --confirm-seeds 2`
  # (results/leaderboard/NicoShakeNoisyRoom-v0/search/dqn.json): its trial 6, whose 2 new agents returned
  # 0.701 and 0.680 there (trial 1, the other confirmed, 0.659 and 0.690)
  learning_rate: 0.00048
  gamma: 0.95
  batch_size: 64
  buffer_size: 10000
  learning_starts: 500
  train_freq: 1
  target_update_interval: 1000
  exploration_fraction: 0.32786992849081664
  exploration_final_eps: 0.05
  policy_kwargs: "dict(net_arch=[32, 32])"
