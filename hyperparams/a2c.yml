# rl-zoo3 hyperparameters of A2C for NicoShake-v1 (rl-zoo3's a2c.yml format; train_agent.py --algo a2c reads it).
# Tuned for the leaderboard (docs/leaderboard.md), from rl-zoo3's A2C defaults for small tasks.
NicoShake-v1: &nicoshake
  n_envs: 4
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search --algo a2c --trials 8
  # --timesteps 50000 --confirm 2 --confirm-seeds 2` (results/leaderboard/NicoShake-v1/search/a2c.json):
  # its trial 1, whose 2 new agents returned 0.747 and 0.759 there (trial 3, the other confirmed, 0.742 and 0.740)
  n_steps: 5
  learning_rate: lin_0.000618
  ent_coef: 0.003788479753694454
  gamma: 1.0
  gae_lambda: 0.95
  vf_coef: 0.9282587620066418
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    backend: replay
    cost_per_second: 0.05

NicoShake-v0: *nicoshake
NicoShakeHurried-v0: *nicoshake  # until tuned on its own validation data
NicoShakeNoisyRoom-v0:
  <<: *nicoshake
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search
  # --task NicoShakeNoisyRoom-v0 --algo a2c --trials 8 --timesteps 50000 --confirm 2 --confirm-seeds 2`
  # (results/leaderboard/NicoShakeNoisyRoom-v0/search/a2c.json): its trial 0, whose 2 new agents returned
  # 0.666 and 0.675 there (trial 4, the other confirmed, 0.654 and 0.651)
  learning_rate: lin_0.000618
  gamma: 1.0
  ent_coef: 0.003788479753694454
  gae_lambda: 0.95
  policy_kwargs: "dict(net_arch=[128, 128])"
  n_steps: 5
  vf_coef: 0.9282587620066418
