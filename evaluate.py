"""Benchmark shaking policies on NicoShake-v0: ``python evaluate.py --model PATH --out DIR``."""

from jobs.benchmark import main

if __name__ == "__main__":
    main()
