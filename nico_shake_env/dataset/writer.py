"""Writing datasets: atomic, resumable, streaming to disk, and never touching a file it did not write."""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import soundfile as sf

from .format import (
    FORMAT_VERSION,
    MANIFEST_COLUMNS,
    ClipRow,
    DatasetError,
    check_clip_id,
    check_info,
    read_info,
    sha256_of,
)
from .sources import samples_sha256

__all__ = ["DatasetWriter", "write_manifest"]

SUBTYPES = {"flac": "PCM_24", "wav": "FLOAT"}
_SHOWN = 10  # files named in a refusal
_SKELETON = {"audio", "dataset.json", "dataset.json.tmp", "manifest.csv", "manifest.csv.tmp"}  # before any clip


class DatasetWriter:
    """Adds clips to a dataset folder, one at a time.

    A clip is written under a temporary name and renamed; its manifest row is appended (and flushed) only
    after, so a killed run never leaves a row pointing at a partial file.

    The writer starts only in a missing or empty folder, or in a dataset folder it can resume: one whose
    ``dataset.json`` equals ``info`` (except ``"materials"``, which may grow) and whose ``audio/`` holds only
    files its manifest lists and files named for clips of the current plan (``is_planned(clip_id)``), whole
    (``<clip_id>.flac``) or the writer's temporaries (``<clip_id>.flac.tmp``). Anything else is refused before
    anything is written, naming the files. On resume the temporaries and the plan's unlisted clips (renamed, but
    killed before their row) are removed, and a torn last row (no newline, or a row whose file is absent or fails
    its sha256) is dropped so that its clip is made again; a bad row anywhere else is refused. Files outside
    ``audio/`` are left alone.

    Parameters
    ----------
    root : path
    info : dict
        What holds for the whole set; ``format_version`` is added.
    audio_format : ``"flac"`` (24-bit) or ``"wav"`` (float32)
    is_planned : callable, optional
        Whether a clip id is one this run may write (default: none is).
    """

    def __init__(self, root: str | Path, info: dict, *, audio_format: str = "flac",
                 is_planned: Callable[[str], bool] | None = None) -> None:
        self._settle(root, info, audio_format)
        rows, torn, stale = self._resumable(is_planned or (lambda clip_id: False))
        # from here on the folder is known to be ours (or empty): write
        self.root.mkdir(parents=True, exist_ok=True)
        self._write_info()
        if torn or not self._manifest.exists():
            self._rewrite_manifest(rows)
        (self.root / "audio").mkdir(exist_ok=True)
        for path in stale:
            path.unlink()
        self.rows: dict[str, ClipRow] = {row.clip_id: row for row in rows}

    @classmethod
    def existing(cls, root: str | Path, info: dict, *, audio_format: str = "flac",
                 is_planned: Callable[[str], bool] | None = None) -> list[ClipRow]:
        """The rows a writer opened with these arguments would keep, checked as it checks them (the same
        refusals), with nothing written or removed: what a caller compares with its plan before writing."""
        probe = cls.__new__(cls)
        probe._settle(root, info, audio_format)
        return probe._resumable(is_planned or (lambda clip_id: False))[0]

    def _settle(self, root: str | Path, info: dict, audio_format: str) -> None:
        if audio_format not in SUBTYPES:
            raise ValueError(f"audio_format must be one of {sorted(SUBTYPES)}, got {audio_format!r}")
        self.root = Path(root)
        self.audio_format = audio_format
        self.info = check_info({"format_version": FORMAT_VERSION, "audio_format": audio_format, "audio": "present",
                                **info}, where=f"{root}: the dataset's settings")
        self._manifest = self.root / "manifest.csv"

    @property
    def done(self):
        """The clip ids already written (a set-like view)."""
        return self.rows.keys()

    # ---- opening: refuse before writing --------------------------------------------------------------------
    def _resumable(self, planned: Callable[[str], bool]) -> tuple[list[ClipRow], bool, list[Path]]:
        """Check the folder: (the manifest's rows to keep, whether its last row was torn, files to remove)."""
        if self.root.exists() and not self.root.is_dir():
            raise DatasetError(f"{self.root}: is a file, not a folder; give --out a new or empty folder")
        if links := [p.name for p in (self.root / n for n in _SKELETON) if p.is_symlink()]:
            raise DatasetError(f"{self.root}: {links} are links, which would write outside the folder; nothing was "
                               "written: give a new or empty folder")
        audio = self.root / "audio"
        clips = sorted(audio.iterdir()) if audio.is_dir() else []
        if not self.root.exists():
            return [], False, []
        # a manifest with rows is a dataset, even with no clip in audio/ (a referencing import's has none)
        rows = self._manifest.is_file() and len(self._manifest.read_bytes().splitlines()) > 1
        if not clips and not rows and all(p.name in _SKELETON for p in self.root.iterdir()):
            return [], False, []  # new, empty, or what a run killed before its first clip left
        info_path = self.root / "dataset.json"
        if not info_path.is_file():
            raise DatasetError(f"{self.root}: not empty and not a dataset (no dataset.json); it holds "
                               f"{_names(self.root.iterdir())}. Nothing was written: give a new or empty folder")
        old = read_info(info_path)
        old.setdefault("audio_format", self.audio_format)  # written before dataset.json recorded the format
        old.setdefault("audio", "present")
        if _comparable(old) != _comparable(self.info):
            raise DatasetError(f"{info_path}: cannot resume, the dataset was made with other settings: "
                               f"{_differences(old, self.info)}. Nothing was written: give a new or empty folder")
        grown = list(old.get("materials", []))  # the labels already written keep their places
        self.info["materials"] = grown + [m for m in self.info.get("materials", []) if m not in grown]
        if not self._manifest.is_file() and not clips:
            return [], False, []
        if not self._manifest.is_file():
            raise DatasetError(f"{self._manifest}: missing, though {info_path} is there, so the clips in audio/ "
                               "cannot be told apart from other files; nothing was written or removed. Restore "
                               "manifest.csv, or give a new or empty folder")
        rows, torn = self._read_manifest()
        listed = {Path(row.file).name for row in rows}
        stale, foreign = [], []
        for path in clips:
            if path.name in listed:
                continue
            suffix = f".{self.audio_format}"
            clip_id = path.name.removesuffix(".tmp").removesuffix(suffix)
            own = path.is_file() and path.name in (clip_id + suffix, clip_id + suffix + ".tmp") and planned(clip_id)
            (stale if own else foreign).append(path)
        if foreign:
            raise DatasetError(f"{audio}: holds {len(foreign)} files the manifest does not list and this run would "
                               f"not write: {_names(foreign)}. Nothing was written or removed: move them out, or "
                               "give a new or empty folder")
        return rows, torn, stale

    def _read_manifest(self) -> tuple[list[ClipRow], bool]:
        """The manifest's rows and whether the last was torn (dropped); any other bad row is refused."""
        raw = self._manifest.read_bytes()
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise DatasetError(f"{self._manifest}: not UTF-8 text; nothing was written") from None
        lines = text.splitlines(keepends=True)
        if not lines or next(csv.reader([lines[0]])) != list(MANIFEST_COLUMNS):
            raise DatasetError(f"{self._manifest}: its header is not this version's columns {list(MANIFEST_COLUMNS)}; "
                               "nothing was written")
        rows, torn = [], False
        for number, line in enumerate(lines[1:], start=2):
            last = number == len(lines)
            where = f"{self._manifest}, row {number}"
            try:
                if not line.endswith("\n"):
                    raise DatasetError(f"{where}: no newline")
                record = next(csv.DictReader(io.StringIO(lines[0] + line)))
                row = ClipRow.from_csv(record, where=where)
                path = self.root / row.file
                if row.file != f"audio/{row.clip_id}.{self.audio_format}":
                    raise DatasetError(f"{where}: field 'file' {row.file!r} is not the writer's name for its clip")
                if self.info["audio"] != "referenced" and (not path.is_file() or sha256_of(path) != row.sha256):
                    raise DatasetError(f"{where}: its file is absent or fails its sha256")
            except (DatasetError, StopIteration) as exc:
                if not last:
                    raise DatasetError(f"{exc}; only a torn last row is dropped on resume: repair the manifest, "
                                       "or give a new or empty folder") from None
                torn = True
                continue
            rows.append(row)
        return rows, torn

    # ---- writing ---------------------------------------------------------------------------------------------
    def _write_info(self) -> None:
        tmp = self.root / "dataset.json.tmp"
        tmp.write_text(json.dumps(self.info, indent=2, sort_keys=True) + "\n")
        os.replace(tmp, self.root / "dataset.json")

    def _rewrite_manifest(self, rows: Iterable[ClipRow]) -> None:
        write_manifest(self._manifest, rows)

    def add_material(self, material: str) -> None:
        """Extend the label list (imported datasets learn theirs as they go)."""
        materials = list(self.info.get("materials", []))
        if material not in materials:
            self.info["materials"] = materials + [material]
            self._write_info()

    def set_materials(self, materials: list[str]) -> None:
        """Replace the label list (an import whose labels changed); every clip's material must be in it."""
        if missing := sorted({row.material for row in self.rows.values()} - set(materials)):
            raise DatasetError(f"{self.root}: materials {missing} of written clips are not in {materials}")
        self.info["materials"] = list(materials)
        self._write_info()

    def discard(self, clip_ids: Iterable[str]) -> None:
        """Remove clips this writer's dataset holds (their rows, then their files), e.g. to import a changed
        source again."""
        gone = [self.rows.pop(c) for c in set(clip_ids) & set(self.rows)]
        if gone:
            self._rewrite_manifest(self.rows.values())
            for row in gone:
                (self.root / row.file).unlink(missing_ok=True)

    def add(self, audio: np.ndarray, sample_rate: int, **fields) -> ClipRow:
        """Write one clip of ``audio`` (samples, channels) and append its row; returns the row. In a dataset whose
        ``info["audio"]`` is ``"referenced"`` only the row is written, its ``sha256`` that of the samples
        (:func:`~.sources.samples_sha256`): the clip is read from its source again.

        ``fields`` are the manifest columns that are not derived from the audio (clip_id, capsule_id,
        material, weight_g, handover, shake_index, angle_deg, frequency_hz, backend, group, [source,
        start_sample, source_sha256, noise_gain, room_level_dbfs]).
        """
        clip_id = fields["clip_id"]
        check_clip_id(clip_id, where=f"clip {clip_id!r}")
        if clip_id in self.rows:
            raise DatasetError(f"{self._manifest}: clip {clip_id!r} is already in the dataset")
        audio = np.asarray(audio, dtype=np.float32)
        if audio.ndim != 2 or audio.shape[0] == 0 or not np.isfinite(audio).all():
            raise DatasetError(f"clip {clip_id!r}: audio must be finite with shape (samples > 0, channels)")
        if self.audio_format == "flac" and np.abs(audio).max() > 1.0:
            raise DatasetError(f"clip {clip_id!r}: samples beyond full scale ({np.abs(audio).max():.3g}) would be "
                               "clipped by 24-bit FLAC; scale or clip the audio first, or use audio_format='wav'")
        if "materials" in self.info and fields["material"] not in self.info["materials"]:
            raise DatasetError(f"clip {clip_id!r}: material {fields['material']!r} is not in the dataset's "
                               f"materials {self.info['materials']}: add_material() first")
        name = f"{clip_id}.{self.audio_format}"
        final = self.root / "audio" / name
        shape = {"sample_rate": int(sample_rate), "channels": audio.shape[1], "n_samples": audio.shape[0],
                 "file": f"audio/{name}"}
        if self.info["audio"] == "referenced":  # the clip stays in its source: only its row is written
            row = ClipRow(**shape, sha256=samples_sha256(audio), **fields)
            row.check(where=f"clip {clip_id!r}")
        else:
            tmp = final.with_name(name + ".tmp")
            sf.write(tmp, audio, sample_rate, subtype=SUBTYPES[self.audio_format], format=self.audio_format.upper())
            row = ClipRow(**shape, sha256=sha256_of(tmp), **fields)
            row.check(where=f"clip {clip_id!r}")
            os.replace(tmp, final)
        with self._manifest.open("a", newline="") as f:
            csv.DictWriter(f, MANIFEST_COLUMNS).writerow(row.to_csv())
            f.flush()
            os.fsync(f.fileno())
        self.rows[clip_id] = row
        return row


def _comparable(info: dict) -> dict:
    return {k: v for k, v in info.items() if k != "materials"}


def _differences(old: dict, new: dict) -> str:
    keys = sorted(k for k in set(_comparable(old)) | set(_comparable(new)) if old.get(k) != new.get(k))
    return "; ".join(f"{k}: {old.get(k)!r} there, {new.get(k)!r} now" for k in keys)


def _names(paths: Iterable[Path]) -> str:
    names = sorted(p.name for p in paths)
    return ", ".join(names[:_SHOWN]) + (f" and {len(names) - _SHOWN} more" if len(names) > _SHOWN else "")


def write_manifest(path: Path, rows: Iterable[ClipRow]) -> None:
    """Write ``rows`` as the manifest ``path``, through ``manifest.csv.tmp`` beside it and a rename: a reader sees
    the old manifest or the new one, never half of it."""
    tmp = path.with_name("manifest.csv.tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, MANIFEST_COLUMNS)
        writer.writeheader()
        writer.writerows(row.to_csv() for row in rows)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
