"""The real NICO backend, driven without a robot: what each test proves, and through which real code.

Motion goes through pypot's own ``from_config(..., use_dummy_io=True)``: pypot's Robot, motors, registers and
its DummyController thread, which moves each joint toward its goal at its moving speed. So these tests prove
our layer (clamping, speed caps, reach checks, the shake schedule, the safe pose) against pypot's real API,
not against the Dynamixel bus. Audio goes through real PortAudio (sounddevice), reading an ALSA ``file``
device that plays a known WAV: it proves the capture path from ALSA to the Recording, not a microphone.
Tests that need the robot are marked ``robot`` and run only with NICO_REAL=1.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from nico_shake_env import ShakeCommand
from nico_shake_env.robot.config import RobotConfig

pypot_robot = pytest.importorskip("pypot.robot", reason="pypot is in the [robot] extra: pip install -e '.[robot]'")
try:
    import sounddevice  # noqa: F401
except OSError as e:  # the module is installed but libportaudio2 is not
    pytest.skip(f"PortAudio is missing ({e}): apt-get install libportaudio2", allow_module_level=True)

from nico_shake_env.backends.nico import (  # noqa: E402
    AudioOverflowError,
    JointTimeoutError,
    NicoBackend,
    console_operator,
)

REPO = Path(__file__).resolve().parents[1]
SR = 48_000
FAST = 20.0  # the dry run's time scale: moves run 20x faster in wall time
CFG = RobotConfig.load()


@pytest.fixture(scope="module")
def known_wav(tmp_path_factory):
    """3 s of seeded stereo noise: every frame is (almost surely) unique, so order and gaps show."""
    path = tmp_path_factory.mktemp("audio") / "known.wav"
    frames = np.random.default_rng(7).integers(-30000, 30000, (3 * SR, 2)).astype(np.int16)
    sf.write(path, frames, SR, subtype="PCM_16")
    return path, frames


@pytest.fixture
def operator_log():
    return []


@pytest.fixture
def backend(known_wav, operator_log):
    b = NicoBackend(dummy_io=True, audio_file=known_wav[0], operator=operator_log.append, time_scale=FAST)
    yield b
    b.close()


def _int16(audio):
    return np.round(audio * 32768.0).astype(np.int16)


def _near(a, b, tol=CFG.reach_tolerance_deg):
    return abs(a - b) <= tol


# ---- motion through pypot's dummy IO ----------------------------------------------------------------------
def test_backend_drives_pypots_own_robot_on_its_dummy_controller(backend):
    from pypot.robot.controller import DummyController
    from pypot.robot.robot import Robot

    assert isinstance(backend._robot, Robot)
    assert [type(c) for c in backend._robot._controllers] == [DummyController]
    assert sorted(m.name for m in backend._robot.motors) == sorted(CFG.limits)
    assert backend._robot.l_elbow_y.id == 6 and backend._robot.l_wrist_z.id == 24


def test_handover_opens_the_hand_asks_the_operator_closes_it_and_raises_it_to_the_ear(backend, operator_log):
    seen = {}
    backend._operator = lambda msg: (operator_log.append(msg), seen.update(backend.arm.positions()))
    backend.load("rice-1")
    assert len(operator_log) == 1 and "rice-1" in operator_log[0]
    for finger, deg in CFG.poses["hand_open"].items():
        assert _near(seen[finger], deg), "the hand was not open when the operator was asked"
    now = backend.arm.positions()
    for joint, deg in CFG.poses["ear"].items():
        assert _near(now[joint], deg if joint != CFG.elbow else CFG.shake_low_deg), joint
    for finger, deg in CFG.poses["hand_closed"].items():
        assert _near(now[finger], deg)
        assert getattr(backend._robot, finger).torque_limit == CFG.grip_torque_limit


def test_elbow_goes_between_the_shake_poses_at_the_commanded_wrist_tilt(known_wav):
    # time scale 4, not 20: pypot's dummy controller updates at 50 Hz, and a 2 Hz stroke must span updates
    backend = NicoBackend(dummy_io=True, audio_file=known_wav[0], operator=lambda m: None, time_scale=4)
    backend.load("coins-2")
    rec = backend.shake(ShakeCommand(angle_deg=45, frequency_hz=2.0, count=2))
    elbow, wrist = rec.joints["l_elbow_y"], rec.joints["l_wrist_z"]
    assert elbow.max() == pytest.approx(CFG.shake_high_deg, abs=0.5)
    assert elbow.min() == pytest.approx(CFG.shake_low_deg, abs=0.5)
    up = np.flatnonzero(elbow >= CFG.shake_high_deg - 1)
    down = np.flatnonzero(elbow <= CFG.shake_low_deg + 1)
    turns = np.count_nonzero(np.diff((elbow > (CFG.shake_low_deg + CFG.shake_high_deg) / 2).astype(int)) != 0)
    assert len(up) and len(down) and turns >= 3, "two shakes are up-down-up-down"
    assert np.allclose(wrist, CFG.wrist_deg(45))
    assert rec.joint_times_s[-1] == pytest.approx(1.0, abs=0.25)  # 2 shakes at 2 Hz, in robot seconds
    assert rec.segments == ((0, SR // 2), (SR // 2, SR)) and rec.capsule_id is None
    assert _near(backend.arm.position("l_elbow_y"), CFG.shake_low_deg)
    backend.close()


def test_targets_beyond_the_joint_limits_are_clamped_in_our_layer(backend):
    elbow = backend._robot.l_elbow_y
    sent, _ = backend.arm.set_target("l_elbow_y", 150.0, 50.0)
    lo, hi = CFG.limits["l_elbow_y"]
    assert sent == hi == 100 and elbow.goal_position == pytest.approx(hi)  # pypot's register got the limit
    backend.arm.move({"l_wrist_z": -400.0}, 200)  # returns once within the reach tolerance of what it sent
    assert backend._robot.l_wrist_z.goal_position == pytest.approx(CFG.limits["l_wrist_z"][0])
    assert _near(backend.arm.position("l_wrist_z"), CFG.limits["l_wrist_z"][0])
    assert ("l_elbow_y", 150.0, 100.0) in backend.arm.clamped and ("l_wrist_z", -400.0, -90.0) in backend.arm.clamped
    with pytest.raises(ValueError, match="finite"):
        backend.arm.set_target("l_elbow_y", float("nan"), 10)


def test_speeds_are_capped_and_never_zero(backend):
    elbow = backend._robot.l_elbow_y
    _, speed = backend.arm.set_target("l_elbow_y", 80.0, 10_000.0)
    assert speed == CFG.max_speed_deg_s["l_elbow_y"] and elbow.moving_speed == pytest.approx(speed * FAST)
    _, speed = backend.arm.set_target("l_elbow_y", 80.0, 0.0)  # 0 would mean full speed on a Dynamixel
    assert speed == 1.0


def test_a_command_outside_the_range_is_refused_before_anything_moves(backend, known_wav):
    backend.load("rice-1")
    with pytest.raises(ValueError, match="angle_deg"):
        ShakeCommand(angle_deg=120)
    forged = ShakeCommand(0, 1.0, 1)
    object.__setattr__(forged, "frequency_hz", 5.0)  # bypasses ShakeCommand's own check
    before = backend.arm.positions()
    with pytest.raises(ValueError, match="frequency_hz"):
        backend.shake(forged)
    with pytest.raises(TypeError):
        backend.shake((0, 1.0, 1))
    assert backend.arm.positions() == before
    slow = RobotConfig.load().pypot | {"nico_shake": _ours(max_speed_deg_s={"l_elbow_y": 100})}
    with NicoBackend(slow, dummy_io=True, audio_file=known_wav[0], operator=lambda m: None, time_scale=FAST) as b:
        b.load("rice-1")
        with pytest.raises(ValueError, match="refused"):
            b.shake(ShakeCommand(0, 2.0, 1))  # needs 216 deg/s


def test_a_joint_that_does_not_reach_its_target_stops_the_arm_and_raises(backend):
    backend.load("rice-1")
    controller = backend._robot._controllers[0]
    elbow = backend._robot.l_elbow_y
    controller.motors.remove(elbow)  # pypot's controller no longer moves the elbow: it is blocked
    try:
        t = time.monotonic()
        with pytest.raises(JointTimeoutError, match="l_elbow_y did not reach"):
            backend.shake(ShakeCommand(0, 1.0, 2))
        assert time.monotonic() - t < 2.0
        for m in backend._robot.motors:  # every joint was told to hold where it is
            assert m.goal_position == pytest.approx(m.present_position, abs=1e-6)
    finally:
        controller.motors.append(elbow)


def test_an_audio_overflow_stops_the_motion_and_raises(backend, monkeypatch):
    from nico_shake_env.robot import ears

    backend.load("rice-1")

    class OverflowingStream(ears.import_sounddevice().InputStream):
        """The real PortAudio stream, whose reads report PortAudio's overflow flag set."""

        def read(self, frames):
            return super().read(frames)[0], True

    with monkeypatch.context() as m:  # patched before the reader thread starts: its first read overflows
        m.setattr(backend._ears.sd, "InputStream", OverflowingStream)
        with pytest.raises(AudioOverflowError, match="overflowed"):
            backend.shake(ShakeCommand(0, 0.5, 4))  # 8 s of shaking, stopped at once
    for m_ in backend._robot.motors:
        assert m_.goal_position == pytest.approx(m_.present_position, abs=1e-6)


def _assert_safe_and_released(b):
    assert b.closed_at is not None
    for joint, deg in CFG.poses["safe"].items():
        assert _near(b.closed_at[joint], deg), (joint, b.closed_at[joint], deg)
    assert all(m.compliant for m in b._robot.motors), "torque must be off after close"
    assert not b._robot._syncing


def test_close_reaches_the_safe_pose_and_releases_the_torque(known_wav):
    b = NicoBackend(dummy_io=True, audio_file=known_wav[0], operator=lambda m: None, time_scale=FAST)
    b.load("rice-1")
    b.shake(ShakeCommand(90, 1.5, 1))
    b.close()
    _assert_safe_and_released(b)
    b.close()  # twice is fine
    with pytest.raises(RuntimeError, match="closed"):
        b.shake(ShakeCommand())


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_safe_pose_is_reached_after_an_exception_or_ctrl_c(known_wav, error):
    def interrupt_mid_shake(self, *a, **kw):
        raise error("boom")

    with pytest.raises(error):
        with NicoBackend(dummy_io=True, audio_file=known_wav[0], operator=lambda m: None, time_scale=FAST) as b:
            b.load("rice-1")
            b.arm.set_target("l_elbow_y", CFG.shake_high_deg, 200)  # mid-stroke, arm raised
            b._ears.record = interrupt_mid_shake.__get__(b._ears)
            b.shake(ShakeCommand(0, 1.0, 1))
    _assert_safe_and_released(b)


def test_console_operator_times_out_without_an_answer(monkeypatch):
    r, w = os.pipe()
    with os.fdopen(r) as stdin:
        monkeypatch.setattr(sys, "stdin", stdin)
        with pytest.raises(TimeoutError, match="did not confirm"):
            console_operator(timeout_s=0.05)("put capsule 'x' in")
    os.close(w)


# ---- configuration --------------------------------------------------------------------------------------
def _ours(**changes):
    import json

    raw = json.loads((REPO / "nico_shake_env/assets/nico_robot/nico_left_arm.json").read_text())["nico_shake"]
    for k, v in changes.items():
        raw[k] = raw[k] | v if isinstance(v, dict) and isinstance(raw.get(k), dict) else v
    return raw


def test_shipped_config_holds_nicos_published_motor_facts():
    m = CFG.pypot["motors"]
    assert (m["l_elbow_y"]["id"], m["l_elbow_y"]["type"], CFG.limits["l_elbow_y"]) == (6, "MX-64", (-100, 100))
    assert (m["l_wrist_z"]["id"], m["l_wrist_z"]["type"], CFG.limits["l_wrist_z"]) == (24, "MX-28", (-90, 90))
    assert {m[n]["id"] for n in ("l_shoulder_y", "l_shoulder_z", "l_arm_x")} == {2, 22, 4}
    assert CFG.shake_high_deg - CFG.shake_low_deg == 27  # the simulator's stroke (89 -> 116)


def test_a_config_whose_poses_leave_the_joint_limits_is_refused():
    raw = CFG.pypot | {"nico_shake": _ours(shake={"l_elbow_y": [89, 116]})}
    with pytest.raises(ValueError, match="leave its limits"):
        RobotConfig.load(raw)
    raw = CFG.pypot | {"nico_shake": _ours(poses=_ours()["poses"] | {"ear": {"l_elbow_y": 130}})}
    with pytest.raises(ValueError, match="outside its limits"):
        RobotConfig.load(raw)


# ---- audio through real PortAudio -----------------------------------------------------------------------
EARS_SCRIPT = textwrap.dedent("""
    import sys
    import numpy as np
    import sounddevice as sd
    from nico_shake_env.robot.ears import Ears, find_input_device
    names = [d["name"] for d in sd.query_devices()]
    print("devices:", names, file=sys.stderr)
    ears = Ears("nico_ears")
    rec = ears.record(int(sys.argv[1]))
    audio = rec.result(timeout_s=20)
    np.save(sys.argv[2], np.round(audio * 32768).astype(np.int16))
    print(sd.query_hostapis(sd.query_devices(find_input_device(sd, "nico_ears"))["hostapi"])["name"])
""")


def test_ears_hear_a_known_wav_through_real_portaudio_from_an_alsa_file_device(known_wav, tmp_path):
    wav, frames = known_wav
    home = tmp_path / "home"
    made = subprocess.run(["bash", str(REPO / "scripts/setup_audio_loopback.sh"), str(home), str(wav)],
                          capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f"could not set up the ALSA file device: {made.stderr.strip()}")
    assert made.stdout.strip() == "nico_ears" and (home / ".asoundrc").exists()
    n = len(frames) - 1000
    out = tmp_path / "heard.npy"
    run = subprocess.run([sys.executable, "-c", EARS_SCRIPT, str(n), str(out)], capture_output=True, text=True,
                         env=os.environ | {"HOME": str(home)}, timeout=60, cwd=REPO)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "ALSA"  # PortAudio's ALSA host API delivered them
    heard = np.load(out)
    assert heard.shape == (n, 2) and np.array_equal(heard, frames[:n]), "samples must arrive intact, in order"


def test_dry_run_audio_arrives_intact_and_in_order_across_shakes(backend, known_wav):
    _, frames = known_wav
    backend.load("rice-1")  # no rng: the file from its start
    a = backend.shake(ShakeCommand(0, 2.0, 1))
    b = backend.shake(ShakeCommand(90, 1.0, 2))
    heard = np.concatenate([_int16(a.audio), _int16(b.audio)])
    assert np.array_equal(heard, frames[: len(heard)])
    assert b.segments == ((0, SR), (SR, 2 * SR)) and a.audio.dtype == np.float32
    backend.load("rice-1", rng=np.random.default_rng(3))  # an rng draws where in the file the episode starts
    start = int(np.random.default_rng(3).integers(len(frames)))
    c = backend.shake(ShakeCommand(0, 1.0, 2))  # wraps around the end of the file
    assert np.array_equal(_int16(c.audio), frames[(start + np.arange(2 * SR)) % len(frames)])


def test_external_noise_is_mixed_in_at_noise_gain(known_wav):
    with NicoBackend(dummy_io=True, audio_file=known_wav[0], operator=lambda m: None, time_scale=FAST,
                     noise_gain=0.5, seed=0) as b:
        b.load("rice-1")
        rec = b.shake(ShakeCommand(0, 2.0, 1))
    assert not np.array_equal(_int16(rec.audio), known_wav[1][: SR // 2])


# ---- imports and the env --------------------------------------------------------------------------------
def test_pypot_and_sounddevice_are_imported_only_when_the_real_backend_is_asked_for():
    code = ("import sys, gymnasium as gym, nico_shake_env, nico_shake_env.backends, nico_shake_env.envs;"
            "print(sorted(m for m in ('pypot', 'sounddevice') if m in sys.modules))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"
    missing = ("import sys; sys.modules['pypot'] = None; sys.modules['pypot.robot'] = None\n"
               "from nico_shake_env.robot.arm import import_pypot\n"
               "try:\n    import_pypot()\nexcept ImportError as e:\n    print(e)")
    run = subprocess.run([sys.executable, "-c", missing], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert "pip install 'nico-shake[robot]'" in run.stdout and "apt-get install libportaudio2" in run.stdout


def test_both_env_checkers_pass_with_the_dry_run_robot_made_from_plain_arguments(known_wav):
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    # time scale 50: the checkers hand over 16 capsules; strokes then outrun pypot's 50 Hz dummy updates, which
    # delays them (the reach check waits) but does not change what the env observes
    env = gym.make("nico_shake_env:NicoShake-v1", backend="nico", capsules=["rice-1", "coins-2", "sand-3"],
                   backend_kwargs={"dummy_io": True, "audio_file": str(known_wav[0]), "operator": "none",
                                   "time_scale": 50})
    backend = env.unwrapped.backend
    assert env.spec.kwargs["backend_kwargs"]["operator"] == "none"  # plain data: env.spec can make it again
    env = env.unwrapped
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            gym_check_env(env, skip_render_check=True)
            sb3_check_env(env, warn=True)
        assert not caught, [str(w.message) for w in caught]
        obs, info = env.reset(seed=1, options={"capsule": "coins-2"})
        obs, reward, terminated, truncated, info = env.step(1)
        assert info["shakes"] == 1 and env.last_recording().joints["l_elbow_y"].max() > CFG.shake_low_deg
    finally:
        env.close()
    _assert_safe_and_released(backend)


# ---- the robot ------------------------------------------------------------------------------------------
real = pytest.mark.skipif(os.environ.get("NICO_REAL") != "1", reason="needs a real NICO: set NICO_REAL=1")


@pytest.mark.robot
@real
def test_real_nico_shakes_and_records_both_ears():
    with NicoBackend(audio_device=os.environ.get("NICO_EARS", "pulse")) as b:
        b.load("operator's choice")
        rec = b.shake(ShakeCommand(0, 1.0, 2))
        assert rec.audio.shape == (2 * SR, 2) and np.abs(rec.audio).max() > 0
        assert rec.joints["l_elbow_y"].max() - rec.joints["l_elbow_y"].min() > 20
    assert b.closed_at is not None



def test_the_recorder_records_a_dry_run_session_into_a_dataset(known_wav, tmp_path):
    from nico_shake_env.dataset import open_dataset
    from nico_shake_env.record import record

    options = {"dummy_io": True, "audio_file": known_wav[0], "operator": lambda message: None, "time_scale": FAST}
    record(tmp_path, backend="nico", capsules=["rice-1"], shakes=2, handovers=1, progress=False,
           backend_options=options)
    ds = open_dataset(tmp_path)
    assert [r.clip_id for r in ds.rows] == ["rice-1_h0_s00", "rice-1_h0_s01"]
    assert ds.info["backend"] == "nico" and ds.info["backend_settings"]["dummy_io"] is True
    assert ds.audio(1).shape == (30000, 2)
    with pytest.raises(ValueError, match="one local worker"):
        record(tmp_path / "x", backend="nico", workers=2, backend_options=options)
