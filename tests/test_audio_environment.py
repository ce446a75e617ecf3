"""The acoustic environment around the capsule: HRIRs, room, ego noise, office and external noise."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf

from nico_shake_env.audio.ambient import ego_noise, office_background
from nico_shake_env.audio.binaural import HrirBank, head_direction, spatialize
from nico_shake_env.audio.mixing import SILENT_REFERENCE_RMS, ExternalNoise, NoiseBank, mix_external
from nico_shake_env.audio.noise_clips import NOISE_CLIPS
from nico_shake_env.audio.room import RoomBank, add_room
from nico_shake_env.commands import MX64_NO_LOAD_SPEED_RAD_S

SR = 48_000


def rms(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(np.square(x, dtype=np.float64), axis=0))


def ild_db(y: np.ndarray) -> float:
    left, right = rms(y)
    return float(20 * np.log10(left / right))


@pytest.fixture(scope="module")
def noise_burst() -> np.ndarray:
    return np.random.default_rng(0).standard_normal(SR // 4).astype(np.float32)


# --------------------------------------------------------------------------- binaural


def test_head_direction_convention():
    az, el = head_direction(np.array([[1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0], [0, 0, 1.0]]))
    np.testing.assert_allclose(az[:3], [0, 90, 270])
    np.testing.assert_allclose(el, [0, 0, 0, 90])


def test_bank_left_side_is_channel_0():
    bank = HrirBank.load_default()
    i = bank.nearest(90, 0)
    assert (bank.azimuth_deg[i], bank.elevation_deg[i]) == (90, 0)
    energy = np.sum(bank.hrir[i] ** 2, axis=0)
    assert energy[0] > 4 * energy[1]
    assert bank.hrir.dtype == np.float32 and bank.sample_rate == SR


def test_missing_bank_names_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.npz"):
        HrirBank.load(tmp_path / "nope.npz")


def test_capsule_beside_left_ear_is_louder_and_earlier_on_the_left(noise_burst):
    y = spatialize(noise_burst, np.array([[0.0, 0.16, 0.0]]), SR)
    assert y.shape == (len(noise_burst), 2) and y.dtype == np.float32
    assert ild_db(y) >= 10.0
    impulse = np.zeros(2000, dtype=np.float32)
    impulse[500] = 1.0
    for y_pos, sign in ((0.16, 1), (-0.16, -1)):
        h = spatialize(impulse, np.array([[0.0, y_pos, 0.0]]), SR)
        lead = np.argmax(np.abs(h[:, 1])) - np.argmax(np.abs(h[:, 0]))  # > 0: left ear first
        assert sign * lead > 10  # > 0.2 ms


def test_source_in_front_is_balanced(noise_burst):
    assert abs(ild_db(spatialize(noise_burst, np.array([[1.0, 0.0, 0.0]]), SR))) < 2.0


def test_moving_capsule_is_smooth():
    t = np.arange(SR) / SR
    tone = np.sin(2 * np.pi * 500 * t).astype(np.float32)
    path = np.stack([0.03 * np.sin(2 * np.pi * np.linspace(0, 1, 60)), np.full(60, 0.15),
                     0.06 * np.sin(2 * np.pi * np.linspace(0, 2, 60))], axis=1)
    y = spatialize(tone, path, SR)
    step = np.abs(np.diff(y[1000:-1000], axis=0)).max(axis=0)
    # A 500 Hz sine changes by at most 2 pi 500 / 48000 * peak per sample: no clicks between blocks.
    assert np.all(step < 1.5 * 2 * np.pi * 500 / SR * np.abs(y).max(axis=0))


# --------------------------------------------------------------------------- room


def test_room_adds_tail_after_the_direct_sound(noise_burst):
    direct = np.zeros((SR // 2, 2), dtype=np.float32)
    direct[: len(noise_burst)] = spatialize(noise_burst, np.array([[0.0, 0.16, 0.0]]), SR)
    wet = add_room(direct, 1)
    assert wet.shape == direct.shape and wet.dtype == np.float32
    after = slice(len(noise_burst) + SR // 100, None)
    assert np.all(rms(wet[after]) > 1e-3 * rms(direct[: len(noise_burst)]))
    tail_db = 10 * np.log10(np.sum((wet - direct)[:, 0] ** 2) / np.sum(direct[:, 0] ** 2))
    assert -25.0 < tail_db < -12.0  # near ear: the direct sound dominates


def test_room_bank_shapes():
    bank = RoomBank.load_default()
    assert bank.rir.shape[0] == 4 and bank.rir.shape[2] == 2 and bank.sample_rate == SR
    assert np.all((15 < bank.drr_db) & (bank.drr_db < 25))
    with pytest.raises(ValueError, match="rir_index"):
        add_room(np.zeros((10, 2), np.float32), 4)


# --------------------------------------------------------------------------- ego noise


def test_ego_noise_follows_speed():
    level = {s: rms(ego_noise(np.full(5, s), SR // 2, SR, np.random.default_rng(1)))[0]
             for s in (0.0, 0.5, 6.0, MX64_NO_LOAD_SPEED_RAD_S)}
    assert level[6.0] > 20 * level[0.5]
    assert level[0.0] < 0.02  # holding hum only, -40 dB
    assert level[MX64_NO_LOAD_SPEED_RAD_S] == pytest.approx(1.0, rel=0.05)
    y = ego_noise(np.full(5, 3.0), SR // 4, SR, np.random.default_rng(1), level=0.5)
    assert y.shape == (SR // 4, 2) and y.dtype == np.float32
    assert 0.5 < ild_db(y) < 3.0  # nearly diotic


def test_ego_noise_stop_click():
    stop = np.r_[np.full(50, 6.0), np.zeros(50)]  # braking from 6 rad/s at t = 0.5 s
    y = ego_noise(stop, SR, SR, np.random.default_rng(2))
    after = np.abs(y[int(0.5 * SR) : int(0.53 * SR), 0]).max()
    assert after > 50 * rms(y[int(0.6 * SR) :, 0])  # click stands out of the holding hum


# --------------------------------------------------------------------------- determinism


GENERATORS = {
    "ego": lambda n, rng: ego_noise(np.linspace(0, 5, 20), n, SR, rng),
    "office": lambda n, rng: office_background(n, SR, rng),
    **{name: (lambda n, rng, f=f: f(n, SR, rng)) for name, f in NOISE_CLIPS.items()},
}


@pytest.mark.parametrize("name", GENERATORS)
def test_noise_is_deterministic(name):
    make = GENERATORS[name]
    a, b = make(SR // 4, np.random.default_rng(7)), make(SR // 4, np.random.default_rng(7))
    c = make(SR // 4, np.random.default_rng(8))
    assert a.shape == (SR // 4, 2) and a.dtype == np.float32 and np.all(np.isfinite(a))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_office_background_level_and_decorrelation():
    y = office_background(SR, SR, np.random.default_rng(3), level=0.2)
    assert np.all(rms(y) > 0.19)
    assert abs(np.corrcoef(y.T)[0, 1]) < 0.7


# --------------------------------------------------------------------------- noise bank


def test_default_noise_bank_samples():
    bank = NoiseBank.default()
    assert len(bank.clips) == 6
    a = bank.sample(4 * SR, np.random.default_rng(0))  # longer than a clip: loops
    np.testing.assert_array_equal(a, bank.sample(4 * SR, np.random.default_rng(0)))
    assert a.shape == (4 * SR, 2) and a.dtype == np.float32


def test_noise_bank_resamples_mono(tmp_path):
    sf.write(tmp_path / "mono.wav", np.full(4410, 0.1, np.float32), 44_100)
    clip = NoiseBank(tmp_path).clips[0]
    assert clip.shape == (4800, 2)


def test_noise_bank_errors_name_the_culprit(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing"):
        NoiseBank(tmp_path / "missing")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="empty"):
        NoiseBank(empty)
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "broken.flac").write_bytes(b"not audio at all")
    with pytest.raises(ValueError, match="broken.flac"):
        NoiseBank(bad)
    nan = tmp_path / "nan"
    nan.mkdir()
    sf.write(nan / "nan.wav", np.array([0.0, np.nan, 0.1], np.float32), SR, subtype="FLOAT")
    with pytest.raises(ValueError, match="nan.wav"):
        NoiseBank(nan)


# --------------------------------------------------------------------------- mixing


def test_mix_external():
    rng = np.random.default_rng(4)
    signal = (0.3 * rng.standard_normal((1000, 2))).astype(np.float32)
    noise = rng.standard_normal((1000, 2)).astype(np.float32)
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="gain"):
            mix_external(signal, noise, bad)
    np.testing.assert_array_equal(mix_external(signal, noise, 0.0), signal)
    pure = mix_external(signal, noise, 1.0)
    assert pure.dtype == np.float32
    assert np.sqrt(np.mean(pure**2)) == pytest.approx(np.sqrt(np.mean(signal**2)), rel=1e-4)
    silent = mix_external(np.zeros_like(signal), noise, 1.0)
    assert np.sqrt(np.mean(silent**2)) == pytest.approx(SILENT_REFERENCE_RMS, rel=1e-4)


def test_external_noise_saturates_at_full_scale_as_the_ears_do():
    loud = np.tile(np.float32([[0.95, -0.95], [-0.95, 0.95]]), (12_000, 1))  # a loud shake, RMS 0.95
    heard = ExternalNoise(0.3).mix(loud, np.random.default_rng(0), 48_000)  # noise at its RMS peaks past 1
    assert np.abs(heard).max() == 1.0 and np.mean(np.abs(heard) == 1.0) < 0.5
    quiet = 0.1 * loud
    assert np.abs(ExternalNoise(0.3).mix(quiet, np.random.default_rng(0), 48_000)).max() < 1.0  # untouched below
