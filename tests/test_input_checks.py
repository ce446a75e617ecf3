"""Bad input is refused with an error naming it: the env's arguments, and sensing checkpoints that are damaged or
not checkpoints at all."""

from __future__ import annotations

import copy
import math
import re
import warnings

import numpy as np
import pytest
import torch

from classifiers import SensingCore
from classifiers import sensing as sensing_mod
from classifiers.checkpoint import (
    CheckpointError,
    CheckpointNotFoundError,
    add_weights_sha256,
    load_checkpoint,
    weights_sha256,
)
from nico_shake_env.envs import NicoShakeEnv, embeddings, shake_v0

NAN, INF = math.nan, math.inf

# ---- the env's arguments ---------------------------------------------------------------------------------

# (argument, value, what the message must name besides the argument: the value's repr unless given)
BAD_ARGUMENTS = [
    ("wrong_penalty", -1.0, None),  # a wrong answer rewarded as a right one
    ("wrong_penalty", NAN, None),
    ("wrong_penalty", True, None),
    ("weight_error_weight", -0.5, None),
    ("weight_error_weight", NAN, None),
    ("cost_per_second", INF, None),
    ("cost_per_second", -1.0, None),
    ("cost_per_second", False, None),
    ("shake_budget", 2.5, None),
    ("shake_budget", True, None),
    ("shake_budget", 0, None),
    ("shake_budget", np.int64(0), None),
    ("capsules", ("rice-1", "sand-3", "rice-1"), "['rice-1']"),
    ("capsules", "rice-1", None),
    ("angles", (0.0, 45.0, 0), "[0.0]"),
    ("angles", (0.0, NAN), "nan"),
    ("angles", (0.0, 120.0), "120.0"),
    ("angles", 45.0, None),
    ("frequencies", (1.0, INF), "inf"),
    ("frequencies", (1.0, 1.0), "[1.0]"),
    ("counts", (1, 1.5), "1.5"),
    ("counts", (0, 1), "0"),
    ("counts", (True,), "True"),
    ("counts", (1, 2, 1), "[1]"),
    ("counts", (), None),
    ("noise_gain", True, None),
    ("noise_gain", NAN, None),
    ("noise_gain", (0.0, NAN), "nan"),
    ("noise_gain", (0.2, 0.1), None),
]


class _Built(Exception):
    """Raised where the env would load its sensing core or build its backend: every check has passed."""


@pytest.fixture
def no_build(monkeypatch):
    def refuse(*args, **kwargs):
        raise _Built

    monkeypatch.setattr(shake_v0, "_make_sensing", refuse)
    monkeypatch.setattr(shake_v0, "_make_backend", refuse)


@pytest.mark.parametrize(("argument", "value", "named"), BAD_ARGUMENTS,
                         ids=[f"{a}={v!r}" for a, v, _ in BAD_ARGUMENTS])
def test_a_bad_env_argument_is_refused_before_anything_is_built(no_build, argument, value, named):
    with pytest.raises(ValueError) as err:
        NicoShakeEnv(backend="sim", **{argument: value})
    message = str(err.value)
    assert argument in message
    assert (repr(value) if named is None else named) in message


def test_numpy_numbers_are_good_env_arguments(no_build):
    with pytest.raises(_Built):
        NicoShakeEnv(backend="sim", shake_budget=np.int64(3), cost_per_second=np.float32(0.1), wrong_penalty=0,
                     weight_error_weight=np.float64(0.2), angles=np.array([0.0, 90.0]), counts=(np.int32(1), 2),
                     noise_gain=(0.1, 0.1))


# ---- checkpoints -----------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def shipped() -> dict:
    """The shipped checkpoint's payload, as saved."""
    return torch.load(sensing_mod.DEFAULT_CHECKPOINT, map_location="cpu", weights_only=True)


def _invert_4kib(payload: dict) -> dict:
    """4 KiB of the weights of the largest tensor inverted, the saved hash kept."""
    tensor = max(payload["state_dict"].values(), key=lambda t: t.numel())
    raw = tensor.numpy().view(np.uint8).reshape(-1)
    np.invert(raw[:4096], out=raw[:4096])
    return payload


def _all_nan(payload: dict) -> dict:
    """Every float weight nan, the hash made again to fit (so only the finite check can tell)."""
    for tensor in payload["state_dict"].values():
        tensor.fill_(NAN)
    payload["weights_sha256"] = weights_sha256(payload["state_dict"])
    return payload


def _one_inf(payload: dict) -> dict:
    payload["state_dict"]["heads.material.bias"][3] = INF
    payload["weights_sha256"] = weights_sha256(payload["state_dict"])
    return payload


def _without(key: str):
    def drop(payload: dict) -> dict:
        del payload[key]
        return payload

    return drop


def _with(key: str, value):
    def put(payload: dict) -> dict:
        payload[key] = value
        return payload

    return put


def _a_string_for_a_tensor(payload: dict) -> dict:
    payload["state_dict"]["project.bias"] = "zeros"
    return payload


# (how the payload is spoilt, what the message must name besides the file)
BAD_PAYLOADS = {
    "weights-inverted-4kib": (_invert_4kib, "damaged"),
    "all-nan-weights": (_all_nan, "norm.mean"),
    "one-inf-weight": (_one_inf, "heads.material.bias"),
    "no-state_dict": (_without("state_dict"), "'state_dict'"),
    "no-labels": (_without("labels"), "'labels'"),
    "state_dict-a-list": (_with("state_dict", []), "'state_dict'"),
    "labels-a-string": (_with("labels", "coins"), "'labels'"),
    "hash-a-number": (_with("weights_sha256", 7), "'weights_sha256'"),
    "a-string-for-a-tensor": (_a_string_for_a_tensor, "'project.bias'"),
    "other-format": (_with("format", 2), "format"),
    "features-unknown": (_with("features", {"sample_rate": 48_000, "loudness": 1}), "'features'"),
}


@pytest.mark.parametrize("case", list(BAD_PAYLOADS))
def test_a_spoilt_checkpoint_is_refused_naming_the_file_and_key(shipped, tmp_path, case):
    spoil, named = BAD_PAYLOADS[case]
    path = tmp_path / f"{case}.pt"
    torch.save(spoil(copy.deepcopy(shipped)), path)
    with pytest.raises(CheckpointError) as err:
        load_checkpoint(path)
    assert str(path) in str(err.value) and named in str(err.value)


def _truncated(path, data: bytes) -> None:
    path.write_bytes(data[: len(data) // 2])


def _empty(path, data: bytes) -> None:
    path.write_bytes(b"")


def _random_bytes(path, data: bytes) -> None:
    path.write_bytes(np.random.default_rng(0).bytes(len(data)))


def _a_list(path, data: bytes) -> None:
    torch.save([torch.zeros(3)], path)


def _not_plain_data(path, data: bytes) -> None:  # weights_only refuses to unpickle a Path
    from pathlib import Path

    torch.save({"format": 1, "where": Path("somewhere")}, path)


def _file_data_inverted(path, data: bytes) -> None:
    """4 KiB of a tensor's bytes inverted in the file itself (the zip's CRC or the weights' hash must tell)."""
    weights = torch.load(sensing_mod.DEFAULT_CHECKPOINT, weights_only=True)["state_dict"]["encoder.weight_hh_l0"]
    at = data.index(weights.numpy().tobytes()[:64])
    raw = bytearray(data)
    raw[at:at + 4096] = bytes(255 - b for b in raw[at:at + 4096])
    path.write_bytes(bytes(raw))


BAD_FILES = {"truncated": _truncated, "empty": _empty, "random-bytes": _random_bytes, "a-torch-saved-list": _a_list,
             "weights_only-refusal": _not_plain_data, "file-data-inverted-4kib": _file_data_inverted}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_a_file_that_is_no_checkpoint_is_refused_naming_it(tmp_path, case):
    path = tmp_path / f"{case}.pt"
    BAD_FILES[case](path, sensing_mod.DEFAULT_CHECKPOINT.read_bytes())
    with pytest.raises(CheckpointError) as err:
        SensingCore.load(path)
    assert str(path) in str(err.value)


@pytest.mark.parametrize("where", ["missing.pt", "."])
def test_no_checkpoint_file_is_a_checkpoint_error_and_a_file_not_found_error(tmp_path, where):
    path = tmp_path / where
    for load in (load_checkpoint, SensingCore.load):
        with pytest.raises(CheckpointNotFoundError) as err:
            load(path)
        assert isinstance(err.value, FileNotFoundError) and str(path) in str(err.value)


def test_weights_that_do_not_fit_the_network_are_refused_naming_the_file(shipped, tmp_path):
    payload = copy.deepcopy(shipped)
    del payload["state_dict"]["heads.weight.bias"]
    payload["weights_sha256"] = weights_sha256(payload["state_dict"])
    torch.save(payload, tmp_path / "short.pt")
    with pytest.raises(CheckpointError, match="heads.weight.bias") as err:
        SensingCore.load(tmp_path / "short.pt")
    assert str(tmp_path / "short.pt") in str(err.value)


def test_a_checkpoint_saved_without_the_hash_loads_with_a_warning_until_it_is_added(shipped, tmp_path):
    path = tmp_path / "old.pt"
    torch.save(_without("weights_sha256")(copy.deepcopy(shipped)), path)
    with pytest.warns(UserWarning, match="add_weights_sha256") as caught:
        load_checkpoint(path)
    assert str(path) in str(caught[0].message)
    add_weights_sha256(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        payload = load_checkpoint(path)
    assert payload["weights_sha256"] == shipped["weights_sha256"]
    assert all(torch.equal(payload["state_dict"][k], v) for k, v in shipped["state_dict"].items())


def test_the_shipped_checkpoint_loads_and_its_hash_is_its_weights_key(shipped):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        core = SensingCore.load_default()
    assert shipped["weights_sha256"] == weights_sha256(shipped["state_dict"]) == embeddings.weights_key(core)


def test_a_saved_checkpoint_carries_its_weights_hash(shipped, tmp_path):
    core = SensingCore.load_default()
    payload = load_checkpoint(core.save(tmp_path / "again.pt"))
    assert payload["weights_sha256"] == shipped["weights_sha256"]


def test_a_backend_argument_it_does_not_take_is_named():
    import gymnasium as gym

    with pytest.raises(ValueError, match=r"backend 'sim' takes no argument \['bogus'\]; it takes \["):
        gym.make("NicoShake-v1", backend_kwargs={"bogus": 1})


@pytest.mark.parametrize(("option", "value"), [("--timesteps", "-5"), ("--n-envs", "0"), ("--seed", "-1")])
def test_training_options_are_checked_before_anything_is_recorded(tmp_path, refused, option, value):
    from nico_shake_env.cli import refuses_bad_input
    from nico_shake_env.jobs.train import main

    argv = ["--out", str(tmp_path / "agent"), "--dataset", str(tmp_path / "none"), option, value]
    name = option.lstrip("-").replace("-", "_")
    refused(refuses_bad_input(main), argv, rf"{name} must be an integer >= \d, got {value}")


# ---- reset options, replayed labels, the dataset argument ------------------------------------------------


@pytest.fixture(scope="module")
def two_capsules(tmp_path_factory):
    from nico_shake_env.record import record

    out = tmp_path_factory.mktemp("two")
    record(out, protocol="grid", capsules=["rice-1", "coins-2"], shakes=9, handovers=1, seed=5, progress=False)
    return out


@pytest.mark.parametrize(("options", "pattern"), [
    ({"capsul": "coins-2"}, r"reset options \['capsul'\] unknown; the valid keys are 'capsule', 'handover'"),
    (["rice-1"], r"reset options must be a dict .* got a list"),
    ("rice-1", r"reset options must be a dict .* got a str"),
])
def test_reset_options_other_than_capsule_and_handover_are_refused(two_capsules, options, pattern):
    import gymnasium as gym

    env = gym.make("NicoShake-v1", backend="replay", dataset=str(two_capsules))
    with pytest.raises(ValueError, match=pattern):
        env.reset(seed=0, options=options)
    assert env.reset(seed=0, options={"capsule": "coins-2", "handover": None})[1]["capsule"] == "coins-2"
    env.close()


def _relabelled(src, dst, **fields):
    """The dataset ``src`` copied to ``dst`` with the rice-1 rows' ``fields`` changed."""
    import csv
    import shutil

    shutil.copytree(src, dst)
    with open(dst / "manifest.csv", newline="") as f:
        reader = csv.DictReader(f)
        rows, columns = list(reader), reader.fieldnames
    for row in rows:
        if row["capsule_id"] == "rice-1":
            row.update(fields)
    with open(dst / "manifest.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, columns)
        writer.writeheader()
        writer.writerows(rows)
    return dst


@pytest.mark.parametrize(("fields", "pattern"), [
    ({"capsule_id": "myrice"}, r"capsule_id 'myrice' is not one of the catalogue's"),
    ({"material": "coins", "weight_g": "39.1"}, r"material 'coins' is not that of capsule 'rice-1' \('rice'\)"),
    ({"weight_g": "39.1"}, r"weight_g 39.1 is not that of capsule 'rice-1'"),
    ({"weight_g": ""}, r"weight_g nan is not that of capsule 'rice-1'"),
])
def test_a_replayed_row_the_catalogue_contradicts_is_refused_naming_it(two_capsules, tmp_path, fields, pattern):
    import gymnasium as gym

    from nico_shake_env.dataset import DatasetError

    data = _relabelled(two_capsules, tmp_path / "relabelled", **fields)
    with pytest.raises(DatasetError, match=re.escape(str(data / "manifest.csv")) + r", row \d+ \(.*\): " + pattern):
        gym.make("NicoShake-v1", backend="replay", dataset=str(data))


def test_a_dataset_that_is_not_a_path_is_refused_naming_the_argument():
    import gymnasium as gym

    with pytest.raises(ValueError, match=r"dataset must be a folder path \(a str or os.PathLike\), got a int: 123"):
        gym.make("NicoShake-v1", backend="replay", dataset=123)


# ---- the benchmark's and the training job's options ------------------------------------------------------


@pytest.mark.parametrize(("argv", "pattern"), [
    (["--model", "nonexist.zip"], r"--model nonexist.zip: no such file"),
    (["--episodes-per-handover", "0"], r"--episodes-per-handover must be an integer >= 1, got 0"),
    (["--episodes-per-handover", "-1"], r"--episodes-per-handover must be an integer >= 1, got -1"),
    (["--noise-gains", "x"], r"--noise-gains takes comma-separated gains in \[0, 1\].*got 'x'"),
    (["--env-kwargs", "shakebudget=3"], r"--env-kwargs \['shakebudget'\]: not arguments of NicoShake-v1; it takes "
                                        r"backend, .*shake_budget"),
])
def test_benchmark_options_are_checked_before_anything_is_played(tmp_path, refused, argv, pattern):
    from nico_shake_env.cli import refuses_bad_input
    from nico_shake_env.evaluation.benchmark import main

    refused(refuses_bad_input(main), ["--out", str(tmp_path / "out"), *argv], pattern)
    assert not (tmp_path / "out").exists()


def test_a_benchmark_out_that_is_a_file_is_refused(tmp_path, refused):
    from nico_shake_env.cli import refuses_bad_input
    from nico_shake_env.evaluation.benchmark import main

    (tmp_path / "out").write_text("keep")
    refused(refuses_bad_input(main), ["--out", str(tmp_path / "out")], r"--out .*out is a file; it must be a folder")
    assert (tmp_path / "out").read_text() == "keep"


@pytest.mark.parametrize(("config", "pattern"), [
    ({"env_kwargs": ["x"]}, r"field 'env_kwargs' must be a dict"),
    ({"env_id": "CartPole-v1"}, r"field 'env_id' 'CartPole-v1' is not a NicoShake id; valid: NicoShake-v0"),
    ({"env_id": "os:system"}, r"field 'env_id' 'os:system' is not a NicoShake id"),
])
def test_a_bad_config_beside_a_benchmarked_model_is_named(tmp_path, config, pattern):
    import json

    from nico_shake_env.evaluation.benchmark import agent_env_kwargs

    (tmp_path / "config.json").write_text(json.dumps(config))
    with pytest.raises(ValueError, match=re.escape(str(tmp_path / "config.json")) + ": " + pattern):
        agent_env_kwargs(tmp_path / "model.zip")


def test_training_over_a_model_needs_overwrite(tmp_path, refused):
    from nico_shake_env.cli import refuses_bad_input
    from nico_shake_env.jobs.train import main, train

    (tmp_path / "agent").mkdir()
    (tmp_path / "agent" / "model.zip").write_bytes(b"keep")
    argv = ["--out", str(tmp_path / "agent"), "--dataset", str(tmp_path / "none")]
    refused(refuses_bad_input(main), argv, r"--out .*agent holds a model already .*give --overwrite")
    with pytest.raises(ValueError, match="give --overwrite"):
        train(out=tmp_path / "agent", dataset=tmp_path / "none")
    assert (tmp_path / "agent" / "model.zip").read_bytes() == b"keep"
    with pytest.raises(FileNotFoundError, match="no dataset in"):  # with --overwrite it goes on, to the missing data
        main([*argv, "--overwrite"])


@pytest.mark.parametrize(("change", "message"), [({"fmin": 30_000.0}, "0 <= fmin < fmax"),
                                                 ({"top_db": -5.0}, "top_db > 0"),
                                                 ({"window_s": 100.0, "hop_s": 0.015}, "window_s <= 0.5")])
def test_feature_settings_no_front_end_can_have_are_refused(change, message):
    from dataclasses import asdict

    from classifiers import FeatureSettings

    with pytest.raises(ValueError, match=message):
        FeatureSettings.from_dict({**asdict(FeatureSettings()), **change})


def test_a_core_whose_belief_is_not_finite_is_refused_at_its_first_belief():
    import gymnasium as gym
    import torch

    from classifiers import SensingCore

    core = SensingCore.load_default()
    with torch.no_grad():
        for tensor in core.model.state_dict().values():
            tensor.fill_(float("nan")) if tensor.is_floating_point() else None
    env = gym.make("NicoShake-v1", sensing=core)
    with pytest.raises(ValueError, match="the sensing core gave an impossible belief"):
        env.reset(seed=0)
    env.close()


@pytest.mark.parametrize(("kwargs", "message"), [({"seed": "abc"}, "argument 'seed' must be None or an integer >= 0"),
                                                 ({"ego_noise": "no"}, "argument 'ego_noise' must be True or False")])
def test_backend_arguments_of_the_wrong_type_are_named(kwargs, message):
    import gymnasium as gym

    with pytest.raises(ValueError, match=message):
        gym.make("NicoShake-v1", backend_kwargs=kwargs)
