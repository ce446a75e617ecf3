"""Datasets: round trips, every damaged-file error, resume, worker independence, import of real audio."""

import csv
import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

import nico_shake_env
from nico_shake_env import ShakeCommand
from nico_shake_env.backends import ReplayBackend
from nico_shake_env.dataset import FORMAT_VERSION, DatasetError, DatasetWriter, open_dataset
from nico_shake_env.dataset.importer import import_folder
from nico_shake_env.record import main as record_main
from nico_shake_env.record import record

RAMP = Path(__file__).resolve().parents[1] / "recordings" / "ramp-rolling-bulk"  # real audio, CC-BY 4.0 (README)
CAPSULES = "rice-1,coins-2"


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A paper-protocol dataset of 2 capsules x 2 hand-overs x 4 shakes, recorded with 1 worker."""
    out = tmp_path_factory.mktemp("small")
    record_main(["--out", str(out), "--capsules", CAPSULES, "--shakes", "4", "--no-progress"])
    return out


def _manifest(root):
    with (Path(root) / "manifest.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def _rewrite(root, rows):
    with (Path(root) / "manifest.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, rows[0].keys())
        w.writeheader()
        w.writerows(rows)


def test_recorded_dataset_reads_back(small):
    ds = open_dataset(small)
    assert len(ds) == 16 and ds.info["protocol"] == "paper" and ds.info["format_version"] == FORMAT_VERSION
    ds.verify()
    row = ds.rows[0]
    assert (row.capsule_id, row.material, row.weight_g, row.handover, row.angle_deg) == ("rice-1", "rice", 4.5, 0, 0.0)
    assert [r.angle_deg for r in ds.rows[:4]] == [0.0, 0.0, 90.0, 90.0]
    assert ds.audio(0).shape == (30000, 2) and ds.audio(0).dtype == np.float32  # 625 ms at 48 kHz
    assert {r.group for r in ds.rows} == {"rice-1/h0", "rice-1/h1", "coins-2/h0", "coins-2/h1"}


def test_workers_write_identical_files(small, tmp_path):
    record(tmp_path, capsules=CAPSULES.split(","), shakes=4, workers=2, progress=False)
    assert [(r["clip_id"], r["sha256"]) for r in _manifest(tmp_path)] == [
        (r["clip_id"], r["sha256"]) for r in _manifest(small)]


def _blas_threads(_job) -> int:
    from threadpoolctl import threadpool_info

    return max(pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas")


def test_local_workers_run_blas_on_one_thread_each():
    from nico_shake_env.parallel import ordered_map

    assert list(ordered_map(_blas_threads, range(4), workers=2)) == [1, 1, 1, 1]


def test_resume_after_an_interrupted_run(small, tmp_path):
    shutil.copytree(small, tmp_path / "ds")
    root = tmp_path / "ds"
    rows = _manifest(root)
    _rewrite(root, rows[:5])  # killed after 5 rows ...
    (root / "audio" / "coins-2_h0_s00.flac.tmp").write_bytes(b"partial")  # ... while writing another clip
    record(root, capsules=CAPSULES.split(","), shakes=4, progress=False)
    assert [(r["clip_id"], r["sha256"]) for r in _manifest(root)] == [(r["clip_id"], r["sha256"]) for r in rows]
    assert not list((root / "audio").glob("*.tmp"))


def test_a_stopped_recording_ends_after_its_hand_over_and_resumes_to_the_same_files(small, tmp_path):
    import threading

    stop = threading.Event()
    stop.set()
    record(tmp_path, capsules=CAPSULES.split(","), shakes=4, progress=False, stop=stop)
    assert {r["group"] for r in _manifest(tmp_path)} == {"rice-1/h0"}
    record(tmp_path, capsules=CAPSULES.split(","), shakes=4, progress=False)
    assert [(r["clip_id"], r["sha256"]) for r in _manifest(tmp_path)] == [
        (r["clip_id"], r["sha256"]) for r in _manifest(small)]


def test_resume_with_other_settings_is_refused(small, tmp_path):
    shutil.copytree(small, tmp_path / "ds")
    with pytest.raises(DatasetError, match="other settings"):
        record(tmp_path / "ds", capsules=CAPSULES.split(","), shakes=4, seed=1, progress=False)


def test_replay_gives_back_the_recorded_samples(small):
    ds = open_dataset(small)
    replay = ReplayBackend(small, seed=0)
    replay.load("coins-2")
    rec = replay.shake(ShakeCommand(80, 1.1, 2))  # nearest recorded: 90 degrees, 1 Hz
    recorded = {r.clip_id: ds.audio(i) for i, r in enumerate(ds.rows)
                if r.capsule_id == "coins-2" and r.angle_deg == 90}
    heard = [rec.shake(0), rec.shake(1)]
    matches = [[k for k, a in recorded.items() if np.array_equal(a, h)] for h in heard]
    assert all(len(m) == 1 for m in matches) and matches[0] != matches[1]  # no repeat before all are used
    assert rec.sample_rate == 48000 and rec.capsule_id == "coins-2"


def test_replay_episodes_are_one_hand_over_deterministic_and_cycle_through_its_repetitions(small):
    ds = open_dataset(small)
    handover_of = {r.clip_id: r.handover for r in ds.rows}

    def episode(seed, handover=None):
        replay = ReplayBackend(small, seed=seed)
        replay.load("rice-1", handover=handover)
        recs = [replay.shake(ShakeCommand(0, 1.0, 1)) for _ in range(4)]
        return replay.handover, [r.audio for r in recs], [r.clip_ids[0].split("/")[1] for r in recs]

    (h, a, ids), (h2, b, _) = episode(3), episode(3)
    assert h == h2 and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert {handover_of[c] for c in ids} == {h}  # a real episode never mixes two hand-overs
    assert len(set(ids[:2])) == 2 and sorted(ids[2:]) == sorted(ids[:2])  # its 2 clips at 0 deg, then again
    assert {episode(s)[0] for s in range(8)} == {0, 1}  # the hand-over is drawn from the generator
    assert episode(0, handover=1)[0] == 1
    with pytest.raises(ValueError, match=r"holds hand-overs \[0, 1\] of rice-1, not 5"):
        episode(0, handover=5)


def test_replay_errors_say_what_the_dataset_holds(small):
    replay = ReplayBackend(small)
    with pytest.raises(ValueError, match="holds: rice-1, coins-2"):
        replay.load("sand-3")
    replay.load("rice-1")
    with pytest.raises(ValueError, match=r"capsule rice-1: nothing recorded near.*\(0.0, 1.0\), \(90.0, 1.0\)"):
        replay.shake(ShakeCommand(45, 1.0, 1))
    with pytest.raises(ValueError, match="nothing recorded near"):
        replay.shake(ShakeCommand(0, 2.0, 1))


def test_replay_mixes_external_noise(small):
    quiet, noisy = ReplayBackend(small, seed=0), ReplayBackend(small, seed=0, noise_gain=0.15)
    quiet.load("rice-1")
    noisy.load("rice-1")
    a, b = quiet.shake(ShakeCommand()).audio, noisy.shake(ShakeCommand()).audio
    assert not np.array_equal(a, b) and np.isfinite(b).all()


def test_each_hand_over_in_a_room_of_its_own_is_the_quiet_recording_with_noise_at_its_gain(small, tmp_path):
    noisy = record_main(["--out", str(tmp_path / "noisy"), "--capsules", CAPSULES, "--shakes", "4", "--no-progress",
                         "--noise-gain", "0", "0.2"])
    quiet, noisy = open_dataset(small), open_dataset(noisy)
    assert noisy.info["noise_gain"] == [0.0, 0.2] and "--noise-gain 0 0.2" in noisy.info["record_command"]
    gains = {}
    assert len(quiet.rows) == len(noisy.rows)
    for i, n in enumerate(noisy.rows):
        g = gains.setdefault(n.group, n.noise_gain)
        assert n.noise_gain == g and 0 < g < 0.2  # one gain per hand-over
        assert n.room_level_dbfs == pytest.approx(20 * np.log10(0.1 * g), abs=1e-3)  # noise at -20 dBFS, times g
        x, y = quiet.audio(i), noisy.audio(i)
        rest = y - (1 - g) * x  # the paper's mixing: (1 - g) signal + g noise at the signal's RMS
        assert np.sqrt(np.mean(rest ** 2)) == pytest.approx(g * np.sqrt(np.mean(x ** 2)), rel=1e-3)
        assert abs(np.corrcoef(rest.ravel(), x.ravel())[0, 1]) < 0.2  # what was added is not the shake
    assert len(set(gains.values())) == len(gains) == 4
    assert all(np.isnan(r.noise_gain) for r in quiet.rows)
    with pytest.raises(SystemExit):
        record_main(["--out", str(tmp_path / "bad"), "--noise-gain", "0.3", "0.1", "--no-progress"])
    from classifiers.report import main as report_main

    report = report_main(["--data", str(tmp_path / "noisy"), "--gain-bands", "0.05", "--noise-gains", "0,0.3"])
    bands = report["by_gain_band"]  # a band per recorded gain's, each hand-over's sequences in one
    assert set(bands) == {f"{int(g / 0.05) * 0.05:.2f}-{int(g / 0.05) * 0.05 + 0.05:.2f}" for g in gains.values()}
    assert sum(b["1"]["n"] for b in bands.values()) == report["by_shakes"]["1"]["n"]
    assert report["by_noise_gain"]["0"]["accuracy"] == report["by_shakes"]["1"]["accuracy"]  # gain 0 mixes nothing
    assert set(report["by_noise_gain"]) == {"0", "0.3"}
    with pytest.raises(SystemExit):
        report_main(["--data", str(small), "--gain-bands", "0.05"])  # no gain recorded


def _damaged(small, tmp_path, damage):
    root = tmp_path / "ds"
    shutil.copytree(small, root)
    rows = _manifest(root)
    damage(root, rows)
    return root


@pytest.mark.parametrize(
    ("damage", "message", "when"),
    [
        (lambda root, rows: (root / rows[3]["file"]).unlink(), "row 5: file 'audio/rice-1_h0_s03.flac' is missing",
         "open"),
        (lambda root, rows: (root / rows[3]["file"]).write_bytes((root / rows[3]["file"]).read_bytes()[:2000]),
         "row 5.*sha256", "read"),
        (lambda root, rows: _rewrite(root, rows[:1] + [dict(rows[1], sha256="0" * 64)] + rows[2:]), "row 3.*sha256",
         "read"),
        (lambda root, rows: _rewrite(root, rows + [rows[2]]), "row 18: duplicate clip_id 'rice-1_h0_s02'", "open"),
        (lambda root, rows: _rewrite(root, [dict(rows[0], material="gold")] + rows[1:]),
         "row 2: unknown material 'gold'", "open"),
        (lambda root, rows: _rewrite(root, [dict(rows[0], sample_rate="44100")] + rows[1:]),
         "row 2: sample_rate 44100", "open"),
        (lambda root, rows: _rewrite(root, [dict(rows[0], weight_g="heavy")] + rows[1:]),
         "row 2: field 'weight_g' is not a valid float", "open"),
    ],
    ids=["missing", "truncated", "checksum", "duplicate", "material", "rate-field", "malformed"],
)
def test_damaged_datasets_name_file_and_row(small, tmp_path, damage, message, when):
    root = _damaged(small, tmp_path, damage)
    with pytest.raises(DatasetError, match=message):
        open_dataset(root).verify()
    if when == "read":
        open_dataset(root)  # the manifest itself is fine: the error comes when the clip is read


def _rewrite_audio(root, rows, index, audio, rate, subtype):
    """Replace one clip by other audio and fix its checksum, so only the content check can catch it."""
    path = root / rows[index]["file"]
    sf.write(path, audio, rate, subtype=subtype, format="WAV" if subtype == "FLOAT" else "FLAC")
    rows[index]["sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    _rewrite(root, rows)


@pytest.mark.parametrize(
    ("audio", "rate", "subtype", "message"),
    [
        (np.zeros((30000, 2), np.float32), 44100, "PCM_24", "sample rate is 44100"),
        (np.zeros((30000, 1), np.float32), 48000, "PCM_24", "1 channels"),
        (np.zeros((29000, 2), np.float32), 48000, "PCM_24", "29000 samples.*truncated"),
        (np.full((30000, 2), np.nan, np.float32), 48000, "FLOAT", "NaN or inf"),
    ],
    ids=["rate", "channels", "length", "nan"],
)
def test_damaged_audio_names_file_and_row(small, tmp_path, audio, rate, subtype, message):
    root = _damaged(small, tmp_path, lambda root, rows: _rewrite_audio(root, rows, 1, audio, rate, subtype))
    with pytest.raises(DatasetError, match=rf"row 3 \(.*rice-1_h0_s01.flac\): .*{message}"):
        open_dataset(root).audio(1)


def test_missing_dataset_files_are_named(tmp_path):
    with pytest.raises(DatasetError, match="dataset.json: missing"):
        open_dataset(tmp_path)
    (tmp_path / "dataset.json").write_text(json.dumps({"format_version": 99}))
    (tmp_path / "manifest.csv").write_text("clip_id\n")
    with pytest.raises(DatasetError, match="format_version 99"):
        open_dataset(tmp_path)


def test_writer_refuses_bad_clips(tmp_path):
    writer = DatasetWriter(tmp_path, {"materials": ["rice"]})
    with pytest.raises(DatasetError, match="clip 'x': audio must be finite"):
        writer.add(np.full((10, 2), np.inf), 48000, clip_id="x")


def test_torch_dataset_loads_lazily(small):
    from nico_shake_env.dataset.torch_dataset import ClipDataset

    items = ClipDataset(open_dataset(small), indices=[0, 8])
    audio, label, weight = items[1]
    assert len(items) == 2 and tuple(audio.shape) == (30000, 2) and label == 0 and weight == 39.1  # coins-2


def test_import_the_real_ramp_recordings(tmp_path):
    summary = import_folder(RAMP, tmp_path, pattern=r"(?P<material>.+)_(?P<take>\d+)\.wav", progress=False)
    ds = open_dataset(tmp_path)
    ds.verify()
    lengths = [-(-sf.info(p).frames * 480 // 441) for p in sorted(RAMP.glob("*.wav"))]  # at 48 kHz
    assert (summary.files, summary.clips, len(ds)) == (20, sum(n // 30000 for n in lengths), len(ds))
    assert summary.dropped_tails == sum(n % 30000 > 0 for n in lengths)
    assert summary.dropped_s == pytest.approx(sum(n % 30000 for n in lengths) / 48000)
    assert ds.target.unit == "g" and "target" not in ds.info  # grams stay the default, unwritten
    assert ds.materials == ("messing_nut_M4", "plastic_spheres", "screws", "steel_nut_M3", "steel_nut_M4")
    assert {r.source for r in ds.rows} == {p.name for p in RAMP.glob("*.wav")}  # every recording imported
    for row in ds.rows:
        assert row.source.startswith(row.material + "_") and row.group == Path(row.source).stem
        assert row.handover == int(Path(row.source).stem.rsplit("_", 1)[1])
    assert ds.audio(0).shape == (30000, 2) and ds.sample_rate == 48000  # resampled from 44.1 kHz
    # Segments of one recording stay together: a group's clips are consecutive cuts of one source.
    first = [r for r in ds.rows if r.group == "screws_4"]
    assert [r.start_sample for r in first] == [30000 * k for k in range(len(first))] and len(first) >= 2


def test_import_with_a_labels_csv_and_bad_labels(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    sf.write(src / "a.wav", np.zeros(16000, np.float32), 16000)  # mono, 1 s, 16 kHz
    (tmp_path / "labels.csv").write_text("file,material,weight_g,take\na.wav,rice,9.0,4\n")
    import_folder(src, tmp_path / "ds", labels_csv=tmp_path / "labels.csv", progress=False)
    ds = open_dataset(tmp_path / "ds")
    assert len(ds) == 1 and ds.rows[0].weight_g == 9.0 and ds.audio(0).shape == (30000, 2)
    assert ds.rows[0].handover == 4  # the take column is the manifest's handover
    (tmp_path / "bad.csv").write_text("file,material,weight_g,take\na.wav,rice,9.0,second\n")
    with pytest.raises(DatasetError, match="a.wav: label 'take' is not a valid int: 'second'"):
        import_folder(src, tmp_path / "ds4", labels_csv=tmp_path / "bad.csv", progress=False)
    (tmp_path / "grams.csv").write_text("file,material,grams\na.wav,rice,heavy\n")
    with pytest.raises(DatasetError, match="a.wav: label 'grams' is not a valid float: 'heavy'"):
        import_folder(src, tmp_path / "ds5", labels_csv=tmp_path / "grams.csv", target="grams:g", progress=False)
    with pytest.raises(DatasetError, match="a.wav: file name does not match"):
        import_folder(src, tmp_path / "ds2", pattern=r"(?P<material>\w+)_\d+\.wav")
    (src / "b.wav").write_bytes(b"not audio")
    with pytest.raises(DatasetError, match="b.wav: no label"):
        import_folder(src, tmp_path / "ds3", labels_csv=tmp_path / "labels.csv")


def test_resume_keeps_files_of_another_format_and_grows_the_materials(tmp_path):
    quiet = np.zeros((100, 2), np.float32)
    fields = {"capsule_id": "x", "weight_g": 1.0, "handover": 0, "shake_index": 0, "angle_deg": 0.0,
              "frequency_hz": 1.0, "backend": "sim", "group": "g"}
    writer = DatasetWriter(tmp_path, {"materials": ["a", "b"]}, audio_format="wav")
    writer.add(quiet, 48000, clip_id="c1", material="a", **fields)
    writer.add(quiet, 48000, clip_id="c2", material="b", **fields)
    with pytest.raises(DatasetError, match="other settings"):  # the format is a setting: nothing deleted
        DatasetWriter(tmp_path, {"materials": ["a", "b"]}, audio_format="flac")
    assert sorted(p.name for p in (tmp_path / "audio").iterdir()) == ["c1.wav", "c2.wav"]
    writer = DatasetWriter(tmp_path, {"materials": ["c"]}, audio_format="wav")  # resumed with other labels
    assert writer.info["materials"] == ["a", "b", "c"] and writer.done == {"c1", "c2"}
    with pytest.raises(DatasetError, match="material 'd' is not in the dataset's materials"):
        writer.add(quiet, 48000, clip_id="c3", material="d", **fields)
    assert len(open_dataset(tmp_path)) == 2


def test_writer_refuses_audio_beyond_full_scale_for_flac(tmp_path):
    writer = DatasetWriter(tmp_path, {"materials": ["a"]})
    with pytest.raises(DatasetError, match="clip 'loud': samples beyond full scale"):
        writer.add(np.full((10, 2), 1.5, np.float32), 48000, clip_id="loud", material="a")


def test_replay_refuses_a_dataset_without_movements_and_names_the_row(tmp_path):
    import_folder(RAMP, tmp_path, pattern=r"(?P<material>.+)_(?P<take>\d+)\.wav")
    with pytest.raises(DatasetError, match=r"row 2 \(.*\): no movement"):
        ReplayBackend(tmp_path)


def test_import_refuses_two_files_with_one_stem(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    for name in ("a.wav", "a.flac"):
        sf.write(src / name, np.zeros(1000, np.float32), 48000)
    with pytest.raises(DatasetError, match=r"\['a.flac', 'a.wav'\] share a name stem"):
        import_folder(src, tmp_path / "ds", pattern=r"(?P<material>a)\.\w+")


def test_replay_tells_its_simulator_version_and_fewest_repetitions(small):
    replay = ReplayBackend(small)
    assert replay.sim_version == nico_shake_env.SIM_VERSION
    assert replay.repetitions() == 2  # 2 shakes per movement in a hand-over
