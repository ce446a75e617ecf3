"""The canonical datasets: what the index says they hold, replayed without audio, refused by version, and made
again by one command."""

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

from nico_shake_env.dataset import DatasetError, open_dataset
from nico_shake_env.dataset.format import sha256_of
from nico_shake_env.jobs import data
from nico_shake_env.package_data import CANONICAL_INDEX, canonical_path, canonical_root

LIMIT_MB = 40  # all canonical data of all tasks together


def _index() -> dict:
    return json.loads((canonical_root() / CANONICAL_INDEX).read_text())


def test_the_index_names_every_file_of_every_canonical_dataset_with_its_sha256():
    entries = _index()["datasets"]
    assert {(e["task"], e["split"]) for e in entries} >= {("NicoShake-v1", s) for s in data.SPLITS}
    for e in entries:
        folder = canonical_root() / e["path"]
        on_disk = {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}
        assert on_disk == set(e["files"]), e["path"]  # nothing more, nothing less
        for name, sha in e["files"].items():
            assert sha256_of(folder / name) == sha, f"{e['path']}/{name}"
        ds = open_dataset(folder)
        assert not ds.has_audio and len(ds) == e["clips"] and ds.manifest_sha256 == e["manifest_sha256"]
        assert ds.sim_version == e["sim_version"] and e["recorded_on"] and e["core"]["weights_sha256"]
        assert [p["seed"] for p in e["parts"]] == e["seeds"]
        # the embeddings shipped are those of the task's own core, which the index names
        assert any(f.startswith(f"embeddings/{e['core']['weights_sha256'][:16]}-") for f in e["files"]), e["path"]
        assert sorted({r.handover for r in ds.rows}) == list(range(e["handovers"]))
    size = sum(p.stat().st_size for p in canonical_root().rglob("*") if p.is_file())
    assert size < LIMIT_MB * 2**20, f"canonical data {size / 2**20:.1f} MB"


def test_the_canonical_data_are_of_the_shipped_simulator_and_each_tasks_core():
    """A new simulator or core version comes with new canonical data: this fails until they are made again."""
    import gymnasium as gym

    from nico_shake_env import SIM_VERSION
    from nico_shake_env.envs.embeddings import weights_key

    for e in _index()["datasets"]:
        env = gym.make(f"nico_shake_env:{e['task']}", backend="replay", dataset=str(canonical_root() / e["path"]))
        weights = weights_key(env.unwrapped.sensing)  # the core the task's env hears with by default
        env.close()
        assert (e["sim_version"], e["core"]["weights_sha256"]) == (SIM_VERSION, weights), e["path"]


def test_the_benchmark_holds_8_hand_overs_of_every_capsule_over_2_recording_seeds():
    (bench,) = [e for e in _index()["datasets"] if (e["task"], e["split"]) == ("NicoShake-v1", "benchmark")]
    assert len(bench["seeds"]) == 2 and bench["handovers"] == 8
    rows = open_dataset(canonical_path("NicoShake-v1", "benchmark")).rows
    per_capsule = {}
    for r in rows:
        per_capsule.setdefault(r.capsule_id, set()).add(r.handover)
    assert len(per_capsule) == 30 and all(h == set(range(8)) for h in per_capsule.values())


def test_replay_plays_the_canonical_data_without_audio_and_writes_nothing_there():
    folder = canonical_path("NicoShake-v1", "agent-train")
    before = {p: p.stat().st_mtime_ns for p in folder.rglob("*")}
    env = gym.make("nico_shake_env:NicoShake-v1", backend="replay")  # no dataset: the canonical agent-train data
    assert env.unwrapped.backend.dataset.root == folder
    obs, info = env.reset(seed=3)
    terminated = False
    while not terminated:
        obs, reward, terminated, truncated, info = env.step(1 if info.get("shakes", 0) < 2 else 0)
    env.close()
    assert info["shakes"] == 2 and np.isfinite(reward)
    assert {p: p.stat().st_mtime_ns for p in folder.rglob("*")} == before


def test_asking_a_canonical_dataset_for_audio_names_its_record_command():
    ds = open_dataset(canonical_path("NicoShake-v1", "benchmark"))
    with pytest.raises(DatasetError, match=r"python -m nico_shake_env\.jobs\.data --splits benchmark"):
        ds.audio(0)


def test_canonical_data_of_another_simulator_are_refused_by_version(tmp_path):
    copy = tmp_path / "old"
    shutil.copytree(canonical_path("NicoShake-v1", "validation"), copy)
    info = json.loads((copy / "dataset.json").read_text())
    info["backend_settings"]["sim_version"] = "6"
    (copy / "dataset.json").write_text(json.dumps(info))
    with pytest.raises(ValueError, match="simulator"):
        gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=str(copy))


def test_one_command_records_the_splits_parts_and_writes_them_as_the_canonical_data_are(tmp_path, monkeypatch):
    # the benchmark's shape (two recordings, hand-overs numbered on), at one shake of every movement of 2 capsules
    monkeypatch.setattr(data, "GRID_SHAKES", 9)
    trial = data.Split("benchmark", (data.Part(41, 1), data.Part(42, 2)), "a trial")
    monkeypatch.setattr(data, "TASKS", {data.TASK: data.Task(data.TASK, {"benchmark": trial})})
    out, parts = tmp_path / "canonical", tmp_path / "parts"
    (made,) = data.main(["--out", str(out), "--parts", str(parts), "--capsules", "rice-1,coins-2", "--workers", "1"])
    assert made == out / "NicoShake-v1" / "benchmark"
    ds, first, second = open_dataset(made), open_dataset(parts / "benchmark-s41"), open_dataset(parts / "benchmark-s42")
    assert first.has_audio and not ds.has_audio and len(ds) == len(first) + len(second) == 2 * 9 * 3
    assert sorted({r.handover for r in ds.rows}) == [0, 1, 2]  # the second part's hand-overs follow the first's
    assert {r.sha256 for r in ds.rows} == {r.sha256 for r in first.rows} | {r.sha256 for r in second.rows}
    assert ds.info["seed"] == [41, 42] and ds.info["handovers"] == 3
    index = json.loads((out / CANONICAL_INDEX).read_text())["datasets"]
    assert [(e["split"], e["seeds"], e["clips"]) for e in index] == [("benchmark", [41, 42], 54)]
    env = gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=str(made), shake_budget=1)
    env.reset(seed=0, options={"capsule": "coins-2", "handover": 2})
    *_, info = env.step(1)
    env.close()
    assert info["handover"] == 2
    with pytest.raises(ValueError, match="exists and is not an empty folder"):  # nothing is written over
        data.build(trial, [parts / "benchmark-s41", parts / "benchmark-s42"], made)


def test_each_tasks_canonical_data_are_filled_with_the_core_its_env_hears_with():
    from classifiers.sensing import NOISY_ROOM_CHECKPOINT

    assert data.data_sensing("NicoShakeNoisyRoom-v0") == str(NOISY_ROOM_CHECKPOINT)
    assert data.data_sensing("NicoShake-v1") is None and data.data_sensing("NicoShakeHurried-v0") is None
    made = {e["core"]["id"] for e in _index()["datasets"] if e["task"] == "NicoShakeNoisyRoom-v0"}
    env = gym.make("nico_shake_env:NicoShakeNoisyRoom-v0", backend="replay")
    assert made == {env.unwrapped.sensing.fingerprint["id"]}
    env.close()
