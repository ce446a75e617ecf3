"""Train a shaking policy on NicoShake-v1: ``python train_agent.py --help``."""

from nico_shake_env.cli import refuses_bad_input
from nico_shake_env.jobs.train import main

if __name__ == "__main__":
    refuses_bad_input(main)()
