"""Reading datasets, checking what is read: every problem names the file, the row and the field."""

from __future__ import annotations

import csv
import hashlib
import io
import json
from pathlib import Path

import numpy as np
import soundfile as sf

from .format import FORMAT_VERSION, MANIFEST_COLUMNS, ClipRow, DatasetError, Target, recorded_sim_version, sha256_of

__all__ = ["Dataset", "open_dataset"]


class Dataset:
    """A dataset folder, its manifest parsed and checked; audio is read (and checked) on demand.

    Attributes
    ----------
    root : Path
    info : dict
        ``dataset.json``.
    rows : list of ClipRow
    materials : tuple of str
        The label list, in order.
    target : Target
        What the ``weight_g`` column holds (name and unit; grams by default).
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        info_path = self.root / "dataset.json"
        manifest = self.root / "manifest.csv"
        for path in (info_path, manifest):
            if not path.is_file():
                raise DatasetError(f"{path}: missing; a dataset folder holds dataset.json, manifest.csv, audio/")
        try:
            self.info = json.loads(info_path.read_text())
        except json.JSONDecodeError as e:
            raise DatasetError(f"{info_path}: not valid JSON ({e})") from None
        if self.info.get("format_version") != FORMAT_VERSION:
            raise DatasetError(f"{info_path}: format_version {self.info.get('format_version')!r}, "
                               f"this code reads {FORMAT_VERSION}")
        self.materials = tuple(self.info.get("materials", ()))
        self.target = Target.of(self.info, where=str(info_path))
        self.sample_rate = self.info.get("sample_rate")
        self.rows: list[ClipRow] = []
        seen: dict[str, int] = {}
        with manifest.open(newline="") as f:
            reader = csv.DictReader(f)
            missing = [c for c in MANIFEST_COLUMNS if c not in (reader.fieldnames or ())]
            if missing:
                raise DatasetError(f"{manifest}: missing columns {missing}")
            for line, record in enumerate(reader, start=2):
                where = f"{manifest}, row {line}"
                row = ClipRow.from_csv(record, where=where)
                if row.clip_id in seen:
                    raise DatasetError(f"{where}: duplicate clip_id {row.clip_id!r} (first at row {seen[row.clip_id]})")
                if row.material not in self.materials:
                    raise DatasetError(f"{where}: unknown material {row.material!r}; dataset.json lists "
                                       f"{list(self.materials)}")
                if self.sample_rate is not None and row.sample_rate != self.sample_rate:
                    raise DatasetError(f"{where}: sample_rate {row.sample_rate} but the dataset's is "
                                       f"{self.sample_rate}")
                if not (self.root / row.file).is_file():
                    raise DatasetError(f"{where}: file {row.file!r} is missing")
                seen[row.clip_id] = line
                self.rows.append(row)
        self._line = {row.clip_id: seen[row.clip_id] for row in self.rows}

    @property
    def manifest_sha256(self) -> str:
        """sha256 of ``manifest.csv``: what a sensing core's fingerprint names as its training data."""
        return sha256_of(self.root / "manifest.csv")

    @property
    def sim_version(self) -> str | None:
        """The simulator version the clips were recorded with; None for robot or imported audio."""
        return recorded_sim_version(self.info)

    def __len__(self) -> int:
        return len(self.rows)

    def audio(self, index: int) -> np.ndarray:
        """The checked audio of clip ``index``: float32 (n_samples, channels)."""
        row = self.rows[index]
        path = self.root / row.file
        where = f"{self.root / 'manifest.csv'}, row {self._line[row.clip_id]} ({path})"
        data = path.read_bytes()
        if hashlib.sha256(data).hexdigest() != row.sha256:
            raise DatasetError(f"{where}: sha256 does not match the manifest (file changed or damaged)")
        try:
            audio, rate = sf.read(io.BytesIO(data), dtype="float32", always_2d=True)
        except (sf.LibsndfileError, RuntimeError) as e:
            raise DatasetError(f"{where}: unreadable audio ({e})") from None
        if rate != row.sample_rate:
            raise DatasetError(f"{where}: file's sample rate is {rate}, the manifest says {row.sample_rate}")
        if audio.shape[1] != row.channels:
            raise DatasetError(f"{where}: file has {audio.shape[1]} channels, the manifest says {row.channels}")
        if audio.shape[0] != row.n_samples:
            raise DatasetError(f"{where}: file has {audio.shape[0]} samples, the manifest says {row.n_samples} "
                               "(truncated?)")
        if not np.isfinite(audio).all():
            raise DatasetError(f"{where}: NaN or inf samples")
        return audio

    def verify(self) -> None:
        """Read and check every clip."""
        for i in range(len(self)):
            self.audio(i)

    def where(self, index: int) -> str:
        """Where row ``index`` is, for error messages: ``"<manifest>, row N (clip id)"``."""
        clip_id = self.rows[index].clip_id
        return f"{self.root / 'manifest.csv'}, row {self._line[clip_id]} ({clip_id})"


def open_dataset(root: str | Path) -> Dataset:
    """Open and check the dataset in folder ``root``."""
    return Dataset(root)
