"""Where the files shipped inside the package are: MJCF, HRIRs, room responses, noise clips, robot config."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

__all__ = ["asset_path", "read_bank"]


def asset_path(*parts: str) -> Path:
    """The path of ``nico_shake_env/assets/<parts...>`` in the installed package (a wheel or a checkout)."""
    return Path(str(resources.files("nico_shake_env").joinpath("assets", *parts)))


def read_bank(path: str | Path, keys: tuple[str, ...], what: str) -> dict[str, np.ndarray]:
    """The arrays ``keys`` of a bank ``make_assets`` saved (``.npz``); errors name the bank ``what`` and file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} {path} is missing; run python -m nico_shake_env.audio.make_assets")
    with np.load(path) as data:
        if missing := set(keys) - set(data.files):
            raise ValueError(f"{what} {path} lacks keys {sorted(missing)}")
        return {k: data[k] for k in keys}
