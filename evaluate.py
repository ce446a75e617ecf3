"""Benchmark shaking policies on NicoShake-v0: ``python evaluate.py --model PATH --out DIR``."""

from jobs.benchmark import main
from nico_shake_env.cli import refuses_bad_input

if __name__ == "__main__":
    refuses_bad_input(main)()
