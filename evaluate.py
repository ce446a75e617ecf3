"""Benchmark shaking policies on NicoShake-v1: ``python evaluate.py --model PATH --out DIR``."""

from nico_shake_env.cli import refuses_bad_input
from nico_shake_env.evaluation.benchmark import main

if __name__ == "__main__":
    refuses_bad_input(main)()
