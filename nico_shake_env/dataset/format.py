"""The dataset format: a folder with ``dataset.json``, ``manifest.csv``, ``audio/`` and ``embeddings/``.

One row of ``manifest.csv`` per clip, the columns of :data:`MANIFEST_COLUMNS`. ``dataset.json`` says what holds
for the whole set (format version, backend and its settings, seed, protocol, the label list in
``materials``, ``target``: the name and unit of the number the ``weight_g`` column holds, and ``audio``:
``"present"``, ``"absent"`` for a set that ships shake embeddings only, with the ``record_command`` that makes
its audio, or ``"referenced"`` for an import that cut its clips from the source recordings where they are, checked
against their sha256 at every read). See ``recordings/README.md``.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import dataclass, fields
from pathlib import Path, PurePosixPath

__all__ = ["FORMAT_VERSION", "GRAMS", "MANIFEST_COLUMNS", "READABLE_VERSIONS", "ClipRow", "DatasetError", "Target",
           "audio_present", "check_clip_id", "check_info", "inside", "read_info", "recorded_sim_version", "sha256_of"]

FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)  # version 1 lacks the columns after start_sample and dataset.json's "audio"
MANIFEST_COLUMNS: tuple[str, ...] = (
    "clip_id", "capsule_id", "material", "weight_g", "handover", "shake_index", "angle_deg", "frequency_hz",
    "backend", "sample_rate", "channels", "n_samples", "file", "sha256", "group", "source", "start_sample",
    "source_sha256", "noise_gain", "room_level_dbfs",
)
_OPTIONAL_TEXT = ("source", "source_sha256")
_SHA256 = re.compile(r"[0-9a-f]{64}")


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


def read_info(path: Path) -> dict:
    """A ``dataset.json``: a JSON object in UTF-8; an error names the file."""
    try:
        info = json.loads(path.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatasetError(f"{path}: not JSON in UTF-8 ({exc})") from None
    if not isinstance(info, dict):
        raise DatasetError(f"{path}: not a JSON object but {type(info).__name__}")
    return info


_INFO_TYPES = {  # dataset.json field: (the types it may have, what it must be, said in an error)
    "materials": (list, "a list of distinct non-empty strings"), "backend": (str, "a string"),
    "backend_settings": (dict, "an object"), "sample_rate": (int, "a positive integer"),
    "audio": (str, '"present", "absent" or "referenced"'), "record_command": (str, "a string"),
}


def check_info(info: dict, *, where: str) -> dict:
    """Refuse a ``dataset.json`` this code cannot read or whose fields have the wrong types; returns ``info``."""
    if isinstance(info.get("format_version"), bool) or info.get("format_version") not in READABLE_VERSIONS:
        raise DatasetError(f"{where}: format_version {info.get('format_version')!r}, this code reads "
                           f"{list(READABLE_VERSIONS)}")
    for name, (kind, what) in _INFO_TYPES.items():
        value = info.get(name)
        if value is None and name != "backend_settings" or name not in info:
            continue
        good = isinstance(value, kind) and not isinstance(value, bool)
        if name == "materials":
            good = good and all(isinstance(m, str) and m for m in value) and len(set(value)) == len(value)
        elif name == "sample_rate":
            good = good and value > 0
        elif name == "audio":
            good = value in ("present", "absent", "referenced")
        if not good:
            raise DatasetError(f"{where}: field {name!r} must be {what}, got {value!r}")
    if info.get("backend") == "sim" and recorded_sim_version(info) is None:
        raise DatasetError(f"{where}: a simulated dataset without backend_settings.sim_version: which simulator "
                           "made it is unknown; record it again (python -m nico_shake_env.record)")
    return info


def audio_present(info: dict) -> bool:
    """Whether a ``dataset.json`` says its clips' audio can be read: in ``audio/``, or ``"referenced"`` in the
    source recordings (``"absent"``: shake embeddings only)."""
    return info.get("audio", "present") in ("present", "referenced")


def check_clip_id(clip_id: str, *, where: str) -> None:
    """Refuse a clip id that could not be a file name of ``audio/`` (a separator, a leading dot, a control char)."""
    if not clip_id or clip_id.startswith(".") or any(c in clip_id for c in "/\\") or not clip_id.isprintable():
        raise DatasetError(f"{where}: field 'clip_id' {clip_id!r} cannot name a file: no '/', '\\', leading '.' "
                           "or control characters")


def inside(root: Path, file: str, *, where: str) -> Path:
    """The path of a manifest row's ``file`` under ``root`` (resolved), refused unless ``file`` is a relative POSIX
    path without ``..`` whose resolved path (symlinks followed) lies under ``root``'s; the message does not depend
    on whether the path exists, so a manifest cannot probe the disk."""
    posix = PurePosixPath(file)
    resolved = (root / posix).resolve()
    if ("\\" in file or posix.is_absolute() or ".." in posix.parts or not posix.parts
            or not resolved.is_relative_to(root) or resolved == root):
        raise DatasetError(f"{where}: field 'file' {file!r} is not a relative path inside the dataset folder")
    return resolved


def recorded_sim_version(info: dict) -> str | None:
    """The simulator version a ``dataset.json`` says its clips were recorded with; None for robot or imported
    audio."""
    if info.get("backend") != "sim":
        return None
    version = (info.get("backend_settings") or {}).get("sim_version")
    return None if version is None else str(version)


@dataclass(frozen=True)
class ClipRow:
    """One clip of a dataset. ``weight_g``, ``angle_deg`` and ``frequency_hz`` are NaN where unknown.

    ``weight_g`` holds the dataset's regression target (:class:`Target`): grams unless ``dataset.json`` says
    otherwise.

    ``group`` names the clips that must stay on one side of a train/test split (a hand-over, or one imported
    recording); ``source``, ``start_sample`` and ``source_sha256`` say where an imported clip was cut from.
    ``noise_gain`` (the external noise mixed in, 0-1) and ``room_level_dbfs`` (the level of the room heard before
    the first shake) are the hand-over's conditions, NaN where there are none.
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
    source_sha256: str = ""
    noise_gain: float = math.nan
    room_level_dbfs: float = math.nan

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
                if f.type in ("float", "int") and "_" in text:  # Python's int() and float() read 4_5 as 45
                    raise ValueError(text)
                if f.type == "float":
                    values[f.name] = float(text) if text else math.nan
                    if text and not math.isfinite(values[f.name]):  # "nan" or "inf" written out: unknown is empty
                        raise ValueError(text)
                elif f.type == "int":
                    values[f.name] = int(text)
                else:
                    values[f.name] = text
            except ValueError:
                raise DatasetError(f"{where}: field {f.name!r} is not a valid {f.type}: {text!r}") from None
            if f.type == "str" and f.name not in _OPTIONAL_TEXT and not text:
                raise DatasetError(f"{where}: field {f.name!r} is empty")
            if not text.isprintable():
                raise DatasetError(f"{where}: field {f.name!r} holds control characters: {text!r}")
        row = cls(**values)
        row.check(where=where)
        return row

    def check(self, *, where: str) -> None:
        """Refuse values no clip can have; ``where`` goes into the message, with the field."""
        check_clip_id(self.clip_id, where=where)
        ranges = {  # field: (least, greatest, NaN allowed: unknown); the least is excluded for a frequency
            "weight_g": (0, math.inf, True), "angle_deg": (-360, 360, True), "frequency_hz": (0, math.inf, True),
            "noise_gain": (0, 1, True), "room_level_dbfs": (-math.inf, math.inf, True),
            "handover": (0, math.inf, False), "shake_index": (0, math.inf, False), "sample_rate": (1, math.inf, False),
            "channels": (1, math.inf, False), "n_samples": (1, math.inf, False), "start_sample": (0, math.inf, False),
        }
        for name, (least, greatest, nan_ok) in ranges.items():
            value = getattr(self, name)
            if nan_ok and isinstance(value, float) and math.isnan(value):
                continue
            above = value > least if name == "frequency_hz" else value >= least
            if not (math.isfinite(value) and above and value <= greatest):
                span = f"{'>' if name == 'frequency_hz' else '>='} {least}" + (
                    f" and <= {greatest}" if math.isfinite(greatest) else "")
                raise DatasetError(f"{where}: field {name!r} is {value!r}; it must be finite, {span}"
                                   + (", or empty when unknown" if nan_ok else ""))
        for name in ("sha256", "source_sha256"):
            value = getattr(self, name)
            if value and not _SHA256.fullmatch(value):
                raise DatasetError(f"{where}: field {name!r} is not a sha256 (64 lowercase hex digits): {value!r}")
