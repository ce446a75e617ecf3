"""What the command lines of the jobs and the benchmark share."""

from __future__ import annotations

import ast

__all__ = ["parse_pairs"]


def parse_pairs(items: list[str]) -> dict:
    """``key=value`` pairs; values are Python literals where they parse, strings otherwise."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--env-kwargs and --hyperparams take key=value pairs, got {item!r}")
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            out[key] = value
    return out
