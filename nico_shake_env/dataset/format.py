"""The dataset format: a folder with ``dataset.json``, ``manifest.csv`` and ``audio/``.

One row of ``manifest.csv`` per clip, the columns of :data:`MANIFEST_COLUMNS`. ``dataset.json`` says what holds
for the whole set (format version, backend and its settings, seed, protocol, the label list in
``materials``, and ``target``: the name and unit of the number the ``weight_g`` column holds). See
``recordings/README.md``.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, fields
from pathlib import Path

__all__ = ["FORMAT_VERSION", "GRAMS", "MANIFEST_COLUMNS", "ClipRow", "DatasetError", "Target", "recorded_sim_version",
           "sha256_of"]

FORMAT_VERSION = 1
MANIFEST_COLUMNS: tuple[str, ...] = (
    "clip_id", "capsule_id", "material", "weight_g", "handover", "shake_index", "angle_deg", "frequency_hz",
    "backend", "sample_rate", "channels", "n_samples", "file", "sha256", "group", "source", "start_sample",
)


class DatasetError(ValueError):
    """A dataset that is not what it says: the message names the file, the row and the field."""


def sha256_of(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class Target:
    """The regression target of a dataset: what the manifest's ``weight_g`` column holds, and in which unit.

    ``dataset.json``'s ``"target": {"name": "matches", "unit": "count"}``; a dataset without it (every one the
    simulator or the robot records) holds the fill weight in grams, :data:`GRAMS`. The column keeps its name
    ``weight_g`` whatever the unit, so datasets of format version 1 read unchanged.
    """

    name: str = "weight"
    unit: str = "g"

    def to_dict(self) -> dict[str, str]:
        return {"name": self.name, "unit": self.unit}

    @classmethod
    def of(cls, info: dict, *, where: str = "dataset.json") -> Target:
        """The target ``info`` (a ``dataset.json``) declares; :data:`GRAMS` when it declares none."""
        raw = info.get("target")
        if raw is None:
            return GRAMS
        if not isinstance(raw, dict) or set(raw) != {"name", "unit"} or not all(
                isinstance(v, str) and v for v in raw.values()):
            raise DatasetError(f"{where}: field 'target' must be {{\"name\": str, \"unit\": str}}, got {raw!r}")
        return cls(raw["name"], raw["unit"])


GRAMS = Target()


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

    ``weight_g`` holds the dataset's regression target (:class:`Target`): grams unless ``dataset.json`` says
    otherwise.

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
