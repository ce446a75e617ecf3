"""The sensing core: front end vs librosa, networks, streaming = offline, checkpoints, training, paper command."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
import torch

from classifiers import (
    Belief,
    CheckpointMismatchError,
    FeatureSettings,
    PaperMaterialNet,
    PaperWeightNet,
    SensingCore,
    SharedTrunkNet,
    StreamingNet,
    load_checkpoint,
    mfcc,
)
from classifiers import sensing as sensing_mod
from classifiers.clips import Clip
from classifiers.data import LoadedData
from classifiers.paper import make_split
from classifiers.splits import split_by_handover
from classifiers.train_streaming import evaluate_streaming, train_streaming
from nico_shake_env.capsules import MATERIALS
from nico_shake_env.commands import DEFAULT_ANGLES_DEG, DEFAULT_FREQUENCIES_HZ, ShakeCommand
from nico_shake_env.dataset import GRAMS
from nico_shake_env.stats import expected_calibration_error
from nico_shake_env.version import SIM_VERSION

torch.set_num_threads(1)

CAPSULES_SMALL = ["coins-1", "coins-3", "rice-1", "rice-3", "sand-1", "sand-3"]


@pytest.fixture(scope="module")
def sim_clips():
    from simclips import make_sim_clips

    return make_sim_clips(CAPSULES_SMALL, handovers=2, shakes=6, seed=3)  # ego noise and background on


def _noise_clip(n=30_000, seed=0):
    rng = np.random.default_rng(seed)
    return (0.05 * rng.standard_normal((n, 2)) * np.linspace(0.1, 1, n)[:, None]).astype(np.float32)


# ---- front end -------------------------------------------------------------------------------------------

@pytest.mark.parametrize("n_mfcc", [21, 27])
def test_mfcc_matches_librosa(n_mfcc):
    import librosa

    audio = _noise_clip()
    s = FeatureSettings(n_mfcc=n_mfcc, level=False)
    ours = mfcc(audio, s)
    y = audio.mean(1).astype(np.float64)
    y = y / np.abs(y).max()
    ref = librosa.feature.mfcc(y=y, sr=48_000, n_mfcc=n_mfcc, n_fft=1440, hop_length=720, win_length=1440,
                               window="hann", center=True, pad_mode="constant", n_mels=40, fmin=0.0,
                               fmax=None).T
    assert ours.shape == ref.shape == (42, n_mfcc)
    np.testing.assert_allclose(ours, ref, atol=2e-3, rtol=1e-5)


@pytest.mark.parametrize(("sample_rate", "n_fft", "n_mels", "fmin", "fmax"),
                         [(48_000, 1440, 40, 0.0, None), (44_100, 1323, 64, 50.0, 16_000.0),
                          (16_000, 480, 40, 0.0, None)])
def test_mel_filters_match_librosa(sample_rate, n_fft, n_mels, fmin, fmax):
    import librosa

    from classifiers.features import mel_filters

    ref = librosa.filters.mel(sr=sample_rate, n_fft=n_fft, n_mels=n_mels, fmin=fmin, fmax=fmax, dtype=np.float64)
    np.testing.assert_allclose(mel_filters(sample_rate, n_fft, n_mels, fmin, fmax), ref, rtol=1e-9, atol=1e-12)


def test_feature_options():
    audio = _noise_clip()
    both = mfcc(audio, FeatureSettings(channels="both", level=True))
    assert both.shape == (42, 2 * 27 + 1)
    quiet = mfcc(audio * 0.1, FeatureSettings())
    loud = mfcc(audio, FeatureSettings())
    np.testing.assert_allclose(quiet[:, :-1], loud[:, :-1], atol=1e-3)  # normalised: same MFCC
    assert loud[0, -1] - quiet[0, -1] == pytest.approx(2.0, abs=1e-4)  # level channel: +20 dB = +2 bels
    with pytest.raises(ValueError, match="NaN"):
        mfcc(np.full((1000, 2), np.nan, np.float32), FeatureSettings())
    with pytest.raises(ValueError, match="channels"):
        FeatureSettings(channels="left")


def test_feature_settings_round_trip():
    s = FeatureSettings(n_mfcc=21, channels="both")
    assert FeatureSettings.from_dict(s.to_dict()) == s
    assert s != FeatureSettings()
    assert set(s.differences(FeatureSettings())) == {"n_mfcc", "channels"}


# ---- networks --------------------------------------------------------------------------------------------

def test_networks_variable_length_ignores_padding():
    torch.manual_seed(0)
    x = torch.randn(2, 30, 21)
    for net in (PaperMaterialNet(21, hidden=(32, 16)), PaperWeightNet(21, hidden=(32, 16)),
                SharedTrunkNet(21, hidden=(32, 16))):
        net.eval()
        with torch.no_grad():
            full = net(x, torch.tensor([30, 20]))
            short = net(x[1:, :20], torch.tensor([20]))
        first = full[0] if isinstance(full, tuple) else full
        again = short[0] if isinstance(short, tuple) else short
        torch.testing.assert_close(first[1], again[0], atol=1e-5, rtol=1e-5)


def test_ece():
    probs = np.array([[0.9, 0.1], [0.9, 0.1], [0.6, 0.4], [0.6, 0.4]])
    assert expected_calibration_error(probs, np.array([0, 0, 0, 1])) == pytest.approx(0.1 / 2 + 0.1 / 2)


# ---- streaming core --------------------------------------------------------------------------------------

def _untrained_core(seed=0):
    torch.manual_seed(seed)
    s = FeatureSettings()
    return SensingCore(StreamingNet(s.n_features), s)


def test_streaming_equals_offline():
    core = _untrained_core()
    clips = [_noise_clip(n, seed=i) for i, n in enumerate([30_000, 48_000, 24_000, 30_000])]
    prior = core.reset()
    assert prior.probs.sum() == pytest.approx(1.0) and prior.shakes == 0
    for k, clip in enumerate(clips, start=1):
        streamed = core.update(clip)
        offline = core.predict_offline(clips[:k])
        assert streamed.shakes == offline.shakes == k
        assert streamed.probs.dtype == np.float32 and streamed.probs.shape == (len(MATERIALS),)
        assert streamed.probs.sum() == pytest.approx(1.0, abs=1e-6)
        np.testing.assert_allclose(streamed.probs, offline.probs, atol=1e-5)
        assert streamed.weight_g == pytest.approx(offline.weight_g, abs=1e-4)
        assert streamed.weight_std_g == pytest.approx(offline.weight_std_g, abs=1e-4)
    core.reset()
    np.testing.assert_allclose(core.update(clips[0]).probs, core.predict_offline(clips[:1]).probs, atol=1e-5)


def test_the_cores_beliefs_are_the_networks_heads_after_every_shake_even_for_weights_loaded_in_place():
    import copy

    original = _untrained_core(seed=0)
    core = copy.deepcopy(original)  # as every env of a vector env gets its own
    trained = StreamingNet(core.features.n_features)  # other weights, as a training run or a checkpoint gives
    trained.scale.fit(torch.tensor([3.0, 9.0, 30.0]))
    core.model.load_state_dict(trained.state_dict())
    clips = [_noise_clip(n, seed=i) for i, n in enumerate([30_000, 48_000, 24_000])]
    feats = [torch.from_numpy(core.frames(c)) for c in clips]
    x = torch.nn.utils.rnn.pad_sequence(feats, batch_first=True)[None]  # one sequence of 3 shakes
    with torch.inference_mode():
        logits, mean_z, log_std_z = trained(x, torch.tensor([[len(f) for f in feats]]), torch.tensor([3]))
    core.reset()
    for k, clip in enumerate(clips):
        belief = core.update(clip)
        np.testing.assert_allclose(belief.probs, torch.softmax(logits[0, k], -1).numpy(), atol=1e-5)
        assert belief.weight_g == pytest.approx(max(float(trained.scale.to_grams(mean_z[0, k])), 0.0), abs=1e-4)
        assert belief.weight_std_g == pytest.approx(float(trained.scale.std_g * log_std_z[0, k].exp()), rel=1e-5)
    original.reset()
    assert not np.allclose(original.update(clips[0]).probs, torch.softmax(logits[0, 0], -1).numpy(), atol=1e-3)


def test_core_takes_any_label_set_and_says_which():
    s = FeatureSettings()
    labels = ("brass", "screws", "spheres")
    core = SensingCore(StreamingNet(s.n_features, n_classes=3), s, labels)
    assert core.labels == labels and core.update(_noise_clip()).probs.shape == (3,)
    with pytest.raises(ValueError, match="3 material outputs"):
        SensingCore(StreamingNet(s.n_features, n_classes=3), s, MATERIALS)


def test_new_heads_keep_the_trunk():
    from classifiers.networks import PaperNet, with_new_heads

    torch.manual_seed(0)
    sim = StreamingNet(28)
    real = with_new_heads(sim, 5)
    assert real.config["n_classes"] == 5 and real.heads.material.out_features == 5
    new = real.state_dict()
    kept = {k for k, v in sim.state_dict().items() if v.shape == new[k].shape and torch.equal(v, new[k])}
    assert kept == {k for k in new if not k.startswith("heads.")}  # encoder, projection, integrator, buffers
    paper = with_new_heads(PaperMaterialNet(21, hidden=(16, 8)), 3)
    assert paper.head.out_features == 3 and not paper.is_regressor
    with pytest.raises(ValueError, match="no material head"):
        with_new_heads(PaperWeightNet(21, hidden=(16, 8)), 3)
    with pytest.raises(ValueError, match="2 or more labels"):  # one material is not a regressor in disguise
        PaperNet(21, (16, 8), 1, task="material")


def test_sample_rate_and_shape_checks():
    core = _untrained_core()
    belief = core.update(_noise_clip(27_563), sample_rate=44_100)  # resampled to 48 kHz
    assert isinstance(belief, Belief) and math.isfinite(belief.weight_g)
    with pytest.raises(ValueError, match="stereo"):
        core.update(np.zeros((1000, 3), np.float32))
    with pytest.raises(ValueError):
        core.update(np.zeros((0, 2), np.float32))


# ---- checkpoints -----------------------------------------------------------------------------------------

def test_checkpoint_round_trip_and_mismatches(tmp_path):
    core = _untrained_core(1)
    core.fingerprint = {"data_sha256": "abc", "sim_version": "1"}
    path = core.save(tmp_path / "core.pt")
    raw = torch.load(path, weights_only=True)
    assert raw["labels"] == list(MATERIALS) and raw["fingerprint"]["data_sha256"] == "abc"
    assert SensingCore.load(path).fingerprint["sim_version"] == "1"  # saving again keeps what it was trained on
    loaded = SensingCore.load(path)
    clips = [_noise_clip(seed=5), _noise_clip(seed=6)]
    a, b = core.predict_offline(clips), loaded.predict_offline(clips)
    np.testing.assert_allclose(a.probs, b.probs, atol=1e-7)
    assert a.weight_g == pytest.approx(b.weight_g)
    with pytest.raises(CheckpointMismatchError, match="n_mfcc") as err:
        SensingCore.load(path, features=FeatureSettings(n_mfcc=21))
    assert err.value.field == "features.n_mfcc"
    with pytest.raises(CheckpointMismatchError, match="labels"):
        load_checkpoint(path, labels=tuple(reversed(MATERIALS)))
    with pytest.raises(CheckpointMismatchError, match="sim_version"):
        load_checkpoint(path, sim="not-this-one")


def test_load_default_missing_names_the_command(tmp_path, monkeypatch):
    monkeypatch.setattr(sensing_mod, "DEFAULT_CHECKPOINT", tmp_path / "nope.pt")
    with pytest.raises(FileNotFoundError, match="classifiers.train_default"):
        SensingCore.load_default()


def test_shipped_checkpoint_matches_current_code():
    if not sensing_mod.DEFAULT_CHECKPOINT.is_file():
        pytest.skip(f"no shipped checkpoint yet ({sensing_mod.TRAIN_DEFAULT_COMMAND} makes it)")
    core = SensingCore.load_default()
    assert core.fingerprint["sim_version"] == SIM_VERSION
    assert core.features == FeatureSettings(sample_rate=core.features.sample_rate)


# ---- training --------------------------------------------------------------------------------------------

def test_short_training_learns(sim_clips):
    train = [c for c in sim_clips if c.group.endswith("/h0")]
    val = [c for c in sim_clips if c.group.endswith("/h1")]
    result = train_streaming(train, val, max_shakes=6, max_epochs=8, steps_per_epoch=8, patience=3, seed=0)
    hist = result.history
    assert hist[-1]["train_loss"] < hist[0]["train_loss"]
    assert min(h["val_loss"] for h in hist) < hist[0]["val_loss"]
    report = evaluate_streaming(result.model, val, result.features, ks=(1, 2, 4))
    assert report["4"]["accuracy"] > 0.5  # chance: 1/3 (three materials)
    for k in ("1", "2", "4"):
        assert 0.0 <= report[k]["ece"] <= 1.0


def test_paper_command_on_tiny_dataset(sim_clips, tmp_path):
    from classifiers.paper import main, split_sizes
    from nico_shake_env.dataset import DatasetWriter

    root = tmp_path / "ds"
    writer = DatasetWriter(root, {"backend": "sim", "backend_settings": {"sim_version": SIM_VERSION},
                                  "sample_rate": 48_000, "materials": list(MATERIALS)}, audio_format="wav")
    for i, c in enumerate(sim_clips):
        capsule, handover = c.group.split("/h")
        writer.add(c.audio, 48_000, clip_id=f"c{i:03d}", capsule_id=capsule, material=MATERIALS[c.material],
                   weight_g=c.weight_g, handover=int(handover), shake_index=i % 6, angle_deg=0.0,
                   frequency_hz=1.0, backend="sim", group=c.group)
    assert split_sizes(1080) == (1000, 80) and split_sizes(72) == (67, 5)
    assert split_sizes(8989) == (8323, 666)  # the test side scales: not the paper's 80 of a larger set
    out = tmp_path / "out"
    main(["--data", str(root), "--out", str(out), "--splits", "2", "--max-epochs", "4", "--quiet", "--save-material"])
    res = json.loads((out / "results.json").read_text())
    saved = load_checkpoint(out / "material_net.pt")
    assert saved["kind"] == "paper" and saved["config"]["task"] == "material" and saved["labels"] == MATERIALS
    assert (res["clips"], res["splits"], res["split"], res["labels"]) == (72, 2, "random", list(MATERIALS))
    assert res["split_sizes"] == {"train": 62, "val": 5, "test": 5}
    material, weight = res["material"], res["weight"]
    assert len(material["accuracy_per_split"]) == len(weight["mae_g_per_split"]) == 2
    assert material["accuracy"] == pytest.approx(np.mean(material["accuracy_per_split"]))
    assert material["accuracy"] > 0.6  # chance: 1/3 (three materials); 0.9 to 1.0 over seeds 0-9
    assert None not in material["accuracy_ci95"] and weight["mae_g"] > 0 and weight["baseline_mae_g"] > 0
    counts, shares = np.array(material["confusion_counts"]), np.array(material["confusion"])
    assert counts.shape == shares.shape == (len(MATERIALS), len(MATERIALS)) and counts.sum() == 2 * 5
    tested = counts.sum(1) > 0
    np.testing.assert_allclose(shares.sum(1), tested.astype(float))
    np.testing.assert_allclose(shares[tested], counts[tested] / counts[tested].sum(1, keepdims=True))
    assert [material["per_class_accuracy"][m] is not None for m in MATERIALS] == tested.tolist()
    for m in MATERIALS:  # an interval over the 2 splits wherever both tested the class
        lo, hi = material["per_class_accuracy_ci95"][m]
        assert lo is None or lo <= material["per_class_accuracy"][m] <= hi
    present = [MATERIALS[k] for k in sorted({c.material for c in sim_clips})]
    table1 = list(csv.reader((out / "table1_confusion.csv").read_text().splitlines()))
    assert table1[0] == ["true \\ predicted", *present] and [r[0] for r in table1[1:]] == present
    table2 = list(csv.reader((out / "table2_weight.csv").read_text().splitlines()))
    assert [r[0] for r in table2[1:]] == [*present, "all", "all, per recording", "guess the mean"]
    assert table2[0] == ["material", "weight_g", "mae_g"] and res["tasks"] == ["material", "weight"]
    assert weight["unit"] == "g" and weight["mae_g"] == weight["mae"] and weight["group_mae"] > 0
    for name in ("table1_confusion.md", "table2_weight.md", "confusion.png"):
        assert (out / name).is_file(), name


def test_tpe_trials_share_one_study_across_workers_and_resume(sim_clips, tmp_path):
    from classifiers.tpe import run_tpe

    idx = np.arange(len(sim_clips))
    train, val = idx[idx % 6 != 0], idx[idx % 6 == 0]
    settings = dict(n_classes=len(MATERIALS), sample_rate=48_000, task="material", level=False, channels="mix",
                    max_epochs=1, seed=0)

    def search(out, n, workers):
        out.mkdir(exist_ok=True)
        return run_tpe(sim_clips, train, val, n_trials=n, out=out, study_name="s", workers=workers, **settings)

    two = search(tmp_path / "two", 3, workers=2)
    assert two["workers"] == 2 and 3 <= two["trials"] <= 4 and sum(two["trials_per_worker"]) == two["trials"]
    assert two["best_value"] == min(two["values"]) and json.loads((tmp_path / "two" / "tpe.json").read_text()) == two
    again = search(tmp_path / "two", 3, workers=2)  # resumed from the journal: nothing left to run
    assert again["trials_per_worker"] == [0, 0] and again["values"] == two["values"]
    with pytest.raises(ValueError, match="at least 1 trial"):
        search(tmp_path / "none", 0, workers=1)
    # one worker is the sequential search: the same seed gives the same trials
    assert search(tmp_path / "a", 2, workers=1)["values"] == search(tmp_path / "b", 2, workers=1)["values"]


def test_split_by_handover_holds_out_one_handover_of_each_capsule_that_has_two():
    groups = ["a/h0"] * 3 + ["a/h1"] * 3 + ["b/h0"] * 2 + ["c/h0", "c/h1", "c/h2"]
    capsules = [g.split("/")[0] for g in groups]
    for seed in range(5):
        kept, held = split_by_handover(groups, capsules, np.random.default_rng(seed))
        assert sorted([*kept, *held]) == list(range(len(groups)))
        held_groups = {groups[i] for i in held}
        assert sorted(g.split("/")[0] for g in held_groups) == ["a", "c"]  # b has a single hand-over
        assert not held_groups & {groups[i] for i in kept}


def test_leave_one_recording_out_keeps_every_recording_whole():

    groups = [f"rec{g}" for g in range(5) for _ in range(3)]
    clips = [Clip(np.zeros((10, 2), np.float32), i % 2, float("nan"), g) for i, g in enumerate(groups)]
    data = LoadedData(clips, ("a", "b"), ["x"] * len(clips), "", {}, 48000, [0] * len(clips), GRAMS)
    rng = np.random.default_rng(0)
    tested = []
    for fold in range(5):
        tr, va, te = make_split(data, "recording", rng, fold=fold)
        sides = [{groups[i] for i in part} for part in (tr, va, te)]
        assert len(sides[2]) == 1 and len(sides[1]) == 1 and not (sides[0] & (sides[1] | sides[2]))
        assert len(tr) + len(va) + len(te) == len(clips)
        tested += sides[2]
    assert sorted(tested) == [f"rec{g}" for g in range(5)]  # each recording tested exactly once


def test_handover_split_holds_out_whole_handovers_and_trains_on_every_tested_capsule():

    capsules = [f"cap{c}" for c in range(30) for _ in range(2) for _ in range(18)]  # the paper: 30 x 2 x 18
    groups = [f"cap{c}/h{h}" for c in range(30) for h in range(2) for _ in range(18)]
    clips = [Clip(np.zeros((10, 2), np.float32), 0, 1.0, g) for g in groups]
    data = LoadedData(clips, ("a",), capsules, "", {}, 48000, [0] * len(clips), GRAMS)
    rng = np.random.default_rng(0)
    for _ in range(15):
        tr, va, te = make_split(data, "handover", rng)
        sides = [{groups[i] for i in part} for part in (tr, va, te)]
        assert not (sides[0] & sides[1]) and not (sides[0] & sides[2]) and not (sides[1] & sides[2])
        assert (len(tr), len(va), len(te)) == (900, 90, 90)
        trained = {capsules[i] for i in tr}
        assert {capsules[i] for i in (*va, *te)} <= trained  # no capsule is judged unheard


@pytest.fixture(scope="module")
def grid_data(tmp_path_factory):
    """A grid dataset: coins-2 and sand-2, one hand-over of 18 shakes each (2 of each of the 9 movements)."""
    from nico_shake_env.record import record

    return record(tmp_path_factory.mktemp("grid"), protocol="grid", capsules=["coins-2", "sand-2"], shakes=18,
                  handovers=1, seed=4, progress=False)


def test_report_tables_accuracy_per_movement_and_refuses_the_cores_own_training_set(grid_data, tmp_path, capsys,
                                                                                  refused):
    import hashlib

    from classifiers.report import main as report_main

    core = _untrained_core()
    material = core.model.heads.material
    with torch.no_grad():  # a core that always answers coins: right on exactly the coins-2 runs, half of them
        material.weight.zero_()
        material.bias.copy_(torch.tensor([10.0] + [0.0] * (len(MATERIALS) - 1)))
    core.save(tmp_path / "coins.pt")
    report = report_main(["--data", str(grid_data), "--checkpoint", str(tmp_path / "coins.pt"), "--shakes", "1,2",
                          "--out", str(tmp_path / "out")])
    assert json.loads((tmp_path / "out" / "report.json").read_text()) == report
    assert report["by_shakes"]["1"]["n"] == report["by_shakes"]["2"]["n"] == 16
    movements = sorted(ShakeCommand(a, f).movement for a in DEFAULT_ANGLES_DEG for f in DEFAULT_FREQUENCIES_HZ)
    assert list(report["by_movement"]) == movements and "45deg-1.5Hz" in movements
    assert all(row == {"1": 0.5, "2": 0.5} for row in report["by_movement"].values())  # 2 clips per movement
    assert "| 45deg-1.5Hz | 0.500 | 0.500 |" in capsys.readouterr().out
    assert report["accumulation"] == {"max_drop": 0.0, "where": None, "ends_below_start": [], "holds": True}
    core.fingerprint = {"data_sha256": hashlib.sha256((grid_data / "manifest.csv").read_bytes()).hexdigest()}
    core.save(tmp_path / "core.pt")
    refused(report_main, ["--data", str(grid_data), "--checkpoint", str(tmp_path / "core.pt")],
            r"(\d+) of the \1 clips to report on are clips the core was trained on")


def test_accumulation_finds_the_largest_fall_and_a_movement_that_ends_below_its_start():
    from classifiers.report import accumulation

    table = {"0deg-1Hz": {"1": 0.8, "2": 0.9, "4": 0.87, "8": 0.88}, "90deg-1Hz": {"1": 0.9, "2": 0.89, "8": 0.89}}
    found = accumulation(table)
    assert found["max_drop"] == pytest.approx(0.03) and found["where"] == "0deg-1Hz 2->4"
    assert found["ends_below_start"] == ["90deg-1Hz"] and not found["holds"]
    assert accumulation({"0deg-1Hz": {"1": 0.8, "2": 0.79, "8": 0.9}})["holds"]


def test_by_movement_plays_runs_of_one_movement_of_one_hand_over(grid_data):
    from classifiers.data import load_clips
    from classifiers.train_streaming import group_index, movement_runs

    clips = load_clips(grid_data).clips
    runs = movement_runs(group_index(clips), 8, 3, np.random.default_rng(0))
    assert len(runs) == 2 * 9 * 3 and all(len(q) == 2 for q in runs)  # 2 clips of each movement per hand-over
    assert all(len({(clips[i].group, clips[i].movement) for i in q}) == 1 for q in runs)
    assert {(clips[q[0]].group, clips[q[0]].movement) for q in runs} == {(c.group, c.movement) for c in clips}


# ---- training sequences: runs of one movement and mixed ----------------------------------------------------

def _grid_clips(groups=2, per_movement=8, n=4800):
    """Quiet noise clips of ``groups`` hand-overs, ``per_movement`` of each of the 9 grid movements (3 materials)."""
    movements = [ShakeCommand(a, f).movement for a in DEFAULT_ANGLES_DEG for f in DEFAULT_FREQUENCIES_HZ]
    return [Clip(_noise_clip(n, seed=len(movements) * per_movement * g + i), g % 3, 10.0 + g, f"cap{g}/h0", m)
            for g in range(groups) for i, m in enumerate(movements * per_movement)]


def _kinds(clips, seqs):
    """(runs of one movement, sequences that mix movements); every sequence must stay in one group."""
    assert all(len({clips[i].group for i in q}) == 1 for q in seqs)
    pure = [q for q in seqs if len({clips[i].movement for i in q}) == 1]
    return pure, [q for q in seqs if len({clips[i].movement for i in q}) > 1]


def test_sampler_draws_long_runs_of_one_movement_and_mixed_sequences_deterministically():
    from classifiers.train_streaming import RUN_SHARE, draw_sequences, group_index

    clips = _grid_clips()
    index = group_index(clips)
    seqs = draw_sequences(index, 400, 8, np.random.default_rng(0))
    pure, mixed = _kinds(clips, seqs)
    assert len(pure) + len(mixed) == 400 and all(len(q) == 8 for q in seqs)
    assert abs(len(pure) / 400 - RUN_SHARE) < 0.1 and 0 < RUN_SHARE < 1
    again = draw_sequences(index, 400, 8, np.random.default_rng(0))
    assert all(np.array_equal(a, b) for a, b in zip(seqs, again, strict=True))
    assert not _kinds(clips, draw_sequences(index, 100, 8, np.random.default_rng(1), run_share=0.0))[0]
    assert not _kinds(clips, draw_sequences(index, 100, 8, np.random.default_rng(1), run_share=1.0))[1]
    with pytest.raises(ValueError, match="run_share"):
        draw_sequences(index, 1, 8, np.random.default_rng(1), run_share=1.5)


def test_training_hears_both_kinds_of_sequence(monkeypatch):
    from classifiers import train_streaming as ts

    drawn, draw = [], ts.draw_sequences

    def spy(*args, **kwargs):
        drawn.append(seqs := draw(*args, **kwargs))
        return seqs

    monkeypatch.setattr(ts, "draw_sequences", spy)
    clips = _grid_clips(groups=3)
    result = ts.train_streaming(clips[::2], clips[1::2], max_epochs=2, steps_per_epoch=3, patience=5, seed=0,
                                arch={"encoder_hidden": 16, "embedding": 8, "integrator_hidden": 8})
    assert len(result.history) == 2
    training = [q for batch in drawn[1:] for q in batch]  # drawn[0]: the validation sequences
    pure, mixed = _kinds(clips[::2], training)
    assert max(len(q) for q in pure) == 4 and mixed  # runs as long as the group's clips of one movement allow
