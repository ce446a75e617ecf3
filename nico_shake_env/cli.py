"""What every command does with a bad input: one line on stderr, no traceback, exit status 2.

``main = refuses_bad_input(main)`` (or as a decorator): a :class:`ValueError` (``DatasetError`` and the
checkpoint errors are ones) or an :class:`OSError` (a missing or unreadable file) raised by ``main`` ends the
program with ``<prog>: error: <message>`` on stderr, as argparse ends it for a bad option. The message is the
exception's, which names the file, the row and the field where there are ones.
"""

from __future__ import annotations

import argparse
import functools
import json
import numbers
import re
import sys
from collections.abc import Callable
from pathlib import Path

__all__ = ["INPUT_ERRORS", "ArgumentParser", "add_json_option", "at_least", "gain_list", "int_list",
           "refuses_bad_input", "write_json"]

INPUT_ERRORS = (ValueError, OSError)


class ArgumentParser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors (a bad choice, a missing option, ``parser.error``) are one
    line on stderr, ``<prog>: error: <message> (see --help)``, and exit status 2, like :func:`refuses_bad_input`'s,
    not the usage block."""

    def error(self, message: str):
        message = str(message).strip().replace("\n", " ")
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def at_least(option: str, value: int, minimum: int = 1) -> int:
    """An integer option's or argument's ``value`` (a numpy integer too, a bool not), refused (naming ``option``)
    below ``minimum`` or when it is no integer."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{option} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def int_list(option: str, text: str, minimum: int = 1) -> list[int]:
    """A comma-separated list of integers >= ``minimum`` (``"1,2,4"``), refused naming ``option``."""
    items = [t.strip() for t in str(text).split(",")]
    if not all(re.fullmatch(r"[+]?[0-9]+", t) and int(t) >= minimum for t in items):
        raise ValueError(f"{option} must be comma-separated integers >= {minimum}, got {text!r}")
    return [int(t) for t in items]


def gain_list(option: str, text: str) -> list[float]:
    """A comma-separated list of noise gains, each in [0, 1] (``"0,0.05,0.1"``), refused naming ``option``."""
    try:
        gains = [float(t) for t in str(text).split(",")]
    except ValueError:
        gains = []
    if not gains or not all(0.0 <= g <= 1.0 for g in gains):
        raise ValueError(f"{option} takes comma-separated gains in [0, 1], e.g. 0,0.05,0.1; got {text!r}")
    return gains


def refuses_bad_input(main: Callable) -> Callable:
    """``main`` with its input errors turned into one line on stderr and ``SystemExit(2)``."""

    @functools.wraps(main)
    def run(*args, **kwargs):
        try:
            return main(*args, **kwargs)
        except INPUT_ERRORS as exc:
            message = str(exc).strip().replace("\n", " ") or type(exc).__name__
            if isinstance(exc, OSError) and exc.filename is not None and str(exc.filename) not in message:
                message = f"{exc.filename}: {message}"
            sys.stderr.write(f"{Path(sys.argv[0]).name}: error: {message}\n")
            raise SystemExit(2) from None

    return run


def add_json_option(parser: argparse.ArgumentParser) -> None:
    """``--json FILE``: a benchmark's figures also written as JSON (the files ``results/`` keeps)."""
    parser.add_argument("--json", type=Path, default=None, metavar="FILE",
                        help="also write the figures to FILE as JSON (e.g. results/machinery/NAME.json)")


def write_json(result, path: Path | None) -> None:
    """Write ``result`` (plain data; numpy scalars become floats) to ``path``, if one is given."""
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2, sort_keys=True, default=float) + "\n")
