"""Import audio recorded elsewhere: ``python -m nico_shake_env.dataset.importer SRC --out DIR [...]``.

Every WAV/FLAC file in ``SRC`` becomes clips of the dataset: resampled to the dataset's rate, mapped to its
two channels (mono is duplicated, extra channels dropped, or ``--channels 1,0`` to pick left and right), and cut
into clips of ``--clip-s`` seconds every ``--hop-s`` (a tail shorter than a clip is dropped and counted in the
summary; a file shorter than one clip gives one clip, padded with silence). All clips of one file share a
``group``, so splits keep a recording on one side.

Each file's labels come from a CSV (``--labels``, UTF-8, one row per file) or from a regular expression over file
names (``--pattern``) whose named groups are the same columns:

- ``material``: the label (or ``--material NAME`` for every file whose labels name none);
- the regression target: column ``weight_g`` (grams) by default, or the column ``--target COLUMN:UNIT``
  names (``--target matches:count``, then the column must be there), a finite number >= 0; empty or absent
  (without --target): unknown;
- ``take``: an integer >= 0, the take (recording session) a file belongs to, stored as the manifest's
  ``handover``, what ``classifiers.paper --split take`` holds out; absent: each file its own take, numbered in
  file-name order (so adding or removing a file renumbers the files after it: a rerun counts that as a change);
- ``capsule_id``: the container, default the material.

Everything is checked before the first clip is written: every file needs labels (unless ``--skip-unlabelled``;
labels for files not in SRC are ignored and named in the summary), and every file must be readable audio with at
least one frame, no NaN or inf and no sample beyond full scale (|x| > 1; only the small overshoot that resampling
makes is clipped).

``--takes LIST`` and ``--include REGEX`` import the files of those takes, or whose whole name matches, alone;
``--skip-unlabelled`` leaves out the files the labels do not cover (counted and named in the summary) instead of
refusing them. ``--reference`` copies no audio: the manifest references each clip in its source, which is checked
against its sha256 whenever a clip is read (``dataset.json``'s ``"audio": "referenced"``). A new dataset is
written into ``.<out>.importing`` beside ``--out`` and renamed once whole, so a failed import leaves no folder
that looks like a dataset.

Running the import again resumes it. Each clip records the sha256 of its source; a source whose audio or labels
differ from what its clips hold, or that is gone from SRC, is changed: the import refuses, naming them, unless
``--on-change reimport`` replaces their clips (a gone source's are removed, and ``dataset.json``'s label list
becomes the one a fresh import of SRC would write). Other ``--clip-s``, ``--hop-s``, ``--channels`` or
``--target`` (or another SRC folder) make another dataset: give a new ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import numbers
import re
from collections.abc import Callable, Collection, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from ..cli import ArgumentParser, int_list, refuses_bad_input
from ..recording import SAMPLE_RATE
from .format import GRAMS, ClipRow, DatasetError, Target
from .sources import clip_of, source_audio
from .writer import DatasetWriter

__all__ = ["ON_CHANGE", "ImportSummary", "import_folder", "main", "parse_target"]

AUDIO_SUFFIXES = (".wav", ".flac")
DEFAULT_CLIP_S = 0.625  # the paper's clips
ON_CHANGE = ("refuse", "reimport")
_SHOWN = 10  # names in one message
_CLIP_ID = re.compile(r"(.+)_c[0-9]{3,}")  # <stem>_cNNN


@dataclass(frozen=True)
class ImportSummary:
    """What an import did: ``files`` read, ``clips`` in the dataset from them (``written`` now), the
    ``dropped_tails`` (files whose last ``dropped_s`` seconds in all were shorter than a clip and left out),
    the ``changed`` sources whose clips were replaced or removed, the ``ignored_labels`` (labels CSV rows for
    files not in SRC), the files ``skipped_unlabelled`` and those ``left_out`` by ``takes`` or ``include``."""

    root: Path
    files: int
    clips: int
    dropped_tails: int
    dropped_s: float
    written: int = 0
    changed: tuple[str, ...] = ()
    ignored_labels: tuple[str, ...] = ()
    skipped_unlabelled: tuple[str, ...] = ()
    left_out: tuple[str, ...] = ()

    def __str__(self) -> str:
        text = (f"dataset in {self.root}: {self.clips} clips from {self.files} files ({self.written} written now); "
                f"{self.dropped_tails} tails shorter than a clip dropped ({self.dropped_s:.1f} s of audio)")
        if self.changed:
            text += f"; clips of changed sources replaced or removed ({len(self.changed)}): {_listed(self.changed)}"
        if self.ignored_labels:
            text += f"; labels of files not in SRC ignored ({len(self.ignored_labels)}): {_listed(self.ignored_labels)}"
        if self.skipped_unlabelled:
            text += (f"; files without labels skipped ({len(self.skipped_unlabelled)}): "
                     f"{_listed(self.skipped_unlabelled)}")
        if self.left_out:
            text += f"; files outside --takes/--include left out: {len(self.left_out)}"
        return text


@dataclass(frozen=True)
class _Source:
    """A file of SRC, checked: the fields its clips hold, where they start and the samples of its dropped tail."""

    path: Path
    fields: dict
    starts: range
    tail: int

    @property
    def clip_ids(self) -> list[str]:
        return [f"{self.path.stem}_c{k:03d}" for k in range(len(self.starts))]


def parse_target(text: str | None) -> tuple[str, Target]:
    """``"COLUMN:UNIT"`` -> (the labels' column holding the target, the dataset's :class:`Target`); None: grams
    in ``weight_g``."""
    if text is None:
        return "weight_g", GRAMS
    column, sep, unit = text.partition(":")
    if not (sep and column and unit):
        raise ValueError(f"--target must be COLUMN:UNIT (e.g. matches:count), got {text!r}")
    return column, Target(column, unit)


# ---- options ---------------------------------------------------------------------------------------------------
def _seconds(name: str, value: float, rate: int) -> int:
    """A duration option in samples at ``rate``: a finite number of seconds > 0 that is at least one sample."""
    if not (isinstance(value, numbers.Real) and math.isfinite(value) and round(value * rate) >= 1):
        raise ValueError(f"{name} must be a finite number of seconds, at least one sample (> 0), got {value!r}")
    return round(value * rate)


def _left_right(channels: str | Sequence[int] | None) -> tuple[int, int] | None:
    """``--channels``: two source channels >= 0, left and right, as ``"1,0"`` or ``(1, 0)``; None: the default."""
    if channels is None:
        return None
    parts = channels.split(",") if isinstance(channels, str) else channels
    if len(parts) != 2 or not all(re.fullmatch(r"[0-9]+", str(p).strip()) for p in parts):
        raise ValueError(f"channels (--channels) must be two source channels >= 0, left and right (e.g. 1,0), "
                         f"got {channels!r}")
    return int(parts[0]), int(parts[1])


# ---- labels ----------------------------------------------------------------------------------------------------
def _csv_labels(path: Path, needed: dict[str, str]) -> dict[str, dict[str, str]]:
    """The labels CSV's rows by file name: UTF-8 (a BOM is fine), each file once, with the columns ``needed``."""
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except OSError as e:
        raise DatasetError(f"{path}: cannot read the labels CSV ({e.strerror})") from None
    except UnicodeDecodeError as e:
        raise DatasetError(f"{path}: the labels CSV is not UTF-8 text (byte 0x{e.object[e.start]:02x} at {e.start}); "
                           "save it as UTF-8 (a spreadsheet's 'CSV UTF-8')") from None
    reader = csv.DictReader(io.StringIO(text, newline=""), skipinitialspace=True)
    header = reader.fieldnames or []
    if twice := sorted({c for c in header if header.count(c) > 1}):
        raise DatasetError(f"{path}: the labels CSV has the column {', '.join(map(repr, twice))} more than once; "
                           "keep one")
    for column, why in {"file": "each file's name in SRC", **needed}.items():
        if column not in (reader.fieldnames or ()):
            raise DatasetError(f"{path}: the labels CSV needs a {column!r} column ({why}); its columns are "
                               f"{reader.fieldnames or []}")
    labels, row_of = {}, {}
    for number, row in enumerate(reader, start=2):
        name = (row["file"] or "").strip()
        if name in row_of:
            raise DatasetError(f"{path}: rows {row_of[name]} and {number} both label {name!r}; keep one")
        row_of[name] = number
        labels[name] = {k: (v or "").strip() for k, v in row.items() if k is not None}
    return labels


def _pattern_labels(pattern: str, needed: dict[str, str], files: list[Path], column: str) -> dict[str, dict[str, str]]:
    """The named groups of ``pattern`` (label columns: ``column`` holds the target) over the names of the ``files``
    it matches."""
    try:
        regex = re.compile(pattern)
    except re.error as e:
        raise ValueError(f"pattern {pattern!r} is not a regular expression: {e}") from None
    for group, why in needed.items():
        if group not in regex.groupindex:
            raise ValueError(f"pattern {pattern!r} has no (?P<{group}>...) group ({why})")
    valid = ("material", column, "take", "capsule_id")
    if unknown := [g for g in regex.groupindex if g not in valid]:
        raise ValueError(f"pattern (--pattern) {pattern!r}: group {', '.join(map(repr, unknown))} is not a label "
                         f"column; the groups can be {', '.join(valid)}")
    return {p.name: m.groupdict() for p in files if (m := regex.fullmatch(p.name))}


def _labels(files: list[Path], labels_csv: str | Path | None, pattern: str | None,
            needed: dict[str, str], column: str, skip_unlabelled: bool) -> dict[str, dict[str, str | None]]:
    """Each file's labels by name (and the labels CSV's rows for other files); refused unless every file has some,
    or ``skip_unlabelled``."""
    if labels_csv is not None:
        labels, why = _csv_labels(Path(labels_csv), needed), f"no label in the labels CSV {labels_csv}"
    else:
        labels = _pattern_labels(pattern, needed, files, column)
        why = f"file name does not match the pattern {pattern!r}"
    if (unlabelled := [p.name for p in files if p.name not in labels]) and not skip_unlabelled:
        raise DatasetError(f"{_listed(unlabelled)}: {why}; every file in {files[0].parent} needs labels (or give "
                           "--skip-unlabelled, or --include the files to import). Nothing was written")
    return labels


def _number(label: dict[str, str | None], column: str, kind: type, path: Path) -> float | int | None:
    """The labels' ``column`` as ``kind``, finite and >= 0 (None when empty or absent); an error names the file
    and the column."""
    text = (label.get(column) or "").strip()
    if not text:
        return None
    if "_" in text:  # Python's int and float read 1_000; a spreadsheet does not
        raise DatasetError(f"{path}: label {column!r} is {text!r}; write the number without '_'")
    try:
        value = kind(text)
    except ValueError:
        raise DatasetError(f"{path}: label {column!r} is not a valid {kind.__name__}: {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise DatasetError(f"{path}: label {column!r} is {text!r}; it must be a finite number >= 0, or empty when "
                           "unknown")
    return value


def _fields(path: Path, label: dict[str, str | None], take: int, column: str, material: str | None) -> dict:
    """The fields every clip of ``path`` holds, from its labels (``take``: its default take)."""
    name = label.get("material") or material
    if not name:
        raise DatasetError(f"{path}: no material in its labels and no default material given")
    for key, text in (("material", name), ("capsule_id", label.get("capsule_id") or "")):
        if not text.isprintable():
            raise DatasetError(f"{path}: label {key!r} is {text!r}, which holds invisible or control characters; "
                               "retype it")
    value = _number(label, column, float, path)
    file_take = _number(label, "take", int, path)
    return {"capsule_id": label.get("capsule_id") or name, "material": name,
            "weight_g": math.nan if value is None else value, "handover": take if file_take is None else file_take,
            "angle_deg": math.nan, "frequency_hz": math.nan, "backend": "import", "group": path.stem,
            "source": path.name}


# ---- audio -----------------------------------------------------------------------------------------------------
def _plan(path: Path, fields: dict, n: int, hop: int, sample_rate: int, channels: tuple[int, int] | None) -> _Source:
    """Check ``path``'s audio and say where its clips of ``n`` samples start."""
    audio, digest = source_audio(path, sample_rate, channels)
    frames = max(len(audio), n)
    starts = range(0, frames - n + 1, hop)
    return _Source(path, {**fields, "source_sha256": digest}, starts, frames - starts[-1] - n)


def _write(writer: DatasetWriter, source: _Source, n: int, sample_rate: int, channels: tuple[int, int] | None) -> int:
    """Write the clips of ``source`` the dataset lacks; returns how many."""
    todo = [k for k, clip_id in enumerate(source.clip_ids) if clip_id not in writer.done]
    if not todo:
        return 0
    audio, digest = source_audio(source.path, sample_rate, channels)
    if digest != source.fields["source_sha256"]:
        raise DatasetError(f"{source.path}: changed while it was being imported; run the import again")
    for k in todo:
        start = source.starts[k]
        writer.add(clip_of(audio, start, n), sample_rate, clip_id=source.clip_ids[k], shake_index=k,
                   start_sample=start, **source.fields)
    return len(todo)


# ---- a rerun ---------------------------------------------------------------------------------------------------
def _changes(rows: Iterable[ClipRow], sources: list[_Source], column: str) -> dict[str, str]:
    """The sources whose clips in the dataset hold other audio or labels than this import would write, or that
    are gone from SRC: their name -> what changed."""
    planned = {s.path.name: s.fields for s in sources}
    labels = {"material": "material", "weight_g": column, "handover": "take", "capsule_id": "capsule_id"}
    changes = {}
    for row in rows:
        if row.source in changes:
            continue
        fields = planned.get(row.source)
        if fields is None:
            changes[row.source] = "gone from SRC"
            continue
        what = ["audio (sha256)"] if row.source_sha256 != fields["source_sha256"] else []
        what += [f"{name} {_shown(getattr(row, key))} -> {_shown(fields[key])}" for key, name in labels.items()
                 if _shown(getattr(row, key)) != _shown(fields[key])]
        if what:
            changes[row.source] = ", ".join(what)
    return changes


def _shown(value) -> str:
    return "empty" if isinstance(value, float) and math.isnan(value) else repr(value)


def _listed(names: Collection[str], sep: str = ", ") -> str:
    names = list(names)
    return sep.join(names[:_SHOWN]) + (f" and {len(names) - _SHOWN} more" if len(names) > _SHOWN else "")


def _planned(stems: set[str]) -> Callable[[str], bool]:
    """Whether a clip id is one this import writes: ``<stem>_cNNN`` of a file in SRC."""
    return lambda clip_id: (m := _CLIP_ID.fullmatch(clip_id)) is not None and m[1] in stems


def _info(settings: dict, sample_rate: int, target: Target) -> dict:
    """The ``dataset.json`` of an import with these ``backend_settings`` (what a resume must repeat)."""
    info = {"backend": "import", "backend_settings": settings, "sample_rate": sample_rate, "seed": None,
            "protocol": "import", "clip_s": settings["clip_s"], "materials": []}
    return info if target == GRAMS else {**info, "target": target.to_dict()}


def _audio_files(src: Path, out: Path) -> list[Path]:
    """The audio files of SRC, sorted; refused unless SRC is a folder of some, other than ``out``."""
    if not src.is_dir():
        raise DatasetError(f"{src}: {'not a folder' if src.exists() else 'no such folder'}; SRC is the folder of "
                           ".wav/.flac files to import")
    if out.resolve() == src.resolve():
        raise DatasetError(f"{out}: is SRC; give --out a new or empty folder for the dataset")
    files = sorted(p for p in src.iterdir() if p.is_file() and p.suffix.lower() in AUDIO_SUFFIXES)
    if not files:
        raise DatasetError(f"{src}: no .wav or .flac files")
    if odd := [p.name for p in files if p.name.startswith(".") or not p.name.isprintable() or "/" in p.name
               or "\\" in p.name]:
        raise DatasetError(f"{src}: file names {_listed(map(repr, odd))} start with '.' or hold control characters "
                           "or slashes, which cannot name clips; rename them. Nothing was written")
    stems = [p.stem for p in files]
    if twins := sorted({p.name for p in files if stems.count(p.stem) > 1}):
        raise DatasetError(f"{src}: {twins} share a name stem, which names their clips and group: rename one")
    return files


def import_folder(
    src: str | Path,
    out: str | Path,
    *,
    labels_csv: str | Path | None = None,
    pattern: str | None = None,
    clip_s: float = DEFAULT_CLIP_S,
    hop_s: float | None = None,
    sample_rate: int = SAMPLE_RATE,
    channels: str | Sequence[int] | None = None,
    target: str | None = None,
    material: str | None = None,
    on_change: str = "refuse",
    takes: Collection[int] | None = None,
    include: str | None = None,
    skip_unlabelled: bool = False,
    reference: bool = False,
    progress: bool = True,
) -> ImportSummary:
    """Import every audio file in ``src`` into the dataset ``out`` (or resume that import).

    A new dataset is written into a hidden sibling folder, ``.<out>.importing``, and renamed to ``out`` once
    whole: an import that fails leaves no folder that looks like a dataset, and the same command resumes it.

    Parameters
    ----------
    labels_csv, pattern
        Exactly one: a CSV with a ``file`` column, or a regular expression over file names; their columns
        (named groups) are described in the module docstring.
    channels : (left, right), optional
        The source channels to keep (``"1,0"`` or ``(1, 0)``); default ``(0, 1)``, mono ``(0, 0)``.
    target : str, optional
        ``"COLUMN:UNIT"``: the column holding the regression target and its unit (default ``weight_g``, grams);
        ``dataset.json`` records it as ``target``.
    material : str, optional
        The material of every file whose labels name none.
    on_change : ``"refuse"`` or ``"reimport"``
        What a rerun does with sources changed since they were imported (module docstring).
    takes, include : optional
        Import only the files of these takes, and only those whose name matches the regular expression
        ``include`` (whole name); takes are numbered over every file of SRC, so a subset keeps the numbers the
        whole folder has.
    skip_unlabelled : bool
        Leave out the files the labels do not cover (counted and named in the summary) instead of refusing.
    reference : bool
        Copy no audio: the manifest references each clip in its source, which stays where it is and is checked
        against its sha256 whenever a clip is read (``dataset.json``'s ``"audio": "referenced"``).
    """
    src, out = Path(src), Path(out)
    if (labels_csv is None) == (pattern is None):
        raise ValueError("give exactly one of labels_csv or pattern")
    if on_change not in ON_CHANGE:
        raise ValueError(f"on_change must be one of {ON_CHANGE}, got {on_change!r}")
    n = _seconds("clip_s (--clip-s)", clip_s, sample_rate)
    hop = n if hop_s is None else _seconds("hop_s (--hop-s)", hop_s, sample_rate)
    channels = _left_right(channels)
    column, declared = parse_target(target)
    needed = {"material": "or give --material"} if material is None else {}
    if target is not None:
        needed[column] = "the --target column"
    every = _audio_files(src, out)
    labels = _labels(every, labels_csv, pattern, needed, column, skip_unlabelled)
    unlabelled = tuple(p.name for p in every if p.name not in labels)
    fields = {p.name: _fields(p, labels[p.name], take, column, material) for take, p in enumerate(every)
              if p.name in labels}
    chosen = _chosen(fields, takes, include)
    files = [p for p in every if p.name in chosen]
    if not files:
        raise DatasetError(f"{src}: no file is left to import by --takes {sorted(takes or [])} and --include "
                           f"{include!r}. Nothing was written")
    sources = [_plan(p, fields[p.name], n, hop, sample_rate, channels)
               for p in tqdm(files, desc="checking", unit="file", disable=not progress)]
    settings = {"source": str(src.resolve()), "clip_s": clip_s, "hop_s": clip_s if hop_s is None else hop_s,
                "channels": None if channels is None else list(channels), "target_column": column,
                **({"takes": sorted(takes)} if takes is not None else {}),
                **({"include": include} if include is not None else {})}
    fresh = not out.exists() or (out.is_dir() and not any(out.iterdir()))
    root = out.with_name(f".{out.name}.importing") if fresh else out
    info = {**_info(settings, sample_rate, declared), **({"audio": "referenced"} if reference else {})}
    opening = {"root": root, "info": info, "audio_format": "flac",
               "is_planned": _planned({p.stem for p in files})}
    changes = _changes(DatasetWriter.existing(**opening), sources, column)
    if changes and on_change == "refuse":
        raise DatasetError(f"{out}: sources changed since they were imported ({len(changes)}): "
                           f"{_listed([f'{name} ({what})' for name, what in sorted(changes.items())], '; ')}. Nothing "
                           "was written: import with --on-change reimport to replace their clips (and remove those of "
                           "sources gone from SRC), or give a new --out")
    writer = DatasetWriter(**opening)
    writer.discard([row.clip_id for row in writer.rows.values() if row.source in changes])
    materials = list(dict.fromkeys(source.fields["material"] for source in sources))
    if changes:
        writer.set_materials(materials)  # as a fresh import of the sources would list them
    for material in materials:
        writer.add_material(material)
    try:
        written = sum(_write(writer, s, n, sample_rate, channels)
                      for s in tqdm(sources, desc="importing", unit="file", disable=not progress))
    except DatasetError as e:
        if fresh:
            raise DatasetError(f"{e} (the clips written so far are kept in {root}, which is not a dataset: the same "
                               "command resumes the import)") from None
        raise
    if fresh:
        if out.exists():
            out.rmdir()  # empty, checked above
        root.rename(out)
    return ImportSummary(out, len(files), sum(len(s.starts) for s in sources), sum(s.tail > 0 for s in sources),
                         sum(s.tail for s in sources) / sample_rate, written, tuple(sorted(changes)),
                         tuple(sorted(set(labels) - {p.name for p in every})), unlabelled,
                         tuple(sorted(set(fields) - chosen)))


def _chosen(fields: dict[str, dict], takes: Collection[int] | None, include: str | None) -> set[str]:
    """The names of the files (of ``fields``, each file's) of ``takes`` whose name matches ``include``."""
    try:
        regex = None if include is None else re.compile(include)
    except re.error as e:
        raise ValueError(f"include (--include) {include!r} is not a regular expression: {e}") from None
    return {name for name, f in fields.items()
            if (takes is None or f["handover"] in takes) and (regex is None or regex.fullmatch(name))}


@refuses_bad_input
def main(argv: list[str] | None = None) -> ImportSummary:
    parser = ArgumentParser(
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
    parser.add_argument("--channels", default=None, metavar="LEFT,RIGHT",
                        help="source channels for left,right, e.g. 1,0 (default: 0,1; mono: 0,0)")
    parser.add_argument("--on-change", default="refuse", choices=ON_CHANGE,
                        help="on a rerun, what to do with sources whose audio or labels changed since they were "
                        "imported, or that are gone: refuse (default), or reimport (replace or remove their clips)")
    parser.add_argument("--takes", default=None, metavar="LIST",
                        help="import only the files of these takes, e.g. 1,2,3 (default: every take)")
    parser.add_argument("--include", default=None, metavar="REGEX",
                        help=r"import only the files whose whole name matches, e.g. 'box_.*\.wav' (default: all)")
    parser.add_argument("--skip-unlabelled", action="store_true",
                        help="leave out the files the labels do not cover, counted in the summary (default: refuse)")
    parser.add_argument("--reference", action="store_true",
                        help="copy no audio: clips are read from the sources where they are, checked by sha256 at "
                             "every read (default: copy each clip into the dataset)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars (default: show them)")
    args = parser.parse_args(argv)
    takes = None if args.takes is None else int_list("--takes", args.takes, minimum=0)
    summary = import_folder(args.src, args.out, labels_csv=args.labels, pattern=args.pattern, clip_s=args.clip_s,
                            hop_s=args.hop_s, channels=args.channels, target=args.target, material=args.material,
                            on_change=args.on_change, takes=takes, include=args.include,
                            skip_unlabelled=args.skip_unlabelled, reference=args.reference,
                            progress=not args.no_progress)
    print(summary)
    return summary


if __name__ == "__main__":
    main()
