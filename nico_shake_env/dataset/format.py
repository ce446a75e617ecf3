"""The dataset format: a folder with ``dataset.json``, ``manifest.csv`` and ``audio/``.

One row of ``manifest.csv`` per clip, the columns of :data:`MANIFEST_COLUMNS`. ``dataset.json`` says what holds
for the whole set (format version, backend and its settings, seed, protocol, the label list in
``materials``). See ``recordings/README.md``.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, fields
from pathlib import Path

__all__ = ["FORMAT_VERSION", "MANIFEST_COLUMNS", "ClipRow", "DatasetError", "recorded_sim_version", "sha256_of"]

FORMAT_VERSION = 1
MANIFEST_COLUMNS: tuple[str, ...] = (
    "clip_id", "capsule_id", "material", "weight_g", "handover", "shake_index", "angle_deg", "frequency_hz",
    "backend", "sample_rate", "channels", "n_samples", "file", "sha256", "group", "source", "start_sample",
)


class DatasetError(ValueError):
    """A dataset that is not what it says: the message names the file, the row and the field."""


def sha256_of(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def recorded_sim_version(info: dict) -> str | None:
    """The simulator version a ``dataset.json`` says its clips were recorded with; None for robot or imported
    audio."""
    if info.get("backend") != "sim":
        return None
    version = info.get("backend_settings", {}).get("sim_version")
    return None if version is None else str(version)


@dataclass(frozen=True)
class ClipRow:
    """One clip of a dataset. ``weight_g``, ``angle_deg`` and ``frequency_hz`` are NaN where unknown.

    ``group`` names the clips that must stay on one side of a train/test split (a hand-over, or one imported
    recording); ``source`` and ``start_sample`` say where an imported clip was cut from.
    """

    clip_id: str
    capsule_id: str
    material: str
    weight_g: float
    handover: int
    shake_index: int
    angle_deg: float
    frequency_hz: float
    backend: str
    sample_rate: int
    channels: int
    n_samples: int
    file: str
    sha256: str
    group: str
    source: str = ""
    start_sample: int = 0

    def to_csv(self) -> dict[str, str]:
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            out[f.name] = "" if isinstance(value, float) and math.isnan(value) else str(value)
        return out

    @classmethod
    def from_csv(cls, record: dict[str, str], *, where: str) -> ClipRow:
        """Parse one manifest row; ``where`` (file and row number) goes into every error."""
        values = {}
        for f in fields(cls):
            text = (record.get(f.name) or "").strip()
            try:
                if f.type == "float":
                    values[f.name] = float(text) if text else math.nan
                elif f.type == "int":
                    values[f.name] = int(text)
                else:
                    values[f.name] = text
            except ValueError:
                raise DatasetError(f"{where}: field {f.name!r} is not a valid {f.type}: {text!r}") from None
            if f.type == "str" and f.name not in ("source",) and not text:
                raise DatasetError(f"{where}: field {f.name!r} is empty")
        return cls(**values)
