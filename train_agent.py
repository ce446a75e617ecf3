"""Train a shaking policy on NicoShake-v0: ``python train_agent.py --help``."""

from jobs.train import main

if __name__ == "__main__":
    main()
