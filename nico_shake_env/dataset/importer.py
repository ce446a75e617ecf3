"""Import audio recorded elsewhere: ``python -m nico_shake_env.dataset.importer SRC --out DIR [...]``.

Every WAV/FLAC file in ``SRC`` becomes clips of the dataset: resampled to the dataset's rate, mapped to its
two channels (mono is duplicated, extra channels dropped, or ``--channels 1,0`` to pick), and cut into
clips of ``--clip-s`` seconds every ``--hop-s`` (a tail shorter than a clip is dropped and counted in the
summary; a file shorter than one clip gives one clip, padded with silence). All clips of one file share a
``group``, so splits keep a recording on one side.

Each file's labels come from a CSV (``--labels``) or from a regular expression over file names
(``--pattern``) whose named groups are the same columns:

- ``material``: the label (or ``--material NAME`` for every file, e.g. a dataset of one material);
- the regression target: column ``weight_g`` (grams) by default, or the column ``--target COLUMN:UNIT``
  names (``--target matches:count``), a number; empty or absent: unknown;
- ``take``: an integer, the take (recording session) a file belongs to, stored as the manifest's
  ``handover``, what ``classifiers.paper --split take`` holds out; absent: each file its own take;
- ``capsule_id``: the container, default the material.
"""

from __future__ import annotations

import argparse
import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import soundfile as sf
from tqdm import tqdm

from ..audio.resample import resample
from ..recording import SAMPLE_RATE
from .format import GRAMS, DatasetError, Target
from .writer import DatasetWriter

__all__ = ["ImportSummary", "import_folder", "main", "parse_target"]

AUDIO_SUFFIXES = (".wav", ".flac")
DEFAULT_CLIP_S = 0.625  # the paper's clips


@dataclass(frozen=True)
class ImportSummary:
    """What an import wrote: ``files`` read, ``clips`` in the dataset, and the ``dropped_tails`` (files whose
    last ``dropped_s`` seconds in all were shorter than a clip and left out)."""

    root: Path
    files: int
    clips: int
    dropped_tails: int
    dropped_s: float

    def __str__(self) -> str:
        return (f"dataset in {self.root}: {self.clips} clips from {self.files} files; {self.dropped_tails} tails "
                f"shorter than a clip dropped ({self.dropped_s:.1f} s of audio)")


def parse_target(text: str | None) -> tuple[str, Target]:
    """``"COLUMN:UNIT"`` -> (the labels' column holding the target, the dataset's :class:`Target`); None: grams
    in ``weight_g``."""
    if text is None:
        return "weight_g", GRAMS
    column, sep, unit = text.partition(":")
    if not (sep and column and unit):
        raise ValueError(f"--target must be COLUMN:UNIT (e.g. matches:count), got {text!r}")
    return column, Target(column, unit)


def _labels_from_csv(path: Path, needed: tuple[str, ...]) -> dict[str, dict[str, str]]:
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        for column in ("file", *needed):
            if column not in (reader.fieldnames or ()):
                raise DatasetError(f"{path}: labels CSV needs a {column!r} column")
        return {row["file"]: row for row in reader}


def _number(label: dict[str, str], column: str, kind: type, path: Path) -> float | int | None:
    """The labels' ``column`` as ``kind`` (None when empty or absent); an error names the file and column."""
    text = (label.get(column) or "").strip()
    if not text:
        return None
    try:
        return kind(text)
    except ValueError:
        raise DatasetError(f"{path}: label {column!r} is not a valid {kind.__name__}: {text!r}") from None


def _label(path: Path, labels: dict | None, pattern: re.Pattern | None) -> dict[str, str]:
    if labels is not None:
        if path.name not in labels:
            raise DatasetError(f"{path}: no label in the labels CSV")
        return labels[path.name]
    match = pattern.fullmatch(path.name)
    if not match:
        raise DatasetError(f"{path}: file name does not match the label pattern {pattern.pattern!r}")
    return match.groupdict()


def _to_rate(audio: np.ndarray, rate: int, target: int) -> np.ndarray:
    if rate == target:
        return audio
    # a full-scale recording overshoots a little when resampled: a recorder clips there
    return np.clip(resample(audio, rate, target), -1.0, 1.0)


def _to_channels(audio: np.ndarray, channels: tuple[int, ...] | None, path: Path) -> np.ndarray:
    if channels is None:
        channels = (0, 0) if audio.shape[1] == 1 else (0, 1)
    if max(channels) >= audio.shape[1]:
        raise DatasetError(f"{path}: has {audio.shape[1]} channels, cannot map {channels}")
    return audio[:, list(channels)]


def import_folder(
    src: str | Path,
    out: str | Path,
    *,
    labels_csv: str | Path | None = None,
    pattern: str | None = None,
    clip_s: float = DEFAULT_CLIP_S,
    hop_s: float | None = None,
    sample_rate: int = SAMPLE_RATE,
    channels: tuple[int, ...] | None = None,
    target: str | None = None,
    material: str | None = None,
    progress: bool = True,
) -> ImportSummary:
    """Import every audio file in ``src`` into the dataset ``out``.

    Parameters
    ----------
    labels_csv, pattern
        Exactly one: a CSV with a ``file`` column, or a regular expression over file names; their columns
        (named groups) are described in the module docstring.
    target : str, optional
        ``"COLUMN:UNIT"``: the column holding the regression target and its unit (default ``weight_g``, grams);
        ``dataset.json`` records it as ``target``.
    material : str, optional
        The material of every file whose labels name none.
    """
    src = Path(src)
    if (labels_csv is None) == (pattern is None):
        raise ValueError("give exactly one of labels_csv or pattern")
    column, declared = parse_target(target)
    labels = _labels_from_csv(Path(labels_csv), () if material else ("material",)) if labels_csv else None
    regex = re.compile(pattern) if pattern else None
    if regex is not None and material is None and "material" not in regex.groupindex:
        raise ValueError(f"pattern {pattern!r} has no (?P<material>...) group: add one or give material")
    files = sorted(p for p in src.iterdir() if p.suffix.lower() in AUDIO_SUFFIXES)
    if not files:
        raise DatasetError(f"{src}: no .wav or .flac files")
    stems = [p.stem for p in files]
    if twins := sorted({p.name for p in files if stems.count(p.stem) > 1}):
        raise DatasetError(f"{src}: {twins} share a name stem, which names their clips and group: rename one")
    hop_s = hop_s or clip_s
    info = {"backend": "import", "backend_settings": {"source": str(src.resolve()), "clip_s": clip_s, "hop_s": hop_s},
            "sample_rate": sample_rate, "seed": None, "protocol": "import", "clip_s": clip_s, "materials": []}
    if declared != GRAMS:
        info["target"] = declared.to_dict()
    writer = DatasetWriter(out, info, audio_format="flac")
    n, hop = int(round(clip_s * sample_rate)), int(round(hop_s * sample_rate))
    clips, tails, tail_samples = 0, 0, 0
    for take, path in enumerate(tqdm(files, desc="importing", unit="file", disable=not progress)):
        label = _label(path, labels, regex)
        try:
            audio, rate = sf.read(path, dtype="float32", always_2d=True)
        except (sf.LibsndfileError, RuntimeError) as e:
            raise DatasetError(f"{path}: unreadable audio ({e})") from None
        if not np.isfinite(audio).all():
            raise DatasetError(f"{path}: NaN or inf samples")
        audio = _to_channels(_to_rate(audio, rate, sample_rate), channels, path)
        if len(audio) < n:
            audio = np.pad(audio, ((0, n - len(audio)), (0, 0)))
        name = label.get("material") or material
        if not name:
            raise DatasetError(f"{path}: no material in its labels and no default material given")
        writer.add_material(name)
        value = _number(label, column, float, path)
        file_take = _number(label, "take", int, path)
        starts = range(0, len(audio) - n + 1, hop)
        tail = len(audio) - (starts[-1] + n)
        tails, tail_samples = tails + (tail > 0), tail_samples + tail
        for k, start in enumerate(starts):
            clips += 1
            clip_id = f"{path.stem}_c{k:03d}"
            if clip_id in writer.done:
                continue
            writer.add(
                audio[start : start + n], sample_rate, clip_id=clip_id, capsule_id=label.get("capsule_id") or name,
                material=name, weight_g=math.nan if value is None else value,
                handover=take if file_take is None else file_take, shake_index=k, angle_deg=math.nan,
                frequency_hz=math.nan, backend="import", group=path.stem, source=path.name, start_sample=start,
            )
    return ImportSummary(Path(out), len(files), clips, tails, tail_samples / sample_rate)


def main(argv: list[str] | None = None) -> ImportSummary:
    parser = argparse.ArgumentParser(
        prog="python -m nico_shake_env.dataset.importer", description=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("src", type=Path, help="folder of .wav/.flac files")
    parser.add_argument("--out", type=Path, required=True, help="the dataset folder to write (resumable)")
    labels = parser.add_mutually_exclusive_group(required=True)
    labels.add_argument("--labels", type=Path, help="CSV with a 'file' column (the file name) and the columns above: "
                        "material, weight_g or the --target column, take, capsule_id")
    labels.add_argument("--pattern", help=r"regex over file names whose named groups are the columns above, e.g. "
                        r"'(?P<material>.+)_(?P<take>\d+)\.wav' or '(?P<matches>\d+)_(?P<take>\d+)\.wav'")
    parser.add_argument("--target", default=None, metavar="COLUMN:UNIT",
                        help="the regression target's column and unit, e.g. matches:count (default: weight_g, grams)")
    parser.add_argument("--material", default=None, help="material of files whose labels name none (default: none)")
    parser.add_argument("--clip-s", type=float, default=DEFAULT_CLIP_S,
                        help="clip length in seconds (default %(default)s, the paper's)")
    parser.add_argument("--hop-s", type=float, default=None, help="seconds between clip starts (default: --clip-s)")
    parser.add_argument("--channels", default=None,
                        help="source channels for left,right, e.g. 1,0 (default: 0,1; mono: 0,0)")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    channels = tuple(int(c) for c in args.channels.split(",")) if args.channels else None
    try:
        summary = import_folder(args.src, args.out, labels_csv=args.labels, pattern=args.pattern, clip_s=args.clip_s,
                                hop_s=args.hop_s, channels=channels, target=args.target, material=args.material,
                                progress=not args.no_progress)
    except (DatasetError, ValueError) as e:
        raise SystemExit(str(e)) from None
    print(summary)
    return summary


if __name__ == "__main__":
    main()
