"""Where the files shipped inside the package are: MJCF, HRIRs, room responses, noise clips, robot config."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["asset_path"]


def asset_path(*parts: str) -> Path:
    """The path of ``nico_shake_env/assets/<parts...>`` in the installed package (a wheel or a checkout)."""
    return Path(str(resources.files("nico_shake_env").joinpath("assets", *parts)))
