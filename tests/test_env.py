"""NicoShake-v1, -v0 and NicoShakeHurried-v0 as Gymnasium and Stable-Baselines3 expect them, on every backend that runs
here."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import nico_shake_env  # noqa: F401  (registers the NicoShake ids)
from nico_shake_env import ShakeCommand
from nico_shake_env.backends import make_backend
from nico_shake_env.envs import NicoShakeEnvV1
from nico_shake_env.envs.conditions import condition_obs
from nico_shake_env.record import record
from nico_shake_env.wrappers import ContinuousShake
from policies.rollout import robot_view

CAPS = ("rice-1", "coins-2", "sand-3")
# Warnings the checkers may raise that do not point at a fault of the env (the allow-list).
ALLOWED: tuple[str, ...] = ()


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("grid")
    record(out, protocol="grid", capsules=list(CAPS), shakes=9, handovers=1, seed=5, progress=False)
    return out


def _make(backend, dataset=None, env_id="NicoShake-v1", **kw):
    if backend == "replay":
        kw["dataset"] = dataset
    return gym.make(f"nico_shake_env:{env_id}", backend=backend, capsules=CAPS, **kw)


def _strict(fn, *args, allowed=ALLOWED, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fn(*args, **kwargs)
    bad = [w for w in caught if not any(a in str(w.message) for a in allowed)]
    assert not bad, [str(w.message) for w in bad]


@pytest.mark.parametrize(("backend", "env_id"), [("sim", "NicoShake-v1"), ("replay", "NicoShake-v1"),
                                                 ("replay", "NicoShake-v0"), ("sim", "NicoShakeHurried-v0"),
                                                 ("replay", "NicoShakeHurried-v0"), ("sim", "NicoShakeNoisyRoom-v0"),
                                                 ("replay", "NicoShakeNoisyRoom-v0")])
def test_env_checkers_pass(backend, env_id, dataset):
    env = _make(backend, dataset, env_id)
    _strict(gym_check_env, env.unwrapped, skip_render_check=True)
    _strict(sb3_check_env, env.unwrapped, warn=True)
    env.close()


def test_checkers_pass_on_the_box_wrapper(dataset):
    env = ContinuousShake(NicoShakeEnvV1(backend="replay", dataset=dataset, capsules=CAPS))
    wrapped = ("We recommend using the raw environment",)  # the wrapper is what is checked here
    _strict(gym_check_env, env, skip_render_check=True, allowed=wrapped)
    _strict(sb3_check_env, env, warn=True, allowed=wrapped)
    assert env.action([1.0, 0, 0, 0]) == 0
    assert env.unwrapped.decode_action(env.action([-1, -1, -1, -1])) == ShakeCommand(0, 0.75, 1)
    with pytest.raises(ValueError, match="outside the action space"):
        env.action([2.0, 0, 0, 0])


def test_spaces_and_decoding(dataset):
    env = _make("replay", dataset, "NicoShake-v0").unwrapped
    assert env.action_space == gym.spaces.Discrete(19)
    assert env.observation_space.shape == (16,) and env.observation_space.dtype == np.float32
    assert env.decode_action(0) is None
    assert env.decode_action(1) == ShakeCommand(0, 0.75, 1)
    assert env.decode_action(18) == ShakeCommand(90, 1.5, 2)


def _rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs, reward, terminated, truncated, info))
        if terminated:
            break
    return out


def _same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    return a == b or (a != a and b != b)


@pytest.mark.parametrize("backend", ["sim", "replay"])
def test_same_seed_same_actions_same_everything(backend, dataset):
    actions = [3, 12, 5, 0]
    a = _rollout(_make(backend, dataset), 11, actions)
    b = _rollout(_make(backend, dataset), 11, actions)
    assert _same(a, b)
    c = _rollout(_make(backend, dataset), 12, actions)
    assert not _same(a, c)


def test_episode_rewards_and_info(dataset):
    env = _make("replay", dataset, cost_per_second=0.1, shake_budget=3)
    obs, info = env.reset(seed=0, options={"capsule": "coins-2"})
    assert info["capsule"] == "coins-2" and info["material"] == "coins" and info["shakes"] == 0
    assert np.allclose(obs[:10], 0.1) and obs[12] == 0.0
    obs, reward, terminated, truncated, info = env.step(6)  # 0 deg, 1.5 Hz, 2 shakes: 1.33 s
    assert not terminated and not truncated and info["shakes"] == 2
    assert reward == pytest.approx(-0.1 * 2 / 1.5) == info["reward_shake"]
    assert obs[12] == pytest.approx(2 / 3) and "is_success" not in info
    assert obs[13] == pytest.approx((2 / 1.5) / (3 / 0.75))  # of the 4 s the budget allows at 0.75 Hz
    masks = env.unwrapped.action_masks()  # 1 shake left: commit and the single shakes only
    assert masks[0] and masks[1] and not masks[2] and masks.sum() == 1 + 9
    obs, reward, terminated, truncated, info = env.step(2)  # 2 more shakes, 1 left in the budget
    assert terminated and info["shakes_clipped"] == 1 and info["shakes"] == 3  # the budget commits
    right = info["predicted_material"] == "coins"
    assert info["reward_material"] == (1.0 if right else -1.0) and info["is_success"] == right
    expected = -0.5 * abs(info["predicted_weight_g"] - 39.1) / 39.1
    assert info["reward_weight"] == pytest.approx(expected)
    assert reward == pytest.approx(info["reward_shake"] + info["reward_material"] + info["reward_weight"])
    assert all(isinstance(v, int | float | str | bool | np.ndarray) for v in info.values())
    assert env.unwrapped.last_recording().audio.shape[1] == 2


def test_v1_observes_the_belief_entropy_and_the_shakes_per_movement(dataset):
    env = _make("replay", dataset)
    inner = env.unwrapped
    assert env.observation_space.shape == (17 + 9,) and len(inner.movements) == 9
    obs, _ = env.reset(seed=0)
    assert obs[16] == pytest.approx(1.0) and not obs[17:].any()  # the uniform prior, nothing shaken yet
    obs, *_ = env.step(1 + inner.commands.index(ShakeCommand(45.0, 1.5, 2)))
    assert obs[17 + inner.movements.index((45.0, 1.5))] == pytest.approx(2 / 8)
    assert obs[17:].sum() == pytest.approx(2 / 8)
    assert obs[16] < 1.0
    v0 = _make("replay", dataset, "NicoShake-v0")
    assert np.array_equal(v0.reset(seed=0)[0], env.reset(seed=0)[0][:16])


def test_hurried_draws_each_episodes_cost_from_its_seed_and_observes_it_with_the_last_shakes_evidence(dataset):
    env = _make("replay", dataset, "NicoShakeHurried-v0")
    inner = env.unwrapped
    n = 17 + len(inner.movements)
    assert env.observation_space.shape == (n + 2 + 10,)
    costs = [env.reset(seed=s)[1]["cost_per_second"] for s in range(200)]
    assert min(costs) >= 0.05 / 10 ** 0.5 and max(costs) <= 0.05 * 10 ** 0.5
    assert min(costs) < 0.02 and max(costs) > 0.12  # spread over the decade, not fixed
    assert env.reset(seed=7)[1]["cost_per_second"] == env.reset(seed=7)[1]["cost_per_second"]
    order = np.argsort(costs[:20])
    observed = [env.reset(seed=int(s))[0][n + 1] for s in order]
    assert np.all(np.diff(observed) > 0)  # the cost is observed, on a scale that keeps its order
    obs, info = env.reset(seed=3)
    v1 = _make("replay", dataset)
    assert np.array_equal(obs[:n], v1.reset(seed=3)[0])  # NicoShake-v1's observation, then the condition
    assert np.allclose(obs[n + 2:], obs[n + 2])  # no shake heard yet: no evidence
    shake = 1 + inner.commands.index(ShakeCommand(0.0, 1.0, 1))
    obs, reward, *_, info = env.step(shake)
    assert reward == pytest.approx(-info["cost_per_second"] * 1.0)  # one shake of 1 s at the episode's cost
    alone = info["shake_log_probs"]
    assert alone.shape == (10,) and np.exp(alone).sum() == pytest.approx(1.0)
    assert obs[n + 2 + int(np.argmax(alone))] == obs[n + 2:].max()
    # one shake heard alone is what the belief says after one shake
    assert np.allclose(np.exp(alone), info["probs"], atol=1e-5)
    obs, _, _, _, info = env.step(shake)
    assert not np.allclose(np.exp(info["shake_log_probs"]), info["probs"], atol=1e-3)  # two shakes: they differ
    with pytest.raises(ValueError, match="cost_spread"):
        _make("replay", dataset, "NicoShakeHurried-v0", cost_spread=-1)
    env.close()
    v1.close()


def test_noisy_room_hears_each_hand_overs_room_before_the_first_shake_with_its_own_core(tmp_path):
    noisy = record(tmp_path / "noisy", protocol="grid", capsules=list(CAPS[:2]), shakes=9, handovers=2, seed=5,
                   progress=False, noise_gain=(0.0, 0.2))
    env = gym.make("nico_shake_env:NicoShakeNoisyRoom-v0", backend="replay", dataset=str(noisy))
    inner = env.unwrapped
    assert inner.sensing.fingerprint["id"] != NicoShakeEnvV1(backend="replay", dataset=noisy).sensing.fingerprint["id"]
    assert inner.backend.noise.gain == 0  # the recorded rooms, not noise mixed in again
    n = 17 + len(inner.movements)
    rows = {(r.capsule_id, r.handover): r for r in inner.backend.dataset.rows}
    for capsule, handover in rows:
        obs, info = env.reset(seed=0, options={"capsule": capsule, "handover": handover})
        row = rows[(capsule, handover)]
        assert info["noise_gain"] == row.noise_gain and info["room_level_dbfs"] == row.room_level_dbfs
        assert obs[n] == pytest.approx(condition_obs(0.05, row.room_level_dbfs)[0])
        assert obs[n + 1] == pytest.approx(condition_obs(0.05, 0)[1])  # the cost is fixed
    assert "noise_gain" not in robot_view(info, object()) and "room_level_dbfs" in robot_view(info, object())
    env.close()
    live = gym.make("nico_shake_env:NicoShakeNoisyRoom-v0", capsules=["rice-1"])  # the simulator draws the rooms
    gains = []
    for seed in range(3):
        _, info = live.reset(seed=seed)
        gains.append(info["noise_gain"])
        assert 0 <= info["noise_gain"] <= 0.2
        assert info["room_level_dbfs"] == pytest.approx(20 * np.log10(0.1 * info["noise_gain"]), abs=1e-3)
    assert len(set(gains)) == 3
    live.close()


def test_bad_input(dataset):
    env = _make("replay", dataset)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="outside the action space"):
        env.step(19)
    with pytest.raises(ValueError, match="outside the action space"):
        env.step(-1)
    env.step(0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(1)
    with pytest.raises(ValueError, match="not one of this env's capsules"):
        env.reset(options={"capsule": "gravel-1"})
    with pytest.raises(ValueError, match="valid: sim, replay, nico"):
        gym.make("nico_shake_env:NicoShake-v1", backend="moon")
    with pytest.raises(ValueError, match="needs a dataset folder"):
        make_backend("replay")
    with pytest.raises(ValueError, match=r"capsules \['gravel-1'\] are not among the replay backend's"):
        gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=dataset, capsules=["gravel-1"])
    with pytest.raises(ValueError, match="at least one capsule"):
        gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=dataset, capsules=[])
    with pytest.raises(ValueError, match="cost_per_second must be at least 0"):
        _make("replay", dataset, cost_per_second=-1)
    with pytest.raises(ValueError, match="dataset is for backend='replay'"):
        gym.make("nico_shake_env:NicoShake-v1", backend="sim", dataset=dataset)
    with pytest.raises(TypeError, match="backend must be a name"):
        gym.make("nico_shake_env:NicoShake-v1", backend=object())
    with pytest.raises(FileNotFoundError, match="python -m nico_shake_env.jobs.data"):
        gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=dataset / "not-recorded")


def test_every_backend_keeps_the_backend_contract(dataset):
    from nico_shake_env.backends import Backend, make_backend

    for name, kwargs in (("sim", {}), ("replay", {"dataset_dir": dataset})):
        backend = make_backend(name, **kwargs)
        assert isinstance(backend, Backend) and backend.name == name
        assert backend.sim_version == nico_shake_env.SIM_VERSION and set(CAPS) <= set(backend.capsule_ids)
        backend.close()


def test_env_spec_makes_the_env_again(dataset):
    env = _make("replay", dataset, noise_gain=0.05)
    again = gym.make(env.spec)
    assert again.unwrapped.capsule_ids == CAPS and again.unwrapped.noise_range == (0.05, 0.05)
    assert _same(_rollout(env, 4, [1, 0]), _rollout(again, 4, [1, 0]))


@pytest.fixture(scope="module")
def paper_dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    record(out, protocol="paper", capsules=["rice-1"], shakes=2, handovers=1, seed=5, progress=False)
    return out


def test_a_replay_env_refuses_a_grid_its_dataset_cannot_serve(paper_dataset):
    with pytest.raises(ValueError, match=r"cannot serve .*\(45.0, 0.75\).* it holds \[\(0.0, 1.0\), \(90.0, 1.0\)\]"):
        gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=paper_dataset)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in "ab":  # warned once, not once per env
            gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=paper_dataset, angles=(0, 90),
                     frequencies=(0.75, 1.0))
    neighbour = [str(w.message) for w in caught if "nearest recorded" in str(w.message)]
    assert len(neighbour) == 1 and "(0.0, 0.75) by (0.0, 1.0)" in neighbour[0], neighbour
    env = gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=paper_dataset, angles=(0, 90),
                   frequencies=(1.0,))
    env.reset(seed=0)
    assert env.step(1)[4]["shakes"] == 1


def test_a_dataset_re_recorded_in_its_folder_is_not_served_stale(tmp_path):
    from nico_shake_env.backends import ReplayBackend

    def first_clip(seed):
        record(tmp_path, protocol="paper", capsules=["rice-1"], shakes=1, handovers=1, seed=seed, progress=False)
        replay = ReplayBackend(tmp_path)
        replay.load("rice-1", rng=np.random.default_rng(0))
        return replay.shake(ShakeCommand(0.0, 1.0, 1)).audio

    old = first_clip(1)
    import shutil

    shutil.rmtree(tmp_path)
    assert not np.array_equal(old, first_clip(2))


def test_missing_checkpoint_says_how_to_make_one(tmp_path):
    with pytest.raises(FileNotFoundError, match="train_default"):
        gym.make("nico_shake_env:NicoShake-v1", sensing=tmp_path / "none.pt")


def test_core_trained_on_another_simulator_is_refused(dataset, tmp_path):
    import json
    import shutil

    from classifiers import SensingCore

    core = SensingCore.load_default()
    envs = [gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=dataset, sensing=core) for _ in "ab"]
    assert len({id(core), *(id(e.unwrapped.sensing) for e in envs)}) == 3  # each env its own recurrent state
    core.fingerprint = dict(core.fingerprint, sim_version="0-old")
    with pytest.raises(ValueError, match="simulator version 0-old"):
        gym.make("nico_shake_env:NicoShake-v1", sensing=core)
    old = shutil.copytree(dataset, tmp_path / "old")  # a replay dataset recorded by another simulator
    info = json.loads((old / "dataset.json").read_text())
    info["backend_settings"]["sim_version"] = "0-old"
    (old / "dataset.json").write_text(json.dumps(info))
    with pytest.raises(ValueError, match="replay backend's audio is from version 0-old"):
        gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=old)


def test_pickle_round_trip(dataset):
    env = _make("replay", dataset)
    clone = pickle.loads(pickle.dumps(env))
    assert _same(_rollout(env, 4, [1, 0]), _rollout(clone, 4, [1, 0]))


def test_subproc_vec_env_with_spawn(dataset):
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = SubprocVecEnv([lambda: _make("replay", dataset)] * 2, start_method="spawn")
    vec.seed(0)
    obs = vec.reset()
    obs, rewards, dones, infos = vec.step(np.array([1, 0]))
    assert obs.shape == (2, 26) and dones[1] and not dones[0]
    vec.close()


@pytest.mark.parametrize("algo", ["PPO", "A2C", "DQN"])
def test_sb3_algorithms_learn_save_and_play_an_episode(algo, dataset, tmp_path):
    import stable_baselines3 as sb3
    import torch

    env = _make("replay", dataset)
    kwargs = {"n_steps": 64} if algo in ("PPO", "A2C") else {"learning_starts": 32}
    if algo == "PPO":
        kwargs["batch_size"] = 32
    model = getattr(sb3, algo)("MlpPolicy", env, seed=0, device="cpu", **kwargs)
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(total_timesteps=200)
    assert model.num_timesteps >= 200
    assert any(not torch.equal(a, b) for a, b in zip(before, model.policy.parameters(), strict=True))  # it learned
    model.save(tmp_path / "model.zip")
    again = getattr(sb3, algo).load(tmp_path / "model.zip", device="cpu")
    obs, _ = env.reset(seed=0)
    for _ in range(env.unwrapped.shake_budget + 1):  # a saved model plays as it did, to the end of an episode
        action, _ = model.predict(obs, deterministic=True)
        assert int(again.predict(obs, deterministic=True)[0]) == int(action)
        obs, _, terminated, _, _ = env.step(int(action))
        if terminated:
            break
    assert terminated


def test_rgb_array_frames(dataset):
    for backend in ("sim", "replay"):
        env = _make(backend, dataset, render_mode="rgb_array")
        env.reset(seed=0)
        env.step(1)
        frame = env.render()
        assert frame.shape == (480, 960, 3) and frame.dtype == np.uint8 and frame.std() > 5
        env.close()


def test_record_video(dataset, tmp_path):
    pytest.importorskip("moviepy")
    env = gym.wrappers.RecordVideo(_make("replay", dataset, render_mode="rgb_array"), str(tmp_path))
    env.reset(seed=0)
    env.step(1)
    env.step(0)
    env.close()
    assert list(tmp_path.glob("*.mp4"))


def test_cached_replay_belief_equals_hearing_the_clips(dataset):
    env = _make("replay", dataset).unwrapped
    env.reset(seed=3, options={"capsule": "rice-1"})
    heard = []
    for action in (1, 8, 1):  # the first clip comes back from the cache on the third step
        env.step(action)
        rec = env.last_recording()
        heard += [rec.shake(i) for i in range(len(rec.segments))]
    offline = env.sensing.predict_offline(heard)
    assert np.allclose(env._belief.probs, offline.probs, atol=1e-5)
    assert env._belief.weight_g == pytest.approx(offline.weight_g, abs=1e-3)


def test_noise_gain_range_draws_one_gain_per_episode_from_the_env_rng(dataset):
    env = _make("replay", dataset, noise_gain=(0.0, 0.15))
    gains = []
    for seed in (0, 1, 2, 3):
        _, info = env.reset(seed=seed)
        assert env.unwrapped.backend.noise.gain == info["noise_gain"]
        gains.append(info["noise_gain"])
        _, _, _, _, info = env.step(1)
        assert info["noise_gain"] == gains[-1] and env.unwrapped.last_recording().clip_ids is None  # mixed
    assert all(0.0 <= g <= 0.15 for g in gains) and len(set(gains)) == 4
    assert [env.reset(seed=s)[1]["noise_gain"] for s in (0, 1, 2, 3)] == gains  # seeded: the same again
    _, info = _make("replay", dataset, noise_gain=0.1).reset(seed=0)
    assert info["noise_gain"] == 0.1
    assert _make("replay", dataset, noise_gain=np.float32(0.25)).unwrapped.backend.noise.gain == 0.25
    assert _make("replay", dataset, noise_gain=np.array([0.0, 0.2])).unwrapped.noise_range == (0.0, 0.2)
    for bad in ((0.2, 0.1), (0.0, 1.5), (0.1, 0.2, 0.3), "loud"):
        with pytest.raises(ValueError, match="noise_gain"):
            _make("replay", dataset, noise_gain=bad)


def test_a_core_of_other_labels_is_refused(dataset):
    from classifiers import SensingCore

    core = SensingCore.load_default()
    core.labels = ("screws", "nuts")
    with pytest.raises(ValueError, match=r"has labels \['screws', 'nuts'\]; NicoShake observes the ten materials"):
        _make("replay", dataset, sensing=core)


def test_replayed_clips_embeddings_are_kept_beside_the_dataset_for_the_next_process(dataset, tmp_path, monkeypatch):
    import shutil

    from classifiers import SensingCore
    from nico_shake_env.dataset.embeddings_file import cache_file, sidecar_of
    from nico_shake_env.envs import embeddings

    data = shutil.copytree(dataset, tmp_path / "data", ignore=shutil.ignore_patterns("embeddings"))
    for name in ("_STORES", "_ON_DISK"):  # as a new process starts
        monkeypatch.setattr(embeddings, name, {})
    env = _make("replay", data)
    first = _rollout(env, 3, [1, 5, 9, 0])
    env.close()
    sidecar, kept = sorted((data / "embeddings").iterdir())
    inner = env.unwrapped
    assert kept == cache_file(data, inner._weights, inner.backend.dataset.manifest_sha256)
    assert sidecar == sidecar_of(kept)
    with np.load(kept) as saved:
        assert len(saved["clip_ids"]) == 3 and saved["embeddings"].shape[0] == 3  # the 3 clips heard
    for name in ("_STORES", "_ON_DISK"):  # the next process reads them instead of encoding the clips again
        monkeypatch.setattr(embeddings, name, {})
    monkeypatch.setattr(SensingCore, "encode", lambda *a, **k: pytest.fail("a kept clip was encoded again"))
    again = _make("replay", data)
    assert _same(first, _rollout(again, 3, [1, 5, 9, 0]))


def test_a_datasets_embeddings_filled_on_two_workers_are_what_the_env_would_encode(dataset, tmp_path, monkeypatch):
    import shutil

    import torch

    from classifiers import SensingCore
    from nico_shake_env.envs import embeddings

    data = shutil.copytree(dataset, tmp_path / "data", ignore=shutil.ignore_patterns("embeddings"))
    for name in ("_STORES", "_ON_DISK"):
        monkeypatch.setattr(embeddings, name, {})
    lazy = _make("replay", data)
    heard = _rollout(lazy, 4, [2, 6, 0])  # encoded one by one as they are heard, kept only in this process
    lazily = dict(embeddings.store(lazy.unwrapped._weights))
    for name in ("_STORES", "_ON_DISK"):  # a new process, with the dataset filled on 2 workers
        monkeypatch.setattr(embeddings, name, {})
    kept = embeddings.fill(data, workers=2)
    with np.load(kept) as saved:
        assert sorted(saved["clip_ids"]) == sorted(r.clip_id for r in lazy.unwrapped.backend.dataset.rows)
    filled = embeddings.store(lazy.unwrapped._weights)
    assert lazily and all(torch.equal(filled[k], v) for k, v in lazily.items())
    monkeypatch.setattr(SensingCore, "encode", lambda *a, **k: pytest.fail("a filled clip was encoded again"))
    assert _same(heard, _rollout(_make("replay", data), 4, [2, 6, 0]))
    assert embeddings.fill(data, workers=2) == kept  # nothing missing: nothing encoded

def test_a_datasets_embeddings_can_be_filled_for_another_core(dataset, tmp_path, monkeypatch):
    import shutil

    import torch

    from classifiers import SensingCore
    from nico_shake_env.dataset import open_dataset
    from nico_shake_env.envs import embeddings

    data = shutil.copytree(dataset, tmp_path / "data", ignore=shutil.ignore_patterns("embeddings"))
    other = SensingCore.load_default()
    with torch.no_grad():
        for tensor in other.model.parameters():
            tensor.mul_(1.01)  # another core: other weights, another cache file
    other.save(tmp_path / "other.pt")
    for name in ("_STORES", "_ON_DISK"):
        monkeypatch.setattr(embeddings, name, {})
    kept = embeddings.fill(data, workers=1, sensing=tmp_path / "other.pt")
    reloaded = SensingCore.load(tmp_path / "other.pt")
    assert kept.name.startswith(embeddings.weights_key(reloaded)[:16])
    assert not kept.name.startswith(embeddings.weights_key(SensingCore.load_default())[:16])
    ds = open_dataset(data)
    with np.load(kept) as saved:
        first = dict(zip(saved["clip_ids"], saved["embeddings"], strict=True))[ds.rows[0].clip_id]
    assert np.allclose(first, reloaded.encode(ds.audio(0), ds.sample_rate).numpy(), atol=1e-6)


def test_belief_noise_perturbs_only_the_belief_and_keeps_its_sense(dataset):
    from nico_shake_env.wrappers import BeliefNoise

    clean = _make("replay", dataset).unwrapped
    noisy = BeliefNoise(_make("replay", dataset).unwrapped, sigma=0.5)
    _strict(gym_check_env, noisy, skip_render_check=True, allowed=("We recommend using the raw environment",))
    runs = [_rollout(env, 7, [3, 3, 0]) for env in (clean, noisy, noisy)]
    assert _same(runs[1], runs[2])  # the same seed, the same noise
    for (c, *_), (n, *_) in zip(runs[0], runs[1], strict=True):
        assert np.sum(n[:10]) == pytest.approx(1.0, abs=1e-5) and not np.allclose(n[:10], c[:10])
        assert np.array_equal(n[10:16], c[10:16]) and np.array_equal(n[17:], c[17:])  # weight, counts, movement
        p = n[:10].astype(np.float64)
        assert n[16] == pytest.approx(-np.sum(p * np.log(np.maximum(p, 1e-12))) / np.log(10), abs=1e-5)
    last_clean, last_noisy = runs[0][-2][0], runs[1][-2][0]
    if last_clean[:10].max() > 0.99:  # a sure belief stays sure of the same material
        assert np.argmax(last_noisy[:10]) == np.argmax(last_clean[:10])
    assert _same(_rollout(BeliefNoise(clean, sigma=0.0), 7, [3, 3, 0]), runs[0])
