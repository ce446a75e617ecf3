"""The real NICO: pypot drives the left arm, PortAudio records the two ear microphones.

``NicoBackend()`` opens the Dynamixel bus (``port="auto"`` scans for it) with the shipped configuration
``assets/nico_robot/nico_left_arm.json`` and records from the first input device whose name contains
``"pulse"``. ``NicoBackend(dummy_io=True, audio_file=PATH)`` is the dry run: the same code drives pypot's
dummy controller (``use_dummy_io``) and records ``PATH`` through PortAudio from an ALSA ``file`` device, so a
session can be rehearsed, and the backend tested, without a robot. See docs/real_robot.md.

pypot and sounddevice are imported only here, when this backend is made (``pip install 'nico-shake[robot]'``).
"""

from __future__ import annotations

import atexit
import math
import select
import sys
import weakref
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ..audio.mixing import ExternalNoise
from ..capsules import CAPSULES, Capsule
from ..commands import DUTY, WRIST_SPEED_RAD_S, ShakeCommand
from ..recording import SAMPLE_RATE, Recording, segments
from ..robot.arm import JointTimeoutError, MotionError, SafeArm, open_robot
from ..robot.config import RobotConfig
from ..robot.ears import AudioOverflowError, Ears, file_device

__all__ = ["AudioOverflowError", "JointTimeoutError", "MotionError", "NicoBackend", "console_operator"]


def console_operator(timeout_s: float = 120.0) -> Callable[[str], None]:
    """The default operator: print the request and wait for Enter on the console, at most ``timeout_s``."""

    def ask(message: str) -> None:
        print(f"\n[NICO] {message}\n       press Enter when done (Ctrl-C aborts)", flush=True)
        if not sys.stdin or not sys.stdin.readable():
            raise TimeoutError("no console to ask the operator on: pass operator=<callback> to NicoBackend")
        ready, _, _ = select.select([sys.stdin], [], [], timeout_s)
        if not ready:
            raise TimeoutError(f"the operator did not confirm within {timeout_s:.0f} s: {message}")
        if not sys.stdin.readline():
            raise TimeoutError("the console closed before the operator confirmed (no input)")

    return ask


class NicoBackend:
    """The NICO humanoid, or its dry run.

    Parameters
    ----------
    config : path or dict, optional
        NICO configuration (pypot's format plus a ``nico_shake`` section); default the shipped one.
    dummy_io : bool
        Drive pypot's dummy controller instead of the Dynamixel bus (the dry run).
    audio_file : path, optional
        Record this 48 kHz file (mono or stereo) instead of the ears, through PortAudio from an ALSA ``file``
        device. Each ``load(capsule, rng)`` starts at a point drawn from ``rng``; without ``rng`` at the start.
    audio_device : str
        Substring of the ears' PortAudio input device name (ignored with ``audio_file``).
    port : str, optional
        Serial port of the Dynamixel bus (default: the config's, ``"auto"``).
    driver : ``"auto"``, ``"pypot"`` or ``"nicomotion"``
        Who opens the bus; ``"auto"`` is NICO's ``nicomotion.Motion`` when installed, else pypot.
    operator : ``"console"``, ``"none"`` or callable(str)
        Asked to put a capsule into the hand; it returns once done and raises to abort. ``"console"`` (the
        default): a prompt that waits ``operator_timeout_s`` for Enter; ``"none"``: no one is asked (the dry run,
        or a capsule that stays in the hand).
    time_scale : float
        Dummy IO only: run moves this many times faster in wall time (tests); audio is not affected.
    noise_gain, noise_dir :
        External noise mixed into what the ears heard, as the simulator does.
    seed : int, optional
        Seeds the Generator used for noise and the dry run's audio when ``load`` is given none.
    """

    name = "nico"
    sample_rate = SAMPLE_RATE
    sim_version = None  # real audio
    handover = None  # every load is a new hand-over
    capsule_ids = tuple(c.id for c in CAPSULES)  # the paper's set, as labels for what the operator hands over

    def __init__(
        self,
        config: str | Path | dict | None = None,
        *,
        dummy_io: bool = False,
        audio_file: str | Path | None = None,
        audio_device: str = "pulse",
        port: str | None = None,
        driver: str = "auto",
        operator: str | Callable[[str], None] = "console",
        operator_timeout_s: float = 120.0,
        time_scale: float = 1.0,
        noise_gain: float = 0.0,
        noise_dir: str | Path | None = None,
        seed: int | None = None,
    ) -> None:
        if time_scale != 1.0 and not dummy_io:
            raise ValueError("time_scale is for the dry run (dummy_io=True) only: the real arm moves in real time")
        self.config = RobotConfig.load(config)
        self.dummy_io = bool(dummy_io)
        self.noise = ExternalNoise(noise_gain, noise_dir)
        self._rng = np.random.default_rng(seed)
        self._operator = _operator(operator, operator_timeout_s)
        self._robot = self._owner = self.arm = self._ears = self._file = None
        self._file_audio: np.ndarray | None = None
        self._cursor = 0
        self._loaded: str | None = None
        self._closed = False
        self.closed_at: dict[str, float] | None = None  # joint positions read when close() had reached the safe pose
        try:
            if audio_file is not None:
                self._file_audio = _read_audio(audio_file)
                self._file = file_device(self.sample_rate)
                self._ears = Ears(self._file.name, self.sample_rate)
            else:
                self._ears = Ears(audio_device, self.sample_rate)
            self._robot, self._owner = open_robot(self.config, dummy_io=dummy_io, port=port, driver=driver)
            self.arm = SafeArm(self._robot, self.config, time_scale=time_scale)
            self.arm.torque(True)
            self.arm.move(self.config.poses["safe"])
        except BaseException:
            self.close()
            raise
        ref = weakref.ref(self)
        self._atexit = lambda: (b := ref()) is not None and b.close()
        atexit.register(self._atexit)

    # ---- the backend interface ------------------------------------------------------------------------
    @property
    def settings(self) -> dict:
        """What a dataset recorded from this backend must say about it."""
        return {"noise_gain": self.noise.gain, "robot_config": self.config.source, "dummy_io": self.dummy_io,
                "audio_file": self._file is not None}

    def check_commands(self, commands: Sequence[ShakeCommand], capsule_ids: Sequence[str] | None = None) -> None:
        """Refuse commands that would drive the elbow above its speed cap in the robot configuration."""
        cfg = self.config
        for command in commands:
            need = abs(cfg.shake_high_deg - cfg.shake_low_deg) * 2 * command.frequency_hz / DUTY
            if need > cfg.max_speed_deg_s[cfg.elbow]:
                raise ValueError(f"{command} needs {cfg.elbow} at {need:.0f} deg/s, above its cap of "
                                 f"{cfg.max_speed_deg_s[cfg.elbow]:.0f} deg/s in {cfg.source}: refused")

    def load(self, capsule_or_id: Capsule | str, rng: np.random.Generator | None = None, *,
             noise_gain: float | None = None, handover: int | None = None) -> None:
        """The handover: open the hand, ask the operator to put the capsule in, close the hand, raise it to the ear."""
        self._check_open()
        capsule_id = capsule_or_id.id if isinstance(capsule_or_id, Capsule) else str(capsule_or_id)
        if rng is not None:
            self._rng = rng
        if noise_gain is not None:
            self.noise.gain = noise_gain
        if self._file_audio is not None:
            self._cursor = int(rng.integers(len(self._file_audio))) if rng is not None else 0
        cfg, arm = self.config, self.arm
        self._loaded = None
        try:
            arm.move(cfg.poses["handover"])
            arm.move(cfg.poses["hand_open"], cfg.hand_speed_deg_s)
            self._operator(f"put capsule {capsule_id!r} into NICO's open left hand")
            for finger in cfg.fingers:
                arm.motor(finger).torque_limit = cfg.grip_torque_limit
            arm.move(cfg.poses["hand_closed"], cfg.hand_speed_deg_s, check=False)  # the capsule stops the fingers short
            arm.move(cfg.poses["ear"])
            arm.move({cfg.elbow: cfg.shake_low_deg, cfg.wrist: cfg.wrist_deg(0.0)})
        except BaseException:
            arm.stop()
            raise
        self._loaded = capsule_id

    def shake(self, command: ShakeCommand) -> Recording:
        """Tilt the wrist, whip the elbow ``command.count`` times and return what the ears heard meanwhile."""
        self._check_open()
        if not isinstance(command, ShakeCommand):
            raise TypeError(f"shake needs a ShakeCommand, got {type(command).__name__}")
        command = ShakeCommand(command.angle_deg, command.frequency_hz, command.count)  # range check, again
        if self._loaded is None:
            raise RuntimeError("NicoBackend.shake called before load(capsule)")
        self.check_commands([command])
        cfg, arm, sr = self.config, self.arm, self.sample_rate
        n = int(round(command.duration_s * sr))
        try:
            arm.move({cfg.wrist: cfg.wrist_deg(command.angle_deg), cfg.elbow: cfg.shake_low_deg},
                     math.degrees(WRIST_SPEED_RAD_S))
            if self._file is not None:
                self._file.feed(self._next_file_audio(n))
            recorder = self._ears.record(n)
            try:
                times, joints = arm.shake(command, poll=recorder.check)
                audio = recorder.result(timeout_s=command.duration_s + 5.0)
            finally:
                recorder.close()
        except BaseException:
            arm.stop()
            raise
        audio = self.noise.mix(audio, self._rng, sr)
        bounds = [min(int(round(i * sr / command.frequency_hz)), n) for i in range(command.count + 1)]
        bounds[-1] = n
        return Recording(
            audio=np.ascontiguousarray(audio, dtype=np.float32),
            sample_rate=sr,
            segments=segments(bounds),
            command=command,
            joints={name: v.astype(np.float64) for name, v in joints.items()},
            joint_times_s=times,
            capsule_id=None,  # the robot does not know what the operator put in its hand
        )

    def render(self) -> None:
        """The robot has no simulated scene to show."""
        return None

    def close(self) -> None:
        """Back to the safe pose, torque off, bus and streams closed; safe to call twice and after errors."""
        if self._closed:
            return
        self._closed = True
        if getattr(self, "_atexit", None) is not None:
            atexit.unregister(self._atexit)
        try:
            if self.arm is not None:
                self.arm.stop()
                self.arm.move(self.config.poses["safe"])
                self.closed_at = self.arm.positions()
        finally:
            try:
                if self.arm is not None:
                    self.arm.torque(False)
            finally:
                if self._owner is not None and hasattr(self._owner, "cleanup"):
                    self._owner.cleanup()
                elif self._robot is not None:
                    self._robot.close()
                for part in (self._ears, self._file):
                    if part is not None:
                        part.close()

    def __enter__(self) -> NicoBackend:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ---- internals ------------------------------------------------------------------------------------
    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("this NicoBackend is closed")

    def _next_file_audio(self, n: int) -> np.ndarray:
        audio = self._file_audio
        idx = (self._cursor + np.arange(n)) % len(audio)
        self._cursor = int((self._cursor + n) % len(audio))
        return audio[idx]


def _operator(operator: str | Callable[[str], None], timeout_s: float) -> Callable[[str], None]:
    """The operator callback named by ``operator`` (``"console"`` or ``"none"``), or ``operator`` itself."""
    if callable(operator):
        return operator
    if operator == "console":
        return console_operator(timeout_s)
    if operator == "none":
        return lambda message: None
    raise ValueError(f"operator must be 'console', 'none' or a callable, got {operator!r}")


def _read_audio(path: str | Path) -> np.ndarray:
    import soundfile as sf

    audio, sr = sf.read(str(path), dtype="int16", always_2d=True)
    if sr != SAMPLE_RATE:
        raise ValueError(f"audio_file {path} is at {sr} Hz; the ears record {SAMPLE_RATE} Hz: resample it first")
    if audio.shape[1] == 1:
        audio = np.repeat(audio, 2, axis=1)
    elif audio.shape[1] != 2:
        raise ValueError(f"audio_file {path} has {audio.shape[1]} channels; it must be mono or stereo")
    if not len(audio):
        raise ValueError(f"audio_file {path} is empty")
    return audio

