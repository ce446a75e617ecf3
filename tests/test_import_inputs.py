"""The importer's inputs: every bad one refused before anything is written, naming the file, row or option; and
reruns after the sources changed."""

import csv
import hashlib
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from nico_shake_env.dataset import DatasetError, open_dataset
from nico_shake_env.dataset.importer import import_folder
from nico_shake_env.dataset.importer import main as import_main

LABELS = {"a.wav": ("rice", "2.0", "0", ""), "b.wav": ("rice", "3.0", "1", ""), "c.wav": ("sand", "4.0", "0", "")}


def _wav(path, *, seconds=0.35, rate=48000, channels=2, peak=0.5, seed=0, subtype="PCM_24"):
    """A few hundred ms of noise at ``peak``."""
    noise = np.random.default_rng(seed).uniform(-1, 1, (round(seconds * rate), channels))
    sf.write(path, (peak * noise / np.abs(noise).max()).astype(np.float32), rate, subtype=subtype)


def _labels_csv(path, labels=LABELS, *, header="file,material,weight_g,take,capsule_id", encoding="utf-8"):
    lines = [header] + [",".join((name, *values)) for name, values in labels.items()]
    path.write_bytes(("\n".join(lines) + "\n").encode(encoding))
    return path


@pytest.fixture
def src(tmp_path):
    """``src/`` with a.wav, b.wav, c.wav (0.35 s, stereo, 48 kHz) and their ``labels.csv`` beside it."""
    folder = tmp_path / "src"
    folder.mkdir()
    for seed, name in enumerate(LABELS):
        _wav(folder / name, seed=seed)
    _labels_csv(tmp_path / "labels.csv")
    return folder


def _import(src, out, **options):
    """Import ``src`` with the labels beside it, clips of 0.1 s (3 per file)."""
    return import_folder(src, out, **{"labels_csv": src.parent / "labels.csv", "clip_s": 0.1, "progress": False,
                                      **options})


def _files(root):
    """Every file under ``root`` and its bytes: what a refusal must leave as it was."""
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(Path(root).rglob("*")) if p.is_file()}


def _rows(root):
    with (Path(root) / "manifest.csv").open(newline="") as f:
        return sorted(csv.DictReader(f), key=lambda row: row["clip_id"])


def _refused_by_import(src, out, error, message, **options):
    """The import of ``src`` into ``out`` raises ``error`` matching ``message`` and leaves ``out`` as it was."""
    before = _files(out)
    existed = out.exists()
    with pytest.raises(error, match=message):
        _import(src, out, **options)
    assert _files(out) == before and out.exists() == existed


# ---- reruns ------------------------------------------------------------------------------------------------
def test_clips_record_their_sources_sha256(src, tmp_path):
    _import(src, tmp_path / "ds")
    digests = {name: hashlib.sha256((src / name).read_bytes()).hexdigest() for name in LABELS}
    assert {(r.source, r.source_sha256) for r in open_dataset(tmp_path / "ds").rows} == set(digests.items())


def test_an_unchanged_rerun_writes_nothing(src, tmp_path):
    _import(src, tmp_path / "ds")
    before = _files(tmp_path / "ds")
    summary = _import(src, tmp_path / "ds")
    assert _files(tmp_path / "ds") == before and summary.written == 0 and summary.clips == 9


def test_an_interrupted_import_resumes_to_the_same_files(src, tmp_path):
    _import(src, tmp_path / "ds")
    manifest = tmp_path / "ds" / "manifest.csv"
    whole = manifest.read_bytes()
    manifest.write_bytes(whole[: whole.rstrip(b"\n").rindex(b"\n") + 1])  # killed after c_c002.flac, before its row
    (tmp_path / "ds" / "audio" / "c_c003.flac.tmp").write_bytes(b"partial")
    assert _import(src, tmp_path / "ds").written == 1 and manifest.read_bytes() == whole
    assert not list((tmp_path / "ds" / "audio").glob("*.tmp"))


def test_a_failed_new_import_leaves_no_dataset_and_the_same_command_resumes_it(src, tmp_path, monkeypatch):
    from nico_shake_env.dataset import importer

    real = importer._write
    calls = []

    def failing(writer, source, *args):  # the second file changes while it is imported
        calls.append(source.path.name)
        if len(calls) == 2:
            raise DatasetError(f"{source.path}: changed while it was being imported; run the import again")
        return real(writer, source, *args)

    monkeypatch.setattr(importer, "_write", failing)
    with pytest.raises(DatasetError, match=r"kept in .*\.ds\.importing, which is not a dataset: the same command"):
        _import(src, tmp_path / "ds")
    assert not (tmp_path / "ds").exists() and (tmp_path / ".ds.importing").is_dir()
    monkeypatch.setattr(importer, "_write", real)
    summary = _import(src, tmp_path / "ds")
    assert summary.written == 6 and len(open_dataset(tmp_path / "ds")) == 9  # a's 3 clips kept, b's and c's written
    assert not (tmp_path / ".ds.importing").exists()


def test_a_subset_import_takes_the_files_of_some_takes_or_names_and_keeps_their_take(src, tmp_path):
    summary = _import(src, tmp_path / "takes", takes=[1])
    assert {r.source for r in open_dataset(tmp_path / "takes").rows} == {"b.wav"}
    assert summary.left_out == ("a.wav", "c.wav") and "left out: 2" in str(summary)
    _import(src, tmp_path / "names", include=r"[ac]\.wav")
    assert {(r.source, r.handover) for r in open_dataset(tmp_path / "names").rows} == {("a.wav", 0), ("c.wav", 0)}
    with pytest.raises(DatasetError, match=r"no file is left to import by --takes \[7\]"):
        _import(src, tmp_path / "none", takes=[7])
    assert not (tmp_path / "none").exists()


def test_files_without_labels_are_refused_or_skipped_and_counted(src, tmp_path):
    _labels_csv(tmp_path / "labels.csv", {k: v for k, v in LABELS.items() if k != "b.wav"})
    _refused_by_import(src, tmp_path / "ds", DatasetError, r"b\.wav: no label in the labels CSV.*--skip-unlabelled")
    summary = _import(src, tmp_path / "ds", skip_unlabelled=True)
    assert {r.source for r in open_dataset(tmp_path / "ds").rows} == {"a.wav", "c.wav"}
    assert summary.skipped_unlabelled == ("b.wav",) and "files without labels skipped (1): b.wav" in str(summary)


def test_a_referencing_import_copies_no_audio_and_checks_its_sources_at_every_read(src, tmp_path):
    _import(src, tmp_path / "copied")
    summary = _import(src, tmp_path / "ref", reference=True)
    assert summary.clips == 9 and not list((tmp_path / "ref" / "audio").iterdir())  # no audio copied
    ref, copied = open_dataset(tmp_path / "ref"), open_dataset(tmp_path / "copied")
    assert ref.info["audio"] == "referenced" and ref.has_audio and ref.verify().read == 9
    for i in range(len(ref)):  # the clips the copy holds (its 24-bit FLAC aside)
        np.testing.assert_allclose(ref.audio(i), copied.audio(i), atol=2e-7)
    assert _import(src, tmp_path / "ref", reference=True).written == 0  # a rerun resumes: nothing to write
    _wav(src / "b.wav", seed=9)  # the source changes where it is
    fresh = open_dataset(tmp_path / "ref")
    b = next(i for i, r in enumerate(fresh.rows) if r.source == "b.wav")
    with pytest.raises(DatasetError, match=r"b_c000\).*b\.wav\): the source recording changed since it was imported"):
        fresh.audio(b)
    (src / "b.wav").unlink()
    with pytest.raises(DatasetError, match="the source recording is missing"):
        open_dataset(tmp_path / "ref").audio(b)
    _refused_by_import(src, tmp_path / "ref", DatasetError, "cannot resume, the dataset was made with other settings",
                       reference=False)
    manifest = tmp_path / "ref" / "manifest.csv"  # a manifest edited to reach outside the imported folder
    manifest.write_text(manifest.read_text().replace(",a.wav,", ",../a.wav,"))
    edited = open_dataset(tmp_path / "ref")
    a = next(i for i, r in enumerate(edited.rows) if r.clip_id == "a_c000")
    with pytest.raises(DatasetError, match=r"a_c000\): field 'source' '\.\./a\.wav' is not a file name of the"):
        edited.audio(a)


def test_an_include_that_is_no_regular_expression_is_refused_naming_it(src, tmp_path):
    _refused_by_import(src, tmp_path / "ds", ValueError, r"include \(--include\) '\[a' is not a regular expression",
                       include="[a")


def _relabel(**rows):
    """Write the labels CSV with other labels for some files (``b=(material, weight_g, take, capsule_id)``)."""
    return lambda src: _labels_csv(src.parent / "labels.csv", {**LABELS, **{f"{k}.wav": v for k, v in rows.items()}})


CHANGES = {
    "target": (_relabel(b=("rice", "5.0", "1", "")), r"b.wav \(weight_g 3.0 -> 5.0\)"),
    "material and take": (_relabel(c=("salt", "4.0", "2", "")),  # the capsule_id defaults to the material
                          r"c.wav \(material 'sand' -> 'salt', take 0 -> 2, capsule_id 'sand' -> 'salt'\)"),
    "capsule": (_relabel(a=("rice", "2.0", "0", "box-7")), r"a.wav \(capsule_id 'rice' -> 'box-7'\)"),
    "audio": (lambda src: _wav(src / "a.wav", seed=9), r"a.wav \(audio \(sha256\)\)"),
    "deleted": (lambda src: (src / "c.wav").unlink(), r"c.wav \(gone from SRC\)"),
}


@pytest.mark.parametrize(("change", "message"), CHANGES.values(), ids=CHANGES.keys())
def test_a_rerun_after_a_source_changed_is_refused_naming_it(src, tmp_path, change, message):
    _import(src, tmp_path / "ds")
    change(src)
    _refused_by_import(src, tmp_path / "ds", DatasetError, rf"sources changed since they were imported \(1\): "
                       rf"{message}\. Nothing was written: import with --on-change reimport")


def test_reimport_gives_what_a_fresh_import_of_the_new_sources_gives(src, tmp_path):
    _import(src, tmp_path / "ds")
    _wav(src / "a.wav", seed=9)
    (src / "c.wav").unlink()
    _relabel(b=("salt", "5.0", "3", "box-7"))(src)  # sand, c.wav's, goes
    summary = import_main(_argv(src, tmp_path / "ds", "--on-change", "reimport"))
    _import(src, tmp_path / "fresh")
    assert _rows(tmp_path / "ds") == _rows(tmp_path / "fresh")
    assert open_dataset(tmp_path / "ds").materials == open_dataset(tmp_path / "fresh").materials
    assert sorted(p.name for p in (tmp_path / "ds" / "audio").iterdir()) == [
        f"{stem}_c{k:03d}.flac" for stem in "ab" for k in range(3)]  # c.wav's clips are gone
    assert summary.changed == ("a.wav", "b.wav", "c.wav") and summary.written == 6
    assert summary.ignored_labels == ("c.wav",)
    assert "labels of files not in SRC ignored (1): c.wav" in str(summary)
    open_dataset(tmp_path / "ds").verify()


@pytest.mark.parametrize(("option", "value", "named"), [("clip_s", 0.2, "clip_s"), ("channels", "1,0", "channels"),
                                                      ("target", "weight_g:kg", "target")])
def test_a_rerun_with_other_settings_is_refused(src, tmp_path, option, value, named):
    _import(src, tmp_path / "ds")
    _refused_by_import(src, tmp_path / "ds", DatasetError, f"other settings.*{named}", **{option: value})


# ---- the --out folder ----------------------------------------------------------------------------------------
def _users_folder(src, out):
    (out / "audio").mkdir(parents=True, exist_ok=True)
    _wav(out / "audio" / "mine.wav")
    (out / "audio" / "notes.txt").write_text("my notes")


def _dataset_with_users_files(src, out):
    _import(src, out)
    _users_folder(src, out)


@pytest.mark.parametrize(("make", "message"), [
    (_users_folder, r"not empty and not a dataset \(no dataset.json\); it holds audio"),
    (_dataset_with_users_files, r"holds 2 files the manifest does not list.*mine.wav, notes.txt"),
], ids=["not a dataset", "a dataset"])
def test_an_out_folder_holding_a_users_files_is_refused_and_nothing_deleted(src, tmp_path, make, message):
    make(src, tmp_path / "ds")
    _refused_by_import(src, tmp_path / "ds", DatasetError, message)
    assert (tmp_path / "ds" / "audio" / "notes.txt").read_text() == "my notes"


# ---- labels ----------------------------------------------------------------------------------------------------
def _write_labels(text, encoding="utf-8"):
    return lambda src: (src.parent / "labels.csv").write_bytes(text.encode(encoding))


BAD_LABELS = {
    "latin-1": (_write_labels("file,material\na.wav,café\n", "latin-1"),
                r"labels.csv: the labels CSV is not UTF-8 text \(byte 0xe9 at \d+\); save it as UTF-8", {}),
    "listed twice": (_write_labels("file,material\na.wav,rice\nb.wav,rice\na.wav,sand\n"),
                     r"labels.csv: rows 2 and 4 both label 'a.wav'", {}),
    "no target column": (_write_labels("file,material\na.wav,rice\n"),
                         r"labels.csv: the labels CSV needs a 'matches' column \(the --target column\)",
                         {"target": "matches:count"}),
    "unlabelled": (_write_labels("file,material\na.wav,rice\n"),
                   r"b.wav, c.wav: no label in the labels CSV .*labels.csv; every file in .*src needs labels", {}),
}


@pytest.mark.parametrize(("damage", "message", "options"), BAD_LABELS.values(), ids=BAD_LABELS.keys())
def test_a_bad_labels_csv_is_refused_naming_it(src, tmp_path, damage, message, options):
    damage(src)
    _refused_by_import(src, tmp_path / "ds", DatasetError, message, **options)


@pytest.mark.parametrize(("column", "value", "message"), [
    ("weight_g", "inf", "is 'inf'; it must be a finite number >= 0"),
    ("weight_g", "nan", "is 'nan'; it must be a finite number >= 0"),
    ("weight_g", "-1.5", "is '-1.5'; it must be a finite number >= 0"),
    ("take", "-1", "is '-1'; it must be a finite number >= 0"),
    ("take", "1.5", "is not a valid int: '1.5'"),
])
def test_a_bad_target_or_take_is_refused_naming_file_and_column(src, tmp_path, column, value, message):
    values = {"weight_g": "2.0", "take": "0", column: value}
    _write_labels(f"file,material,weight_g,take\na.wav,rice,2.0,0\nb.wav,rice,{values['weight_g']},"
                  f"{values['take']}\nc.wav,sand,4.0,0\n")(src)
    _refused_by_import(src, tmp_path / "ds", DatasetError, rf"b.wav: label '{column}' {message}")


def test_a_pattern_without_the_target_group_is_refused(src, tmp_path):
    with pytest.raises(ValueError, match=r"pattern .* has no \(\?P<matches>...\) group \(the --target column\)"):
        import_folder(src, tmp_path / "ds", pattern=r"(?P<material>\w)\.wav", target="matches:count")
    assert not (tmp_path / "ds").exists()


def test_a_labels_csv_with_a_bom_and_without_targets_imports(src, tmp_path):
    _labels_csv(tmp_path / "labels.csv", {name: values[:1] for name, values in LABELS.items()},
                header="file,material", encoding="utf-8-sig")
    _import(src, tmp_path / "ds")
    assert all(np.isnan(r.weight_g) for r in open_dataset(tmp_path / "ds").rows)  # weight_g absent: unknown


# ---- audio -----------------------------------------------------------------------------------------------------
BAD_AUDIO = {
    "0 frames": (lambda path: sf.write(path, np.zeros((0, 2), np.float32), 48000), r"b.wav: no audio \(0 frames\)",
                 {}),
    "unreadable": (lambda path: path.write_bytes(b"RIFF, but not audio"), r"b.wav: unreadable audio", {}),
    "6 dB over at 48 kHz": (lambda path: _wav(path, peak=2.0, subtype="FLOAT"),
                            r"b.wav: samples beyond full scale \(peak 2, \+6.0 dBFS\)", {}),
    "6 dB over at 44.1 kHz": (lambda path: _wav(path, peak=2.0, rate=44100, subtype="FLOAT"),
                              r"b.wav: samples beyond full scale \(peak 2, \+6.0 dBFS\)", {}),
    "nan": (lambda path: sf.write(path, np.full((4800, 2), np.nan, np.float32), 48000, subtype="FLOAT"),
            r"b.wav: NaN or inf samples", {}),
    "too few channels": (lambda path: _wav(path, channels=1), r"b.wav: has 1 channels, too few for --channels 0,1",
                         {"channels": "0,1"}),
}


@pytest.mark.parametrize(("damage", "message", "options"), BAD_AUDIO.values(), ids=BAD_AUDIO.keys())
def test_bad_audio_is_refused_naming_the_file_before_anything_is_written(src, tmp_path, damage, message, options):
    damage(src / "b.wav")  # a.wav, before it, would be imported first
    _refused_by_import(src, tmp_path / "ds", DatasetError, message, **options)


def test_the_overshoot_of_resampling_a_full_scale_source_is_clipped(src, tmp_path):
    square = np.tile(np.repeat([1.0, -1.0], 50), 160)[:, None].astype(np.float32)  # 0.36 s at 44.1 kHz, ±1
    for name in LABELS:
        sf.write(src / name, square, 44100, subtype="FLOAT")
    _import(src, tmp_path / "ds")
    ds = open_dataset(tmp_path / "ds")
    assert max(np.abs(ds.audio(i)).max() for i in range(len(ds))) == pytest.approx(1.0, abs=1e-6)


# ---- the command line ---------------------------------------------------------------------------------------
def _argv(src, out, *options):
    return [str(src), "--out", str(out), "--labels", str(src.parent / "labels.csv"), "--clip-s", "0.1",
            "--no-progress", *options]


@pytest.mark.parametrize(("options", "message"), [
    (["--clip-s", "0"], r"clip_s \(--clip-s\) must be a finite number of seconds, .* got 0.0"),
    (["--clip-s", "nan"], r"clip_s \(--clip-s\) must be .* got nan"),
    (["--clip-s", "inf"], r"clip_s \(--clip-s\) must be .* got inf"),
    (["--hop-s", "-0.1"], r"hop_s \(--hop-s\) must be .* got -0.1"),
    (["--hop-s", "0"], r"hop_s \(--hop-s\) must be .* got 0.0"),
    (["--channels", "0,1,2"], r"channels \(--channels\) must be two source channels >= 0.* got '0,1,2'"),
    (["--channels=-1,0"], r"channels \(--channels\) must be .* got '-1,0'"),
    (["--channels", "1"], r"channels \(--channels\) must be .* got '1'"),
    (["--target", "matches"], r"--target must be COLUMN:UNIT \(e.g. matches:count\), got 'matches'"),
])
def test_a_bad_option_is_one_line_naming_it(src, tmp_path, refused, options, message):
    refused(import_main, _argv(src, tmp_path / "ds", *options), rf"error: {message}$")
    assert not (tmp_path / "ds").exists()


def _file(path):
    path.write_text("not a folder")
    return path


@pytest.mark.parametrize(("paths", "message"), [
    (lambda src, tmp: (tmp / "nowhere", tmp / "ds"), r"nowhere: no such folder"),
    (lambda src, tmp: (_file(tmp / "a-file"), tmp / "ds"), r"a-file: not a folder"),
    (lambda src, tmp: (src, _file(tmp / "ds")), r"ds: is a file, not a folder"),
    (lambda src, tmp: (src, src), r"src: is SRC"),
], ids=["no SRC", "SRC a file", "out a file", "SRC as out"])
def test_a_bad_path_is_one_line_naming_it(src, tmp_path, refused, paths, message):
    source, out = paths(src, tmp_path)
    before = _files(tmp_path)
    refused(import_main, _argv(source, out), message)
    assert _files(tmp_path) == before


def test_a_missing_labels_csv_is_one_line_naming_it(src, tmp_path, refused):
    (tmp_path / "labels.csv").unlink()
    refused(import_main, _argv(src, tmp_path / "ds"), r"labels.csv: cannot read the labels CSV \(No such file")
    assert not (tmp_path / "ds").exists()


# ---- names, headers and numbers a tester found ---------------------------------------------------------------
def test_a_pattern_group_that_is_not_a_label_column_is_refused_naming_it(src, tmp_path):
    with pytest.raises(ValueError, match=r"group 'tkae' is not a label column; the groups can be material, "
                                         r"weight_g, take, capsule_id"):
        import_folder(src, tmp_path / "ds", pattern=r"(?P<tkae>\w)\.wav", material="rice")
    assert not (tmp_path / "ds").exists()


@pytest.mark.parametrize(("text", "message"), [
    ("file,material,material,take\na.wav,rice,rice,0\n", r"labels.csv: the labels CSV has the column 'material' "
                                                         r"more than once"),
    ("file,material,weight_g,take\na.wav,rice,2,0\nb.wav,rice,1_000,0\nc.wav,sand,4,0\n",
     r"b.wav: label 'weight_g' is '1_000'; write the number without '_'"),
    ("file,material,weight_g,take\na.wav,rice,2,0\nb.wav,rice,3,1_0\nc.wav,sand,4,0\n",
     r"b.wav: label 'take' is '1_0'; write the number without '_'"),
    ("file,material\na.wav,rice\nb.wav,ri\u200bce\nc.wav,sand\n", r"b.wav: label 'material' is 'ri\\u200bce', which "
                                                                   r"holds invisible or control characters"),
], ids=["duplicated column", "weight with _", "take with _", "zero-width space"])
def test_a_label_a_spreadsheet_would_not_write_is_refused_naming_file_and_column(src, tmp_path, text, message):
    _write_labels(text)(src)
    _refused_by_import(src, tmp_path / "ds", DatasetError, message)


@pytest.mark.parametrize("name", [".hidden.wav", "line\nbreak.wav"], ids=["dot", "newline"])
def test_a_file_name_that_cannot_name_clips_is_refused_before_anything_is_written(src, tmp_path, name):
    _wav(src / name)
    _write_labels("file,material\n" + "".join(f"{n},rice\n" for n in LABELS) + f'"{name}",rice\n')(src)
    _refused_by_import(src, tmp_path / "ds", DatasetError, r"src: file names .* start with '.' or hold control")
