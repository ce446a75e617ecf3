# rl-zoo3 hyperparameters of QR-DQN (sb3-contrib) for NicoShake-v1 (rl-zoo3's qrdqn.yml format;
# train_agent.py --algo qrdqn reads it).
# Tuned for the leaderboard (docs/leaderboard.md), from rl-zoo3's QR-DQN values for small tasks.
NicoShake-v1: &nicoshake
  n_envs: 1
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search --algo qrdqn --trials 8
  # --timesteps 50000 --confirm 2 --confirm-seeds 2` (results/leaderboard/NicoShake-v1/search/qrdqn.json):
  # its trial 4, whose 2 new agents returned 0.749 and 0.719 there (trial 2, the other confirmed, 0.700 and 0.701)
  learning_rate: 0.000273
  batch_size: 64
  buffer_size: 100000
  learning_starts: 2000
  gamma: 1.0
  target_update_interval: 500
  train_freq: 1
  gradient_steps: 1
  exploration_fraction: 0.33392000703995645
  exploration_final_eps: 0.05
  policy_kwargs: "dict(net_arch=[128, 128], n_quantiles=10)"
  env_kwargs:
    backend: replay
    cost_per_second: 0.05

NicoShake-v0: *nicoshake
NicoShakeHurried-v0: *nicoshake  # until tuned on its own validation data
NicoShakeNoisyRoom-v0:
  <<: *nicoshake
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search
  # --task NicoShakeNoisyRoom-v0 --algo qrdqn --trials 8 --timesteps 50000 --confirm 2 --confirm-seeds 2`
  # (results/leaderboard/NicoShakeNoisyRoom-v0/search/qrdqn.json): its trial 7, whose 2 new agents returned
  # 0.675 and 0.711 there (trial 4, the other confirmed, 0.709 and 0.676)
  learning_rate: 0.000108
  gamma: 0.99
  batch_size: 128
  buffer_size: 50000
  learning_starts: 500
  train_freq: 4
  target_update_interval: 500
  exploration_fraction: 0.27028878470416284
  exploration_final_eps: 0.1
  policy_kwargs: "dict(net_arch=[32, 32], n_quantiles=10)"
