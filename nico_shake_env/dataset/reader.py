"""Reading datasets, checking what is read: every problem names the file, the row and the field."""

from __future__ import annotations

import csv
import hashlib
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import soundfile as sf

from .embeddings_file import cache_files, read_embeddings
from .format import (
    MANIFEST_COLUMNS,
    ClipRow,
    DatasetError,
    Target,
    audio_present,
    check_info,
    inside,
    read_info,
    recorded_sim_version,
)
from .sources import clip_of, samples_sha256, source_audio

__all__ = ["Dataset", "Verified", "open_dataset"]

V1_COLUMNS = MANIFEST_COLUMNS[: MANIFEST_COLUMNS.index("start_sample") + 1]


@dataclass(frozen=True)
class Verified:
    """What :meth:`Dataset.verify` checked: ``clips`` rows, ``read`` audio files read and checked, ``absent``
    audio files not there (only a dataset of embeddings may lack them), ``embeddings`` files checked against their
    sidecars."""

    clips: int
    read: int
    absent: int
    embeddings: int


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
    has_audio : bool
        False for a dataset of shake embeddings without audio (``dataset.json``'s ``"audio": "absent"``).
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        info_path = self.root / "dataset.json"
        manifest = self.root / "manifest.csv"
        for path in (info_path, manifest):
            if not path.is_file():
                raise DatasetError(f"{path}: missing; a dataset folder holds dataset.json, manifest.csv, audio/")
        self.info = check_info(read_info(info_path), where=str(info_path))
        version = self.info["format_version"]
        self.has_audio = audio_present(self.info)
        self.referenced = self.info.get("audio") == "referenced"
        self._source: tuple[Path, str, np.ndarray] | None = None  # the last source read (clips come in its order)
        backend = self.info.get("backend")
        self.materials = tuple(self.info.get("materials", ()))
        self.target = Target.of(self.info, where=str(info_path))
        self.sample_rate = self.info.get("sample_rate")
        self._resolved = self.root.resolve()
        self.rows: list[ClipRow] = []
        self._line: dict[str, int] = {}
        raw = manifest.read_bytes()
        self._manifest_sha256 = hashlib.sha256(raw).hexdigest()  # of the rows read, however the file changes later
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise DatasetError(f"{manifest}: not UTF-8 text ({e})") from None
        reader = csv.DictReader(io.StringIO(text))
        columns = MANIFEST_COLUMNS if version == 2 else V1_COLUMNS
        if missing := [c for c in columns if c not in (reader.fieldnames or ())]:
            raise DatasetError(f"{manifest}: missing columns {missing}")
        if twice := sorted({c for c in reader.fieldnames if reader.fieldnames.count(c) > 1}):
            raise DatasetError(f"{manifest}: columns {twice} appear more than once in the header")
        self._files: dict[Path, int] = {}
        try:
            for record in reader:
                line = reader.line_num  # the line the row ends on: a blank line before it counts
                if None in record:
                    raise DatasetError(f"{manifest}, row {line}: more fields than the header's "
                                       f"{len(reader.fieldnames)}")
                self._add(ClipRow.from_csv(record, where=f"{manifest}, row {line}"), line, backend)
        except csv.Error as e:
            raise DatasetError(f"{manifest}, row {reader.line_num}: not CSV ({e})") from None

    def _add(self, row: ClipRow, line: int, backend: str | None) -> None:
        """Check one parsed row against the set and keep it."""
        where = f"{self.root / 'manifest.csv'}, row {line}"
        if row.clip_id in self._line:
            raise DatasetError(f"{where}: duplicate clip_id {row.clip_id!r} (first at row {self._line[row.clip_id]})")
        if row.material not in self.materials:
            raise DatasetError(f"{where}: unknown material {row.material!r}; dataset.json lists "
                               f"{list(self.materials)}")
        if backend is not None and row.backend != backend:
            raise DatasetError(f"{where}: field 'backend' is {row.backend!r}, but dataset.json says {backend!r}")
        if self.sample_rate is not None and row.sample_rate != self.sample_rate:
            raise DatasetError(f"{where}: sample_rate {row.sample_rate} but the dataset's is {self.sample_rate}")
        path = inside(self._resolved, row.file, where=where)
        if path in self._files:
            raise DatasetError(f"{where}: field 'file' {row.file!r} is row {self._files[path]}'s file too; every clip "
                               "has its own")
        if self.has_audio and not self.referenced and not path.is_file():
            raise DatasetError(f"{where}: file {row.file!r} is missing")
        self._files[path] = line
        self._line[row.clip_id] = line
        self.rows.append(row)

    @property
    def manifest_sha256(self) -> str:
        """sha256 of ``manifest.csv`` as read: what a sensing core's fingerprint names as its training data."""
        return self._manifest_sha256

    @property
    def sim_version(self) -> str | None:
        """The simulator version the clips were recorded with; None for robot or imported audio."""
        return recorded_sim_version(self.info)

    def __len__(self) -> int:
        return len(self.rows)

    def audio(self, index: int) -> np.ndarray:
        """The checked audio of clip ``index``: float32 (n_samples, channels)."""
        if self.referenced:
            return self._referenced_audio(index)
        row = self.rows[index]
        path = inside(self._resolved, row.file, where=self.where(index))
        where = f"{self.where(index)} ({path})"
        if not self.has_audio and not path.is_file():
            command = self.info.get("record_command", "python -m nico_shake_env.record ...")
            raise DatasetError(f"{where}: this dataset holds shake embeddings and no audio; record its audio with "
                               f"`{command}`")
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

    def _source_path(self, index: int) -> Path:
        """Where a referencing dataset's clip ``index`` is cut from: its ``source`` in the imported folder."""
        name = self.rows[index].source
        if not name or "/" in name or "\\" in name or name in (".", ".."):
            raise DatasetError(f"{self.where(index)}: field 'source' {name!r} is not a file name of the imported "
                               "folder")
        return Path(self.info["backend_settings"]["source"]) / name

    def _referenced_audio(self, index: int) -> np.ndarray:
        """Clip ``index`` cut from its source as the import cut it, the source checked against its sha256 and the
        clip against its samples' sha256."""
        row, path = self.rows[index], self._source_path(index)
        where = f"{self.where(index)} ({path})"
        if self._source is None or self._source[0] != path:
            if not path.is_file():
                raise DatasetError(f"{where}: the source recording is missing; this dataset references its sources "
                                   "where they were imported from: put it back, or import again")
            channels = self.info["backend_settings"].get("channels")
            audio, digest = source_audio(path, row.sample_rate, None if channels is None else tuple(channels))
            self._source = (path, digest, audio)
        _, digest, audio = self._source
        if digest != row.source_sha256:
            raise DatasetError(f"{where}: the source recording changed since it was imported (sha256); import it "
                               "again (--on-change reimport)")
        clip = clip_of(audio, row.start_sample, row.n_samples)
        if samples_sha256(clip) != row.sha256:
            raise DatasetError(f"{where}: the clip cut from the source is not the one imported (sha256 of its samples)"
                               "; import it again")
        return clip

    def audio_on_disk(self, index: int) -> bool:
        """Whether clip ``index``'s audio file (or, referenced, its source) is there (always, for a dataset with
        audio)."""
        if self.referenced:
            return self._source_path(index).is_file()
        return inside(self._resolved, self.rows[index].file, where=self.where(index)).is_file()

    def verify(self) -> Verified:
        """Read and check every audio file there is (in a dataset with audio every one must be there) and every
        embeddings file of this manifest."""
        present = [i for i in range(len(self)) if self.audio_on_disk(i)]
        for i in present:
            self.audio(i)
        caches = cache_files(self.root, self.manifest_sha256)
        for path in caches:
            read_embeddings(path, manifest_sha256=self.manifest_sha256, clips=self._line.keys())
        return Verified(len(self), len(present), len(self) - len(present), len(caches))

    def where(self, index: int) -> str:
        """Where row ``index`` is, for error messages: ``"<manifest>, row N (clip id)"``."""
        clip_id = self.rows[index].clip_id
        return f"{self.root / 'manifest.csv'}, row {self._line[clip_id]} ({clip_id})"


def open_dataset(root: str | Path) -> Dataset:
    """Open and check the dataset in folder ``root``."""
    return Dataset(root)
