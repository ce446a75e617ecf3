"""Import audio recorded elsewhere: ``python -m nico_shake_env.dataset.importer SRC --out DIR [...]``.

Every WAV/FLAC file in ``SRC`` becomes clips of the dataset: resampled to the dataset's rate, mapped to its
two channels (mono is duplicated, extra channels dropped, or ``--channels 1,0`` to pick), and cut into
clips of ``--clip-s`` seconds every ``--hop-s`` (a shorter tail is dropped; a file shorter than one clip
gives one clip, padded with silence). Labels come from a CSV (``file,material[,weight_g,capsule_id]``) or
from a regular expression over file names with a named group ``material`` (and optionally ``take``). All
clips of one file share a ``group``, so splits can keep a recording on one side.
"""

from __future__ import annotations

import argparse
import csv
import math
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import soundfile as sf
from scipy import signal as sps

from ..recording import SAMPLE_RATE
from .format import DatasetError
from .writer import DatasetWriter

__all__ = ["import_folder", "main"]

AUDIO_SUFFIXES = (".wav", ".flac")


def _labels_from_csv(path: Path) -> dict[str, dict[str, str]]:
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        for column in ("file", "material"):
            if column not in (reader.fieldnames or ()):
                raise DatasetError(f"{path}: labels CSV needs a {column!r} column")
        return {row["file"]: row for row in reader}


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
    ratio = Fraction(target, rate).limit_denominator(1000)
    resampled = sps.resample_poly(audio, ratio.numerator, ratio.denominator, axis=0).astype(np.float32)
    return np.clip(resampled, -1.0, 1.0)  # a full-scale recording overshoots a little: a recorder clips there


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
    clip_s: float = 0.625,
    hop_s: float | None = None,
    sample_rate: int = SAMPLE_RATE,
    channels: tuple[int, ...] | None = None,
) -> Path:
    """Import every audio file in ``src`` into the dataset ``out``; returns ``out``."""
    src = Path(src)
    if (labels_csv is None) == (pattern is None):
        raise ValueError("give exactly one of labels_csv or pattern")
    labels = _labels_from_csv(Path(labels_csv)) if labels_csv else None
    regex = re.compile(pattern) if pattern else None
    files = sorted(p for p in src.iterdir() if p.suffix.lower() in AUDIO_SUFFIXES)
    if not files:
        raise DatasetError(f"{src}: no .wav or .flac files")
    stems = [p.stem for p in files]
    if twins := sorted({p.name for p in files if stems.count(p.stem) > 1}):
        raise DatasetError(f"{src}: {twins} share a name stem, which names their clips and group: rename one")
    hop_s = hop_s or clip_s
    writer = DatasetWriter(out, {
        "backend": "import", "backend_settings": {"source": str(src.resolve()), "clip_s": clip_s, "hop_s": hop_s},
        "sample_rate": sample_rate, "seed": None, "protocol": "import", "clip_s": clip_s, "materials": [],
    }, audio_format="flac")
    n, hop = int(round(clip_s * sample_rate)), int(round(hop_s * sample_rate))
    for take, path in enumerate(files):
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
        material = label["material"]
        writer.add_material(material)
        weight = label.get("weight_g") or ""
        for k, start in enumerate(range(0, len(audio) - n + 1, hop)):
            clip_id = f"{path.stem}_c{k:03d}"
            if clip_id in writer.done:
                continue
            writer.add(
                audio[start : start + n], sample_rate, clip_id=clip_id,
                capsule_id=label.get("capsule_id") or material, material=material,
                weight_g=float(weight) if weight else math.nan, handover=int(label.get("take") or take),
                shake_index=k, angle_deg=math.nan, frequency_hz=math.nan, backend="import", group=path.stem,
                source=path.name, start_sample=start,
            )
    return Path(out)


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description="Import a folder of WAV/FLAC recordings as a dataset.")
    parser.add_argument("src", type=Path)
    parser.add_argument("--out", type=Path, required=True)
    labels = parser.add_mutually_exclusive_group(required=True)
    labels.add_argument("--labels", type=Path, help="CSV with file,material[,weight_g,capsule_id]")
    labels.add_argument("--pattern", help=r"regex over file names with (?P<material>...) and optionally "
                        r"(?P<take>...), e.g. '(?P<material>.+)_(?P<take>\d+)\.wav'")
    parser.add_argument("--clip-s", type=float, default=0.625)
    parser.add_argument("--hop-s", type=float, default=None)
    parser.add_argument("--channels", default=None, help="source channels for left,right, e.g. 1,0")
    args = parser.parse_args(argv)
    channels = tuple(int(c) for c in args.channels.split(",")) if args.channels else None
    out = import_folder(args.src, args.out, labels_csv=args.labels, pattern=args.pattern, clip_s=args.clip_s,
                        hop_s=args.hop_s, channels=channels)
    print(f"dataset in {out}")
    return out


if __name__ == "__main__":
    main()
