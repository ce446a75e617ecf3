"""Writing datasets: atomic, resumable, streaming to disk."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np
import soundfile as sf

from .format import FORMAT_VERSION, MANIFEST_COLUMNS, ClipRow, DatasetError, sha256_of

__all__ = ["DatasetWriter"]

SUBTYPES = {"flac": "PCM_24", "wav": "FLOAT"}


class DatasetWriter:
    """Adds clips to a dataset folder, one at a time.

    A clip is written under a temporary name and renamed; its manifest row is appended (and flushed) only
    after, so a killed run never leaves a row pointing at a partial file. Opening an existing folder
    resumes it: ``done`` holds the clip ids already written, stray temporary or unlisted files are removed,
    and ``info`` must equal the ``dataset.json`` already there (except ``"materials"``, which may grow).

    Parameters
    ----------
    root : path
    info : dict
        What holds for the whole set; ``format_version`` is added.
    audio_format : ``"flac"`` (24-bit) or ``"wav"`` (float32)
    """

    def __init__(self, root: str | Path, info: dict, *, audio_format: str = "flac") -> None:
        if audio_format not in SUBTYPES:
            raise ValueError(f"audio_format must be one of {sorted(SUBTYPES)}, got {audio_format!r}")
        self.root = Path(root)
        self.audio_format = audio_format
        self.info = {"format_version": FORMAT_VERSION, "audio_format": audio_format, **info}
        (self.root / "audio").mkdir(parents=True, exist_ok=True)
        info_path = self.root / "dataset.json"
        if info_path.exists():
            old = json.loads(info_path.read_text())
            old.setdefault("audio_format", audio_format)  # written before dataset.json recorded the format
            if _comparable(old) != _comparable(self.info):
                raise DatasetError(f"{info_path}: cannot resume, the dataset was made with other settings: "
                                   f"{_comparable(old)} != {_comparable(self.info)}")
            grown = list(old.get("materials", []))  # the labels already written keep their places
            self.info["materials"] = grown + [m for m in self.info.get("materials", []) if m not in grown]
        self._write_info()
        self._manifest = self.root / "manifest.csv"
        self.done: set[str] = set()
        listed: set[str] = set()
        if self._manifest.exists():
            with self._manifest.open(newline="") as f:
                for row in csv.DictReader(f):
                    self.done.add(row["clip_id"])
                    listed.add(Path(row["file"]).name)
        else:
            with self._manifest.open("w", newline="") as f:
                csv.writer(f).writerow(MANIFEST_COLUMNS)
        for path in (self.root / "audio").iterdir():
            if path.name not in listed:
                path.unlink()  # a partial file of a killed run, or a clip whose row was never appended

    def _write_info(self) -> None:
        tmp = self.root / "dataset.json.tmp"
        tmp.write_text(json.dumps(self.info, indent=2, sort_keys=True) + "\n")
        os.replace(tmp, self.root / "dataset.json")

    def add_material(self, material: str) -> None:
        """Extend the label list (imported datasets learn theirs as they go)."""
        materials = list(self.info.get("materials", []))
        if material not in materials:
            self.info["materials"] = materials + [material]
            self._write_info()

    def add(self, audio: np.ndarray, sample_rate: int, **fields) -> ClipRow:
        """Write one clip of ``audio`` (samples, channels) and append its row; returns the row.

        ``fields`` are the manifest columns that are not derived from the audio (clip_id, capsule_id,
        material, weight_g, handover, shake_index, angle_deg, frequency_hz, backend, group, [source,
        start_sample]).
        """
        clip_id = fields["clip_id"]
        if clip_id in self.done:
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
        tmp = final.with_name(name + ".tmp")
        sf.write(tmp, audio, sample_rate, subtype=SUBTYPES[self.audio_format], format=self.audio_format.upper())
        os.replace(tmp, final)
        row = ClipRow(sample_rate=int(sample_rate), channels=audio.shape[1], n_samples=audio.shape[0],
                      file=f"audio/{name}", sha256=sha256_of(final), **fields)
        with self._manifest.open("a", newline="") as f:
            csv.DictWriter(f, MANIFEST_COLUMNS).writerow(row.to_csv())
            f.flush()
            os.fsync(f.fileno())
        self.done.add(clip_id)
        return row


def _comparable(info: dict) -> dict:
    return {k: v for k, v in info.items() if k != "materials"}
