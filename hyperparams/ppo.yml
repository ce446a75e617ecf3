# rl-zoo3 hyperparameters for NicoShake-v0 (python -m rl_zoo3.train --algo ppo --env NicoShake-v0
# --gym-packages nico_shake_env --conf-file hyperparams/ppo.yml). train_agent.py reads the same file.
# The replay dataset is what `python train_agent.py` records on first use (grid protocol, seed 2);
# without it, drop env_kwargs to train on the simulator itself (about 10 steps/s instead of thousands).
NicoShake-v0:
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  learning_rate: lin_3e-4
  ent_coef: 0.01
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    backend: replay
    dataset: data/agent-train
