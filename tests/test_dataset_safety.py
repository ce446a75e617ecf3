"""Nothing lost, nothing read from outside: the writer's refusals, torn rows, kill -9, paths, derived files."""

import csv
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from classifiers import SensingCore
from nico_shake_env.dataset import MANIFEST_COLUMNS, DatasetError, DatasetWriter, Verified, open_dataset
from nico_shake_env.dataset.embeddings_file import cache_files, read_embeddings, sidecar_of, write_embeddings
from nico_shake_env.record import record

CAPSULES = ["rice-1", "coins-2"]
REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A paper-protocol dataset of 2 capsules x 2 hand-overs x 4 shakes."""
    return record(tmp_path_factory.mktemp("small") / "ds", capsules=CAPSULES, shakes=4, progress=False)


def _copy(small, tmp_path) -> Path:
    return Path(shutil.copytree(small, tmp_path / "ds"))


def _rows(root) -> list[dict]:
    with (Path(root) / "manifest.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def _write_rows(root, rows, *, fieldnames=MANIFEST_COLUMNS) -> None:
    with (Path(root) / "manifest.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames)
        writer.writeheader()
        writer.writerows(rows)


def _listing(root) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(Path(root).rglob("*")) if p.is_file()}


def _rerecord(root):
    return record(root, capsules=CAPSULES, shakes=4, progress=False)


# ---- the writer starts only where it can lose nothing ------------------------------------------------------------
def test_a_folder_of_the_users_files_is_refused_and_left_as_it_was(tmp_path):
    out = tmp_path / "mine"
    (out / "audio").mkdir(parents=True)
    for i in range(4):
        sf.write(out / "audio" / f"take{i}.wav", np.zeros((100, 2), np.float32), 48000)
    (out / "audio" / "notes.txt").write_text("do not lose me")
    before = _listing(out)
    with pytest.raises(DatasetError, match=r"mine: not empty and not a dataset \(no dataset.json\); it holds audio"):
        _rerecord(out)
    assert _listing(out) == before


def test_files_the_manifest_does_not_list_are_named_and_kept(small, tmp_path):
    root = _copy(small, tmp_path)
    (root / "audio" / "notes.txt").write_text("mine")
    (root / "audio" / "draft.tmp").write_text("mine too")
    (root / "audio" / "gold-1_h0_s00.flac").write_text("a clip of no plan of this run")
    sf.write(root / "audio" / "take1.wav", np.zeros((100, 2), np.float32), 48000)
    before = _listing(root)
    with pytest.raises(DatasetError, match=r"holds 4 files the manifest does not list .*: draft.tmp, gold-1_h0_s00"
                                           r".flac, notes.txt, take1.wav\. Nothing was written or removed"):
        _rerecord(root)
    assert _listing(root) == before


def test_a_lost_manifest_keeps_every_clip(small, tmp_path):
    root = _copy(small, tmp_path)
    (root / "manifest.csv").unlink()
    before = _listing(root)
    with pytest.raises(DatasetError, match=r"manifest.csv: missing, though .*dataset.json is there"):
        _rerecord(root)
    assert _listing(root) == before


def test_an_out_that_is_a_file_is_refused_on_one_line(tmp_path, refused):
    from nico_shake_env.record import main

    (tmp_path / "file").write_text("x")
    refused(main, ["--out", str(tmp_path / "file"), "--capsules", "rice-1", "--shakes", "1", "--no-progress"],
            "file: is a file, not a folder")


@pytest.mark.parametrize(("option", "value"), [("--shakes", "0"), ("--handovers", "-1"), ("--seed", "-2"),
                                               ("--workers", "0"), ("--capsules", "gold-1"),
                                               ("--capsules", "rice-1,rice-1")])
def test_the_recorders_options_are_checked_before_anything_is_written(tmp_path, refused, option, value):
    from nico_shake_env.record import main

    expected = {"gold-1": "unknown capsule 'gold-1'", "rice-1,rice-1": r"capsules names \['rice-1'\] more than once"}
    refused(main, ["--out", str(tmp_path / "ds"), option, value, "--no-progress"],
            rf"error: .*{expected.get(value, option.lstrip('-') + '.*' + value)}")
    assert not (tmp_path / "ds").exists()


@pytest.mark.parametrize("tear", ["no-newline", "bad-sha256", "absent-file"])
def test_a_torn_last_row_is_dropped_and_its_clip_made_again(small, tmp_path, tear):
    root = _copy(small, tmp_path)
    whole = (root / "manifest.csv").read_bytes()
    rows = _rows(root)
    _write_rows(root, rows[:6])
    last = root / rows[5]["file"]
    if tear == "no-newline":
        (root / "manifest.csv").write_bytes((root / "manifest.csv").read_bytes().rstrip(b"\r\n")[:-7])
    elif tear == "bad-sha256":
        last.write_bytes(last.read_bytes()[:-100])
    else:
        last.unlink()
    _rerecord(root)
    assert (root / "manifest.csv").read_bytes() == whole
    open_dataset(root).verify()


def test_a_bad_row_before_the_last_is_refused(small, tmp_path):
    root = _copy(small, tmp_path)
    rows = _rows(root)
    (root / rows[2]["file"]).write_bytes(b"damaged")
    before = _listing(root)
    with pytest.raises(DatasetError, match=r"manifest.csv, row 4: its file is absent or fails its sha256; only a torn "
                                           "last row is dropped"):
        _rerecord(root)
    assert _listing(root) == before


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process table from /proc")
def test_after_kill_9_of_the_recorder_its_workers_end_and_a_rerun_gives_the_same_manifest(small, tmp_path):
    out = tmp_path / "killed"
    code = ("import sys; from nico_shake_env.record import record; "
            f"record(sys.argv[1], capsules={CAPSULES!r}, shakes=4, workers=2, progress=False)")
    child = subprocess.Popen([sys.executable, "-c", code, str(out)], cwd=REPO)
    deadline = time.monotonic() + 120
    workers: list[int] = []
    while time.monotonic() < deadline:
        workers = [p for p in _children(child.pid) if _alive(p)]
        if len(workers) >= 2 and (out / "manifest.csv").is_file() and _rows(out):
            break
        if child.poll() is not None:
            pytest.fail("the recorder ended before it could be killed")
        time.sleep(0.05)
    assert len(workers) >= 2, "the recorder's pool did not start"
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    killed_at = time.monotonic()
    while any(_alive(p) for p in workers) and time.monotonic() - killed_at < 10:
        time.sleep(0.1)
    assert not any(_alive(p) for p in workers), f"workers {workers} outlived their recorder by 10 s"
    _rerecord(out)
    assert (out / "manifest.csv").read_bytes() == (small / "manifest.csv").read_bytes()


# ---- paths: nothing read from outside the dataset ----------------------------------------------------------------
@pytest.mark.parametrize("file", ["../../../../etc/passwd", "/etc/passwd", "audio/../../outside.flac",
                                  "../outside.flac", "audio\\rice.flac", "link/outside.flac", "."])
def test_a_path_outside_the_dataset_is_refused_whether_or_not_it_exists(small, tmp_path, file):
    root = _copy(small, tmp_path)
    shutil.copy(root / _rows(root)[0]["file"], tmp_path / "outside.flac")  # a valid clip, outside
    (root / "link").symlink_to(tmp_path)
    messages = []
    for name in (file, file.replace("passwd", "no-such-file").replace("outside", "absent")):
        rows = _rows(root)
        _write_rows(root, [dict(rows[0], file=name)] + rows[1:])
        with pytest.raises(DatasetError) as refused:
            open_dataset(root)
        messages.append(str(refused.value).replace("no-such-file", "passwd").replace("absent", "outside"))
    assert "row 2: field 'file'" in messages[0] and "is not a relative path inside the dataset folder" in messages[0]
    assert messages[0] == messages[1]


# ---- what dataset.json and the manifest must say -----------------------------------------------------------------
def test_version_1_datasets_read(small, tmp_path):
    root = _copy(small, tmp_path)
    v1 = MANIFEST_COLUMNS[: MANIFEST_COLUMNS.index("start_sample") + 1]
    _write_rows(root, [{k: r[k] for k in v1} for r in _rows(root)], fieldnames=v1)
    info = json.loads((root / "dataset.json").read_text())
    (root / "dataset.json").write_text(json.dumps({**info, "format_version": 1}))
    dataset = open_dataset(root)
    assert dataset.verify().read == len(dataset) == 16 and np.isnan(dataset.rows[0].noise_gain)


@pytest.mark.parametrize(("change", "message"), [
    (lambda info: info["backend_settings"].pop("sim_version"), "a simulated dataset without backend_settings.sim_"),
    (lambda info: info.update(backend="nico"), "row 2: field 'backend' is 'sim', but dataset.json says 'nico'"),
    (lambda info: info.update(audio="maybe"), "field 'audio' must be"),
])
def test_a_dataset_json_that_hides_what_made_the_clips_is_refused(small, tmp_path, change, message):
    root = _copy(small, tmp_path)
    info = json.loads((root / "dataset.json").read_text())
    change(info)
    (root / "dataset.json").write_text(json.dumps(info))
    with pytest.raises(DatasetError, match=message):
        open_dataset(root)


@pytest.mark.parametrize(("field", "value"), [("materials", "rice"), ("materials", ["rice", "rice"]),
                                              ("backend_settings", "sim"), ("sample_rate", -48000),
                                              ("sample_rate", True)])
def test_dataset_json_fields_of_the_wrong_type_are_named(small, tmp_path, field, value):
    root = _copy(small, tmp_path)
    info = json.loads((root / "dataset.json").read_text())
    (root / "dataset.json").write_text(json.dumps({**info, field: value}))
    with pytest.raises(DatasetError, match=rf"dataset.json: field '{field}' must be"):
        open_dataset(root)


def test_a_manifest_that_is_not_csv_is_named(small, tmp_path):
    root = _copy(small, tmp_path)
    text = (root / "manifest.csv").read_text()
    (root / "manifest.csv").write_text(text + '"' + "x" * 200_000 + "\n")
    with pytest.raises(DatasetError, match=r"manifest.csv, row \d+: not CSV"):
        open_dataset(root)


def test_an_embeddings_folder_that_links_outside_the_dataset_is_refused(embedded, tmp_path):
    from nico_shake_env.envs import embeddings

    root = _copy(embedded, tmp_path)
    shutil.move(root / "embeddings", tmp_path / "elsewhere")
    (root / "embeddings").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(DatasetError, match="the embeddings cache: field 'file' .* is not a relative path inside"):
        embeddings.store("0" * 64, open_dataset(root))


@pytest.mark.parametrize(("name", "content", "message"), [
    ("manifest.csv", b"\xff\xfe\x00binary\x00", "manifest.csv: not UTF-8 text"),
    ("dataset.json", b"\x89PNG\r\n\x1a\n\x00", "dataset.json: not JSON in UTF-8"),
    ("dataset.json", b"[1, 2]", "dataset.json: not a JSON object but list"),
])
def test_binary_or_wrong_metadata_is_named(small, tmp_path, name, content, message):
    root = _copy(small, tmp_path)
    (root / name).write_bytes(content)
    with pytest.raises(DatasetError, match=message):
        open_dataset(root)


@pytest.mark.parametrize(("field", "value"), [("weight_g", "inf"), ("weight_g", "-3"), ("n_samples", "0"),
                                              ("noise_gain", "1.5"), ("clip_id", "../x"), ("sha256", "abc"),
                                              ("weight_g", "nan"), ("capsule_id", "rice-1\x00"),
                                              ("group", "rice-1/h0\x07")])
def test_impossible_values_are_refused_naming_row_and_field(small, tmp_path, field, value):
    root = _copy(small, tmp_path)
    rows = _rows(root)
    _write_rows(root, rows[:2] + [dict(rows[2], **{field: value})] + rows[3:])
    with pytest.raises(DatasetError, match=rf"row 4: field '{field}'"):
        open_dataset(root)


def test_the_writer_refuses_a_clip_id_that_is_not_a_file_name(tmp_path):
    writer = DatasetWriter(tmp_path / "ds", {"materials": ["a"]})
    with pytest.raises(DatasetError, match=r"field 'clip_id' '\.\./escape' cannot name a file"):
        writer.add(np.zeros((10, 2), np.float32), 48000, clip_id="../escape", material="a")
    assert not (tmp_path / "escape.flac").exists()


# ---- derived files: embeddings vouched for by their sidecar ------------------------------------------------------
@pytest.fixture(scope="module")
def embedded(small, tmp_path_factory):
    """``small`` with the shipped core's embeddings of every clip."""
    from nico_shake_env.envs import embeddings

    root = Path(shutil.copytree(small, tmp_path_factory.mktemp("embedded") / "ds"))
    embeddings.fill(root, workers=1)
    return root


def _cache(root) -> Path:
    (path,) = cache_files(root, open_dataset(root).manifest_sha256)
    return path


def _read(root, weights=None):
    dataset = open_dataset(root)
    return read_embeddings(_cache(root), manifest_sha256=dataset.manifest_sha256,
                           clips={r.clip_id for r in dataset.rows}, weights=weights)


def _rewrite_cache(path, ids, vectors, *, keep_sidecar: bool):
    side = sidecar_of(path).read_text()
    side_json = json.loads(side)
    write_embeddings(path, list(ids), vectors, weights=side_json["weights_sha256"],
                     manifest_sha256=side_json["manifest_sha256"])
    if keep_sidecar:
        sidecar_of(path).write_text(side)


def test_swapped_embeddings_are_refused(embedded, tmp_path):
    root = _copy(embedded, tmp_path)
    ids, vectors = _read(root)
    _rewrite_cache(_cache(root), ids, vectors[[1, 0, *range(2, len(ids))]], keep_sidecar=True)
    with pytest.raises(DatasetError, match=r"\.npz: sha256 does not match its sidecar"):
        _read(root)
    with pytest.raises(DatasetError, match=r"\.npz: sha256 does not match its sidecar"):
        open_dataset(root).verify()


@pytest.mark.parametrize(("damage", "message"), [
    (lambda ids, v: (ids, np.full_like(v, np.nan)), "NaN or inf embeddings of clips"),
    (lambda ids, v: (np.array(["ghost", *ids[1:]]), v), r"clips \['ghost'\] are not in the manifest"),
])
def test_embeddings_no_clip_could_have_are_refused(embedded, tmp_path, damage, message):
    root = _copy(embedded, tmp_path)
    ids, vectors = damage(*_read(root))
    _rewrite_cache(_cache(root), ids, vectors, keep_sidecar=False)
    with pytest.raises(DatasetError, match=message):
        _read(root)


def test_embeddings_without_their_sidecar_or_of_other_weights_are_refused(embedded, tmp_path):
    root = _copy(embedded, tmp_path)
    with pytest.raises(DatasetError, match="field 'weights_sha256'"):
        _read(root, weights="0" * 64)
    sidecar_of(_cache(root)).unlink()
    with pytest.raises(DatasetError, match="no sidecar .* vouches for it"):
        _read(root)


def test_a_dataset_of_embeddings_replays_as_its_audio_and_names_the_record_command(embedded, tmp_path):
    import gymnasium as gym
    import torch

    import nico_shake_env  # noqa: F401  (registers the ids)
    from classifiers import SensingCore

    root = _copy(embedded, tmp_path)
    heard = _episode(gym.make("NicoShake-v1", backend="replay", dataset=str(embedded), **PAPER_GRID))
    for row in _rows(root):
        (root / row["file"]).unlink()
    info = json.loads((root / "dataset.json").read_text())
    (root / "dataset.json").write_text(json.dumps({**info, "audio": "absent"}))
    dataset = open_dataset(root)
    assert dataset.verify() == Verified(clips=16, read=0, absent=16, embeddings=1)
    with pytest.raises(DatasetError, match=r"holds shake embeddings and no audio; record its audio with "
                                           r"`python -m nico_shake_env.record --backend sim --protocol paper "
                                           r"--capsules rice-1,coins-2 --shakes 4 --handovers 2 --seed 0 --out DIR`"):
        dataset.audio(0)
    from nico_shake_env.envs import embeddings

    embeddings._STORES.clear()
    embeddings._ON_DISK.clear()
    assert _episode(gym.make("NicoShake-v1", backend="replay", dataset=str(root), **PAPER_GRID)) == heard
    other = SensingCore.load_default()
    with torch.no_grad():
        next(other.model.parameters()).add_(1e-3)
    with pytest.raises(DatasetError, match=r"row 2 \(rice-1_h0_s00\) and 15 more clips: this dataset holds shake "
                                           r"embeddings of another sensing core and no audio"):
        gym.make("NicoShake-v1", backend="replay", dataset=str(root), sensing=other, **PAPER_GRID)


PAPER_GRID = {"angles": (0.0, 90.0), "frequencies": (1.0,)}  # the movements the paper protocol records


def _episode(env) -> list:
    """The observations of one episode of shakes at the paper's movement (angle 0, 1 Hz)."""
    obs, _ = env.reset(seed=3)
    seen = [obs.tolist()]
    shake = 1 + env.unwrapped.commands.index(next(c for c in env.unwrapped.commands
                                                  if (c.angle_deg, c.frequency_hz, c.count) == (0, 1, 1)))
    for _ in range(3):
        obs, *_ = env.step(shake)
        seen.append(obs.tolist())
    env.close()
    return seen


# ---- more of the same kinds -------------------------------------------------------------------------------------
@pytest.mark.parametrize("link", ["audio", "manifest.csv", "dataset.json"])
def test_a_dataset_folder_whose_parts_are_links_is_refused_before_writing(small, tmp_path, link):
    root = _copy(small, tmp_path)
    outside = tmp_path / f"outside-{link}"
    shutil.move(root / link, outside)
    (root / link).symlink_to(outside)
    before = {**_listing(root), **_listing(tmp_path / "outside-audio")} if link == "audio" else _listing(root)
    with pytest.raises(DatasetError, match=rf"\['{re.escape(link)}'\] are links, which would write outside"):
        _rerecord(root)
    assert before == ({**_listing(root), **_listing(outside)} if link == "audio" else _listing(root))


@pytest.mark.parametrize(("edit", "message"), [
    (lambda rows, header: (rows[:1] + [dict(rows[1], weight_g="4_5")] + rows[2:], header), r"row 3: field 'weight_g'"),
    (lambda rows, header: (rows[:2] + [dict(rows[2], clip_id="twin")] + rows[3:] + [dict(rows[2])], header),
     r"row 18: field 'file' .* is row 4's file too"),
])
def test_manifest_values_python_would_read_wrongly_are_refused(small, tmp_path, edit, message):
    root = _copy(small, tmp_path)
    rows, header = edit(_rows(root), MANIFEST_COLUMNS)
    _write_rows(root, rows, fieldnames=header)
    with pytest.raises(DatasetError, match=message):
        open_dataset(root)


def test_a_manifest_with_a_column_twice_or_a_row_too_long_is_refused(small, tmp_path):
    root = _copy(small, tmp_path)
    text = (root / "manifest.csv").read_text().splitlines()
    (root / "manifest.csv").write_text("\n".join([text[0] + ",weight_g"] + [line + ",99" for line in text[1:]]) + "\n")
    with pytest.raises(DatasetError, match=r"columns \['weight_g'\] appear more than once"):
        open_dataset(root)
    (root / "manifest.csv").write_text("\n".join(text[:3] + [text[3] + ",EXTRA"] + text[4:]) + "\n")
    with pytest.raises(DatasetError, match=r"row 4: more fields than the header's"):
        open_dataset(root)


def test_a_null_backend_settings_is_named(small, tmp_path):
    root = _copy(small, tmp_path)
    info = json.loads((root / "dataset.json").read_text())
    (root / "dataset.json").write_text(json.dumps({**info, "backend_settings": None}))
    with pytest.raises(DatasetError, match="field 'backend_settings' must be an object, got None"):
        open_dataset(root)


@pytest.mark.parametrize(("damage", "message"), [
    (lambda ids, v: (ids, v.astype(np.float64) * 1e300), "do not make one float16 or float32 vector per clip"),
    (lambda ids, v: (ids, np.zeros((len(ids), 3), np.float32)), "embeddings of size 3, its sidecar says 3 and the "
                                                                 "core makes 64"),
])
def test_embeddings_a_core_cannot_use_are_refused(embedded, tmp_path, damage, message):
    from nico_shake_env.envs import embeddings

    root = _copy(embedded, tmp_path)
    ids, vectors = damage(*_read(root))
    _rewrite_cache(_cache(root), ids, vectors, keep_sidecar=False)
    core = SensingCore.load_default()
    with pytest.raises(DatasetError, match=message):
        embeddings.store(embeddings.weights_key(core), open_dataset(root), settings=embeddings.core_settings(core))


def test_a_sidecar_that_is_not_an_object_or_a_cache_that_is_a_folder_is_named(embedded, tmp_path):
    root = _copy(embedded, tmp_path)
    sidecar_of(_cache(root)).write_text("[]")
    with pytest.raises(DatasetError, match=r"\.json: not a sidecar of shake embeddings \(a JSON list\)"):
        open_dataset(root).verify()
    root = _copy(embedded, tmp_path / "again")
    cache = _cache(root)
    cache.unlink()
    cache.mkdir()
    with pytest.raises(DatasetError, match=r"\.npz: cannot read the embeddings file"):
        open_dataset(root).verify()


def test_a_core_with_the_same_weights_and_other_settings_neither_reads_nor_overwrites_the_cache(embedded, tmp_path,
                                                                                                   monkeypatch):
    from dataclasses import replace

    import torch

    from nico_shake_env.envs import embeddings

    for name in ("_STORES", "_ON_DISK", "_SETTINGS"):  # as a new process starts
        monkeypatch.setattr(embeddings, name, {})
    root = _copy(embedded, tmp_path)
    dataset, core = open_dataset(root), SensingCore.load_default()
    weights, settings = embeddings.weights_key(core), embeddings.core_settings(core)
    other = {**settings, "features": replace(core.features, top_db=core.features.top_db + 10).to_dict()}
    with pytest.raises(DatasetError, match="field 'core' is"):
        embeddings.store(weights, dataset, settings=other)
    before = _cache(root).read_bytes()
    embeddings._STORES[weights] = {embeddings.clip_key(dataset, r.clip_id): torch.zeros(64) for r in dataset.rows}
    with pytest.warns(UserWarning, match="holds those of a core with other settings"):
        embeddings.save(weights, dataset, settings=other)
    assert _cache(root).read_bytes() == before
    with pytest.raises(ValueError, match="two sensing cores with the weights .* but other settings in one process"):
        embeddings.store(weights, settings=settings)
