"""Train a shaking policy on NicoShake-v0: ``python train_agent.py --help``."""

from jobs.train import main
from nico_shake_env.cli import refuses_bad_input

if __name__ == "__main__":
    refuses_bad_input(main)()
