"""The arm through pypot, behind our own safety layer.

Every target goes through :meth:`SafeArm.set_target`, which clamps it to the configured joint limits and caps
its speed; every move is checked: a joint that is not within ``reach_tolerance_deg`` of its target when its
time is up stops the whole arm (each joint holds where it is) and raises :class:`JointTimeoutError`.
"""

from __future__ import annotations

import json
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..commands import DUTY, ShakeCommand
from .config import RobotConfig

__all__ = ["JointTimeoutError", "MotionError", "SafeArm", "open_robot"]

MIN_SPEED_DEG_S = 1.0  # a Dynamixel moving speed of 0 means "as fast as you can": never send it
POLL_S = 0.005  # wall seconds between reads of the joints while moving

PYPOT_HINT = ("the real NICO backend needs pypot and sounddevice: pip install 'nico-shake[robot]' "
              "(and apt-get install libportaudio2 for PortAudio)")


class MotionError(RuntimeError):
    """The arm was stopped because something went wrong while it moved."""


class JointTimeoutError(MotionError):
    """A joint did not reach its target in time (blocked, overloaded, unpowered or disconnected)."""


def import_pypot():
    try:
        import pypot.robot
    except ImportError as e:
        raise ImportError(f"{PYPOT_HINT}; importing pypot failed: {e}") from e
    return pypot.robot


def open_robot(config: RobotConfig, *, dummy_io: bool = False, port: str | None = None,
               driver: str = "auto"):
    """A started pypot ``Robot`` for ``config``, and the object that owns it (a ``nicomotion.Motion`` or None).

    ``driver``: ``"pypot"`` builds it with ``pypot.robot.from_config`` (``use_dummy_io`` for the dry run);
    ``"nicomotion"`` lets NICO's own ``nicomotion.Motion`` open the bus and uses the pypot robot it holds;
    ``"auto"`` takes nicomotion when it is installed and the robot is real.
    """
    if driver not in ("auto", "pypot", "nicomotion"):
        raise ValueError(f"driver must be 'auto', 'pypot' or 'nicomotion', got {driver!r}")
    if driver != "pypot" and not dummy_io:
        try:
            from nicomotion import Motion
        except ImportError:
            if driver == "nicomotion":
                raise ImportError("driver='nicomotion' needs NICO's nicomotion package (NICO-software)") from None
        else:
            with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
                json.dump(config.pypot_config(port), f)
            motion = Motion.Motion(f.name, vrep=False)
            Path(f.name).unlink(missing_ok=True)
            return motion._robot, motion
    elif driver == "nicomotion":
        raise ValueError("the dry run (dummy_io=True) drives pypot's dummy controller; use driver='pypot'")
    robot_mod = import_pypot()
    robot = robot_mod.from_config(config.pypot_config(port), strict=True, use_dummy_io=dummy_io)
    return robot, None


class SafeArm:
    """Clamped, speed-capped, checked moves of a pypot ``Robot``.

    ``time_scale`` (dummy IO only) runs every move that many times faster in wall time: speeds sent to
    pypot are multiplied by it and waits divided by it; times and speeds reported are the robot's own.
    """

    def __init__(self, robot, config: RobotConfig, *, time_scale: float = 1.0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if not time_scale > 0:
            raise ValueError(f"time_scale must be positive, got {time_scale!r}")
        self.robot = robot
        self.config = config
        self.time_scale = float(time_scale)
        self._clock = clock
        self.clamped: list[tuple[str, float, float]] = []  # (joint, asked, sent): every clamp, for the log
        missing = [n for n in config.limits if not hasattr(robot, n)]
        if missing:
            raise ValueError(f"the robot has no motors {missing}; it has {[m.name for m in robot.motors]}")

    # ---- single joints --------------------------------------------------------------------------------
    def motor(self, name: str):
        if name not in self.config.limits:
            raise ValueError(f"{name!r} is not a joint of the NICO config; joints: {sorted(self.config.limits)}")
        return getattr(self.robot, name)

    def clamp(self, name: str, deg: float) -> float:
        if not np.isfinite(deg):
            raise ValueError(f"target for {name} is not a finite angle: {deg!r}")
        lo, hi = self.config.limits[name]
        sent = float(min(max(deg, lo), hi))
        if sent != deg:
            self.clamped.append((name, float(deg), sent))
        return sent

    def cap_speed(self, name: str, speed_deg_s: float) -> float:
        """``speed_deg_s`` limited to [MIN_SPEED_DEG_S, the joint's cap], in robot deg/s."""
        return float(min(max(abs(speed_deg_s), MIN_SPEED_DEG_S), self.config.max_speed_deg_s[name]))

    def set_target(self, name: str, deg: float, speed_deg_s: float) -> tuple[float, float]:
        """Send one goal (clamped) at one speed (capped); returns what was sent (deg, robot deg/s)."""
        target, speed = self.clamp(name, deg), self.cap_speed(name, speed_deg_s)
        m = self.motor(name)
        m.moving_speed = speed * self.time_scale
        m.goal_position = target
        return target, speed

    def position(self, name: str) -> float:
        return float(self.motor(name).present_position)

    def positions(self, names=None) -> dict[str, float]:
        return {n: self.position(n) for n in (names or self.config.limits)}

    # ---- whole arm ------------------------------------------------------------------------------------
    def torque(self, on: bool) -> None:
        """Torque on (stiff) or off (compliant: the arm falls if nothing holds it)."""
        for name in self.config.limits:
            self.motor(name).compliant = not on

    def stop(self) -> None:
        """Every joint holds where it is now."""
        for name in self.config.limits:
            m = self.motor(name)
            try:
                m.goal_position = m.present_position
            except Exception:  # noqa: BLE001  (stopping must try every joint)
                pass

    def now(self) -> float:
        """Robot seconds (wall seconds times ``time_scale``)."""
        return self._clock() * self.time_scale

    def sleep(self, robot_s: float) -> None:
        if robot_s > 0:
            time.sleep(robot_s / self.time_scale)

    def move(self, targets: dict[str, float], speed_deg_s: float | None = None, *, check: bool = True,
             timeout_s: float | None = None, poll: Callable[[], None] | None = None) -> dict[str, float]:
        """Move to ``targets`` (all joints at once, each at ``speed_deg_s`` or the pose speed) and wait.

        With ``check`` every joint must get within the tolerance by the time its move needs plus the grace
        (at most ``timeout_s``, default the config's ``pose_timeout_s``); without it (fingers closing on a
        capsule stop short by design) the move just waits that long. Returns the positions read at the end.
        """
        cfg = self.config
        speed = cfg.pose_speed_deg_s if speed_deg_s is None else speed_deg_s
        sent, need = {}, 0.0
        for name, deg in targets.items():
            target, v = self.set_target(name, deg, speed)
            sent[name] = target
            need = max(need, abs(self.position(name) - target) / v)
        limit = cfg.pose_timeout_s if timeout_s is None else timeout_s
        deadline = self.now() + min(need + cfg.reach_grace_s * self.time_scale, limit)
        while True:
            if poll is not None:
                poll()
            now = self.positions(sent)
            off = {n: now[n] - sent[n] for n in sent if abs(now[n] - sent[n]) > cfg.reach_tolerance_deg}
            if not off:
                return now
            if self.now() >= deadline:
                if not check:
                    return now
                self.stop()
                raise JointTimeoutError(
                    "joints did not reach their targets in time and the arm was stopped: "
                    + ", ".join(f"{n} at {now[n]:.1f} deg, target {sent[n]:.1f}" for n in off))
            time.sleep(POLL_S)

    def shake(self, command: ShakeCommand, poll: Callable[[], None] | None = None):
        """Whip the elbow ``command.count`` times between the shake poses; the wrist must already be tilted.

        Each stroke (half a shake) has ``0.5 / f`` robot seconds; the elbow moves at the speed that covers
        the stroke in ``DUTY`` of that time (``2 * stroke * f / DUTY``, as the simulator), then holds until
        the slot ends. Returns (times_s, {joint: degrees}) read back from the joints, times from the start.
        """
        cfg, elbow = self.config, self.config.elbow
        low, high = cfg.shake_low_deg, cfg.shake_high_deg
        slot = 0.5 / command.frequency_hz
        speed = abs(high - low) / (DUTY * slot)
        joints = (elbow, cfg.wrist)
        times, log = [], {n: [] for n in joints}
        t0 = self.now()
        for k in range(2 * command.count):
            target, _ = self.set_target(elbow, high if k % 2 == 0 else low, speed)
            slot_end = t0 + (k + 1) * slot
            deadline = slot_end + cfg.reach_grace_s * self.time_scale
            reached = False
            while True:
                if poll is not None:
                    poll()
                t = self.now()
                pos = self.positions(joints)
                times.append(t - t0)
                for n in joints:
                    log[n].append(pos[n])
                reached = reached or abs(pos[elbow] - target) <= cfg.reach_tolerance_deg
                if reached and t >= slot_end:
                    break
                if not reached and t >= deadline:
                    self.stop()
                    raise JointTimeoutError(
                        f"{elbow} did not reach {target:.1f} deg within stroke {k + 1} of {command} "
                        f"(it is at {pos[elbow]:.1f} deg): the arm was stopped")
                time.sleep(POLL_S)
        return np.asarray(times), {n: np.asarray(v) for n, v in log.items()}
