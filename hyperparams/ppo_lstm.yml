# rl-zoo3 hyperparameters of RecurrentPPO (sb3-contrib) for NicoShake-v1 (rl-zoo3's ppo_lstm.yml format;
# train_agent.py --algo recurrent-ppo reads it). Tuned for the leaderboard (docs/leaderboard.md).
NicoShake-v1: &nicoshake
  n_envs: 4
  n_timesteps: !!float 1e5
  policy: 'MlpLstmPolicy'
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search --algo recurrent-ppo --trials 8
  # --timesteps 50000 --confirm 2 --confirm-seeds 2` (results/leaderboard/NicoShake-v1/search/recurrent-ppo.json):
  # its trial 6, whose 2 new agents returned 0.725 and 0.739 there (trial 2, the other confirmed, 0.725 and 0.684)
  n_steps: 512
  batch_size: 64
  n_epochs: 5
  learning_rate: lin_0.00162
  ent_coef: 0.025119163506385964
  gamma: 0.9
  gae_lambda: 0.8
  clip_range: 0.3
  policy_kwargs: "dict(lstm_hidden_size=128)"
  env_kwargs:
    backend: replay
    cost_per_second: 0.05

NicoShake-v0: *nicoshake
NicoShakeHurried-v0:
  <<: *nicoshake
  # chosen on the canonical validation data at this task's costs by `python -m nico_shake_env.jobs.search
  # --task NicoShakeHurried-v0 --algo recurrent-ppo --trials 8 --timesteps 50000 --confirm 2 --confirm-seeds 2`
  # (results/leaderboard/NicoShakeHurried-v0/search/recurrent-ppo.json): its trial 2, whose 2 new agents returned
  # 0.727 and 0.703 there (trial 3, the other confirmed, 0.712 and 0.716)
  learning_rate: lin_0.00154
  gamma: 0.9
  ent_coef: 0.016593599669624363
  gae_lambda: 0.8
  policy_kwargs: "dict(lstm_hidden_size=128)"
  n_steps: 128
  batch_size: 128
  n_epochs: 3
  clip_range: 0.3
NicoShakeNoisyRoom-v0:
  <<: *nicoshake
  # chosen on the canonical validation data by `python -m nico_shake_env.jobs.search
  # --task NicoShakeNoisyRoom-v0 --algo recurrent-ppo --trials 8 --timesteps 50000 --confirm 2 --confirm-seeds 2`
  # (results/leaderboard/NicoShakeNoisyRoom-v0/search/recurrent-ppo.json): its trial 0, whose 2 new agents returned
  # 0.673 and 0.671 there (trial 1, the other confirmed, 0.622 and 0.652)
  learning_rate: lin_0.000618
  gamma: 1.0
  ent_coef: 0.003788479753694454
  gae_lambda: 0.95
  policy_kwargs: "dict(lstm_hidden_size=128)"
  n_steps: 128
  batch_size: 128
  n_epochs: 10
  clip_range: 0.2
