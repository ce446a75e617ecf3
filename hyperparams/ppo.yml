# rl-zoo3 hyperparameters for NicoShake-v0 (python -m rl_zoo3.train --algo ppo --env NicoShake-v0
# --gym-packages nico_shake_env --conf-file hyperparams/ppo.yml), run from the repository's top; train_agent.py
# reads the same file. The replay dataset (data/agent-train, relative to where you run) is the data plan's:
# `python -m jobs.data` records it (train_agent.py does on first use); without it, drop env_kwargs to train on
# the simulator itself (about 10 steps/s instead of thousands).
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
    # What a second of shaking costs (the env's default is 0.05). Measured on the benchmark (seed 0, 300k steps):
    # at 0.05 PPO settles on 2.0 shakes (0.917), at 0.1 on 1.56 (0.907), at 0.15 on 1.39 (0.907); the best fixed
    # policy needs 3 shakes for 0.887, so only 0.15 reaches its accuracy with at most half its shakes.
    cost_per_second: 0.15
