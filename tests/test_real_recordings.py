"""Users' own recordings from the command line alone: import with a numeric target, the paper's nets by task
and by take, and a streaming core trained on (and reporting) an imported label set."""

import json
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from classifiers import SensingCore
from classifiers.data import load_clips
from classifiers.paper import choose_tasks, group_mae
from classifiers.paper import main as paper_main
from classifiers.report import main as report_main
from classifiers.sensing import DEFAULT_CHECKPOINT
from classifiers.train_default import main as train_default_main
from nico_shake_env.dataset import Target, open_dataset
from nico_shake_env.dataset.importer import main as import_main

RAMP = Path(__file__).resolve().parents[1] / "recordings" / "ramp-rolling-bulk"  # real audio, CC-BY 4.0 (README)
COUNTS, TAKES = (5, 10, 20, 40), (1, 2, 3)


@pytest.fixture(scope="module")
def matchbox(tmp_path_factory):
    """One container shaken with 5 to 40 matches in 3 takes: 12 mono 16 kHz files of 1.4 s, imported with
    ``--target matches:count``; each file gives 2 clips and drops a 0.15 s tail."""
    root = tmp_path_factory.mktemp("matchbox")
    src = root / "src"
    src.mkdir()
    rng = np.random.default_rng(0)
    for count in COUNTS:
        for take in TAKES:
            audio = 0.01 * rng.standard_normal(22_400)
            for at in rng.integers(0, 22_000, size=count):  # one click per match
                audio[at: at + 400] += 0.3 * np.exp(-np.arange(400) / 60.0) * rng.standard_normal(400)
            sf.write(src / f"box_{count}_{take}.wav", audio.astype(np.float32), 16_000)
    summary = import_main([str(src), "--out", str(root / "ds"), "--pattern", r"box_(?P<matches>\d+)_(?P<take>\d+)\.wav",
                           "--material", "matches", "--target", "matches:count", "--no-progress"])
    return root / "ds", summary


def test_import_carries_a_numeric_target_from_the_file_names(matchbox, capsys):
    root, summary = matchbox
    ds = open_dataset(root)
    assert ds.target == Target("matches", "count") and ds.materials == ("matches",)
    assert json.loads((root / "dataset.json").read_text())["target"] == {"name": "matches", "unit": "count"}
    assert sorted({(r.weight_g, r.handover) for r in ds.rows}) == [(float(c), t) for c in COUNTS for t in TAKES]
    assert (summary.files, summary.clips, len(ds)) == (12, 24, 24)
    assert summary.dropped_tails == 12 and summary.dropped_s == pytest.approx(12 * 0.15)


def test_one_material_trains_the_weight_net_by_take_in_the_targets_unit(matchbox, tmp_path, refused):
    root, _ = matchbox
    assert choose_tasks(None, load_clips(root)) == ("weight",)  # the default on one material
    refused(paper_main, ["--data", str(root), "--out", str(tmp_path / "m"), "--task", "material", "--quiet"],
            "one material")
    res = paper_main(["--data", str(root), "--out", str(tmp_path / "w"), "--task", "weight", "--split", "take",
                      "--test-takes", "3", "--splits", "1", "--max-epochs", "2", "--quiet"])
    assert res == json.loads((tmp_path / "w" / "results.json").read_text())
    assert res["tasks"] == ["weight"] and res["material"] is None and res["test_takes"] == [3]
    assert res["split_sizes"] == {"train": 14, "val": 2, "test": 8}  # take 3: 4 files of 2 clips
    weight = res["weight"]
    assert (weight["name"], weight["unit"]) == ("matches", "count") and "mae_g" not in weight
    assert weight["mae"] > 0 and weight["group_mae"] > 0 and weight["baseline_mae"] > 0
    assert "mae_count" in (tmp_path / "w" / "table2_weight.csv").read_text()


def test_group_mae_averages_each_recordings_predictions_first():
    pred, truth = np.array([1.0, 3.0, 10.0, 14.0]), np.array([2.0, 2.0, 10.0, 10.0])
    assert group_mae(pred, truth, ["a", "a", "b", "b"]) == pytest.approx((0 + 2) / 2)  # per clip it would be 1.75


def test_take_split_holds_out_whole_takes_and_says_what_is_missing(matchbox, tmp_path):
    from classifiers.paper import make_split

    data = load_clips(matchbox[0])
    takes = np.array(data.takes)
    for fold in range(3):
        tr, va, te = make_split(data, "take", np.random.default_rng(fold), fold=fold)
        assert set(takes[te]) == {fold + 1} and not set(takes[tr]) & {fold + 1} and not set(takes[va]) & {fold + 1}
    with pytest.raises(ValueError, match=r"test takes \[7\] are not in the data, whose takes are \[1, 2, 3\]"):
        make_split(data, "take", np.random.default_rng(0), test_takes=[7])


@pytest.fixture(scope="module")
def ramp(tmp_path_factory):
    """The real ramp recordings, imported twice: 0.625 s clips, and clips every 0.3 s (another manifest)."""
    root = tmp_path_factory.mktemp("ramp")
    pattern = r"(?P<material>.+)_(?P<take>\d+)\.wav"
    import_main([str(RAMP), "--out", str(root / "cut"), "--pattern", pattern, "--no-progress"])
    import_main([str(RAMP), "--out", str(root / "hop"), "--pattern", pattern, "--hop-s", "0.3", "--no-progress"])
    return root


def test_streaming_core_trains_and_reports_on_held_out_takes_of_one_import(ramp, tmp_path, refused):
    metrics = train_default_main(["--data", str(ramp / "cut"), "--out", str(tmp_path / "ramp.pt"), "--max-epochs", "2",
                                  "--init", str(DEFAULT_CHECKPOINT), "--split", "take", "--test-takes", "4",
                                  "--no-progress"])
    labels = ("messing_nut_M4", "plastic_spheres", "screws", "steel_nut_M3", "steel_nut_M4")
    core = SensingCore.load(tmp_path / "ramp.pt")
    assert core.labels == labels and core.prior().probs.shape == (5,)
    assert metrics["init"]["fingerprint"]["sim_version"] is not None and core.fingerprint["sim_version"] is None
    trained = metrics["trained_on"]
    assert (trained["train_takes"], trained["validation_takes"], trained["test_takes"]) == ([1, 2, 3], [1, 2, 3], [4])
    data = open_dataset(ramp / "cut")
    held = {r.material for r in data.rows if r.group in trained["validation_recordings"]}
    assert held == set(labels) and len(trained["validation_recordings"]) == len(labels)  # a recording of each
    report = report_main(["--data", str(ramp / "cut"), "--checkpoint", str(tmp_path / "ramp.pt"), "--split", "take",
                          "--test-takes", "4", "--out", str(tmp_path / "report")])
    assert report["labels"] == list(labels) and 0 <= report["by_shakes"]["1"]["accuracy"] <= 1
    assert report["clips"] == 0 and report["mae_per_clip"] is None  # materials alone: no target to score
    assert list(report["by_movement"]) == [""]  # imported audio: movement unknown
    for data_dir in ("cut", "hop"):  # every take, the trained ones among them; the same audio imported again
        refused(report_main, ["--data", str(ramp / data_dir), "--checkpoint", str(tmp_path / "ramp.pt")],
                "clips to report on are clips the core was trained on")
    refused(report_main, ["--data", str(ramp / "hop")],  # the shipped core knows the ten materials only
            r"materials \['messing_nut_M4'.*not in the label list.*core's labels")
    refused(report_main, ["--data", str(ramp / "cut"), "--checkpoint", str(tmp_path / "ramp.pt"), "--split", "take",
                          "--test-takes", "9"],
            r"--test-takes: test takes \[9\] are not in the data, whose takes are \[1, 2, 3, 4\]")


def test_a_numeric_target_validates_on_a_recording_of_every_label_and_reports_in_its_unit(matchbox, tmp_path, capsys):
    root, _ = matchbox
    data = open_dataset(root)
    assert {r.capsule_id for r in data.rows} == {"matches"}  # one capsule id for the whole dataset, as imported
    count_of = {r.group: r.weight_g for r in data.rows}
    metrics = train_default_main(["--data", str(root), "--out", str(tmp_path / "plain.pt"), "--max-epochs", "1"])
    held = metrics["trained_on"]["validation_recordings"]
    assert sorted(count_of[g] for g in held) == [float(c) for c in COUNTS]  # one whole recording of every count
    metrics = train_default_main(["--data", str(root), "--out", str(tmp_path / "take.pt"), "--max-epochs", "1",
                                  "--split", "take", "--test-takes", "3"])
    held = metrics["trained_on"]["validation_recordings"]
    assert sorted(count_of[g] for g in held) == [float(c) for c in COUNTS] and metrics["test_clips"] == 8
    assert "calibration" not in metrics and metrics["target_errors"]["recordings"] == len(COUNTS)
    out = capsys.readouterr().out
    assert "matches (count) MAE" in out and "epoch 1:" not in out  # a progress bar, not lines
    report = report_main(["--data", str(root), "--checkpoint", str(tmp_path / "take.pt"), "--split", "take",
                          "--test-takes", "3", "--shakes", "1,2,3", "--out", str(tmp_path / "report")])
    assert report["target"] == {"name": "matches", "unit": "count"} and report["unit"] == "count"
    assert (report["clips"], report["recordings"]) == (8, 4)  # every clip of take 3, none dropped
    assert report["mae_after_k"].keys() == {"1", "2"}
    assert all(row["recordings"] == 4 for row in report["mae_after_k"].values())
    assert report["mae_after_k"]["2"]["mae"] == pytest.approx(report["mae_per_recording"])
    assert "accuracy" not in report["by_shakes"]["1"] and report["by_movement"] is None  # one label: no accuracy
    assert report["by_shakes"]["3"]["recordings"] == 0
    assert "3 shakes: 0 of the 4 recordings have 3 clips or more" in capsys.readouterr().out


@pytest.mark.parametrize("options, message", [
    (["--split", "take"], r"--split take: give the takes to hold out with --test-takes"),
    (["--test-takes", "3"], r"--test-takes is for --split take"),
    (["--split", "take", "--test-takes", "3,x"], r"--test-takes must be comma-separated integers >= 0, got '3,x'"),
])
def test_the_split_options_are_refused_naming_the_option(matchbox, tmp_path, refused, options, message):
    for main in (train_default_main, report_main):  # before any clip is read, any core trained or anything written
        refused(main, ["--data", str(matchbox[0]), "--out", str(tmp_path / main.__module__), *options], message)
    assert not list(tmp_path.iterdir())


def test_the_plain_labelling_validates_on_the_recordings_one_capsule_id_per_count_would():
    from classifiers.clips import Clip
    from classifiers.splits import core_split

    # 41 counts x 25 takes of 5 clips, as the matchbox the issue tried
    clips = [Clip(np.zeros((1, 2), np.float32), 0, float(count), f"box_{count}_{take}")
             for count in range(1, 42) for take in range(1, 26) for _ in range(5)]
    takes = [int(c.group.rsplit("_", 1)[1]) for c in clips]
    plain = ["matches"] * len(clips)  # the README's: one capsule id for the whole dataset
    per_count = [f"box-{int(c.weight_g)}" for c in clips]  # the trick that worked: one capsule id per count
    for test in (None, [21, 22, 23, 24, 25]):
        splits = [core_split([c.group for c in clips], capsules, clips, takes, np.random.default_rng(1), test)
                  for capsules in (plain, per_count)]
        assert all(np.array_equal(a, b) for a, b in zip(*splits, strict=True))
        held = {clips[i].group for i in splits[0][1]}
        assert len(held) == 41 and {clips[i].weight_g for i in splits[0][1]} == set(map(float, range(1, 42)))


def test_paper_material_net_starts_from_a_saved_one(ramp, tmp_path, refused):
    from classifiers import FeatureSettings, PaperMaterialNet, save_checkpoint
    from nico_shake_env.capsules import MATERIALS

    sim_net = save_checkpoint(tmp_path / "sim.pt", PaperMaterialNet(21, hidden=(32, 16)),
                              FeatureSettings(n_mfcc=21, level=False), MATERIALS, sim="1")
    res = paper_main(["--data", str(ramp / "cut"), "--out", str(tmp_path / "out"), "--init", str(sim_net), "--split",
                      "take", "--test-takes", "4", "--splits", "1", "--max-epochs", "1", "--quiet"])
    assert res["init"] == str(sim_net) and res["tasks"] == ["material"] and len(res["labels"]) == 5
    assert res["features"]["material"] == FeatureSettings(n_mfcc=21, level=False).to_dict()
    assert res["split_sizes"]["test"] == sum(r.handover == 4 for r in open_dataset(ramp / "cut").rows)
    refused(paper_main, ["--data", str(ramp / "cut"), "--out", str(tmp_path / "x"), "--init", str(DEFAULT_CHECKPOINT)],
            "holds no paper material net")


def test_pretraining_study_validates_on_training_recordings_and_resamples_whole_recordings():
    from classifiers.pretraining_study import validation_clips
    from nico_shake_env.stats import group_bootstrap

    groups = np.array(["a", "a", "a", "b", "c", "c"])
    held = validation_clips(groups, np.array([0, 1, 2, 3]), np.random.default_rng(0))
    assert len(held) == 1 and held[0] in (0, 1, 2)  # one clip of a; b has one clip; c is not trained on
    correct = np.array([[1.0, 0.0, 0.0, 0.0], [1.0, 1.0, 1.0, 1.0]])  # arms x test clips: a 1 clip, b 3 clips
    boot = group_bootstrap(correct, np.array(["a", "b", "b", "b"]), np.array(["x", "y", "y", "y"]),
                           np.random.default_rng(0), resamples=50)
    np.testing.assert_allclose(boot, [[0.25, 1.0]] * 50)  # one recording per material: always both, clip-weighted
