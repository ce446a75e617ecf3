# Hyperparameters of MaskablePPO (sb3-contrib) for NicoShake-v1, in rl-zoo3's format; rl-zoo3 has no file for
# MaskablePPO, so the name is this project's (train_agent.py --algo maskable-ppo reads it). The env's
# action_masks() forbid what the shake budget no longer allows. Tuned for the leaderboard (docs/leaderboard.md).
NicoShake-v1: &nicoshake
  n_envs: 4
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search --algo maskable-ppo --trials 8
  # --timesteps 50000 --confirm 2 --confirm-seeds 2` (results/leaderboard/NicoShake-v1/search/maskable-ppo.json):
  # its trial 4, whose 2 new agents returned 0.718 and 0.714 there (trial 0, the other confirmed, 0.694 and 0.730)
  n_steps: 256
  batch_size: 64
  n_epochs: 3
  learning_rate: lin_0.00127
  ent_coef: 0.00024136229178056752
  gamma: 0.9
  gae_lambda: 0.95
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    backend: replay
    cost_per_second: 0.05

NicoShake-v0: *nicoshake
NicoShakeHurried-v0: *nicoshake  # until tuned on its own validation data
NicoShakeNoisyRoom-v0:
  <<: *nicoshake
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search
  # --task NicoShakeNoisyRoom-v0 --algo maskable-ppo --trials 8 --timesteps 50000 --confirm 2 --confirm-seeds 2`
  # (results/leaderboard/NicoShakeNoisyRoom-v0/search/maskable-ppo.json): its trial 3, whose 2 new agents returned
  # 0.689 and 0.694 there (trial 4, the other confirmed, 0.696 and 0.654)
  learning_rate: lin_0.000567
  gamma: 1.0
  ent_coef: 0.026038288680044507
  gae_lambda: 0.95
  policy_kwargs: "dict(net_arch=[32, 32])"
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  clip_range: 0.2
