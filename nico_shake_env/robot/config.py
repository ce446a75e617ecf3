"""The NICO configuration: pypot's motor description plus this project's poses and safety limits.

The file is pypot's JSON format (``controllers``, ``motorgroups``, ``motors``) with one extra section,
``nico_shake``, that pypot ignores. The shipped one is ``assets/nico_robot/nico_left_arm.json``.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

__all__ = ["DEFAULT_CONFIG", "RobotConfig"]

DEFAULT_CONFIG = "nico_left_arm.json"
_REQUIRED_POSES = ("safe", "handover", "ear", "hand_open", "hand_closed")


@dataclass(frozen=True)
class RobotConfig:
    """A validated NICO configuration (see the shipped JSON for what each entry means)."""

    pypot: dict
    source: str
    elbow: str
    wrist: str
    fingers: tuple[str, ...]
    limits: dict[str, tuple[float, float]]
    poses: dict[str, dict[str, float]]
    shake_low_deg: float
    shake_high_deg: float
    wrist_zero_deg: float
    wrist_sign: float
    grip_torque_limit: float
    pose_speed_deg_s: float
    hand_speed_deg_s: float
    max_speed_deg_s: dict[str, float]
    reach_tolerance_deg: float
    reach_grace_s: float
    pose_timeout_s: float

    @classmethod
    def load(cls, path: str | Path | dict | None = None) -> RobotConfig:
        """Read ``path`` (a JSON file or an already parsed dict); ``None`` is the shipped NICO config."""
        if isinstance(path, dict):
            raw, source = copy.deepcopy(path), "<dict>"
        else:
            if path is None:
                ref = resources.files("nico_shake_env") / "assets" / "nico_robot" / DEFAULT_CONFIG
                text, source = ref.read_text(), str(ref)
            else:
                text, source = Path(path).read_text(), str(path)
            raw = json.loads(text)
        return cls._from_dict(raw, source)

    @classmethod
    def _from_dict(cls, raw: dict, source: str) -> RobotConfig:
        def bad(msg: str) -> ValueError:
            return ValueError(f"NICO config {source}: {msg}")

        for key in ("controllers", "motorgroups", "motors", "nico_shake"):
            if key not in raw:
                raise bad(f"missing section {key!r}")
        motors, ours = raw["motors"], raw["nico_shake"]
        limits = {}
        for name, m in motors.items():
            for key in ("id", "type", "orientation", "offset", "angle_limit"):
                if key not in m:
                    raise bad(f"motor {name!r} has no {key!r}")
            lo, hi = (float(v) for v in m["angle_limit"])
            if not lo < hi:
                raise bad(f"motor {name!r} angle_limit {m['angle_limit']} is not [low, high]")
            limits[name] = (lo, hi)
        ids = [m["id"] for m in motors.values()]
        if len(set(ids)) != len(ids):
            raise bad(f"motor ids are not unique: {sorted(ids)}")

        def joint(name: str) -> str:
            if name not in motors:
                raise bad(f"joint {name!r} is not among the motors {sorted(motors)}")
            return name

        elbow, wrist = joint(ours["elbow"]), joint(ours["wrist"])
        fingers = tuple(joint(f) for f in ours["fingers"])
        poses = {}
        for pose in _REQUIRED_POSES:
            if pose not in ours.get("poses", {}):
                raise bad(f"nico_shake.poses has no {pose!r} pose")
        for pose, targets in ours["poses"].items():
            poses[pose] = {}
            for name, deg in targets.items():
                lo, hi = limits[joint(name)]
                if not (math.isfinite(deg) and lo <= deg <= hi):  # a pose must be reachable as written
                    raise bad(f"pose {pose!r} puts {name} at {deg} deg, outside its limits [{lo}, {hi}]")
                poses[pose][name] = float(deg)
        low, high = (float(v) for v in ours["shake"][elbow])
        lo, hi = limits[elbow]
        if not (lo <= min(low, high) and max(low, high) <= hi and low != high):
            raise bad(f"shake poses {elbow} {low} -> {high} leave its limits [{lo}, {hi}]")
        wlo, whi = limits[wrist]
        zero, sign = float(ours.get("wrist_zero_deg", 0.0)), float(ours.get("wrist_sign", 1))
        if sign not in (1.0, -1.0):
            raise bad(f"wrist_sign must be 1 or -1, got {sign}")
        for angle in (0.0, 90.0):  # the whole ShakeCommand.angle_deg range must fit in the wrist's limits
            if not wlo <= zero + sign * angle <= whi:
                raise bad(f"a wrist tilt of {angle} deg puts {wrist} at {zero + sign * angle}, outside [{wlo}, {whi}]")
        caps = {name: float(ours["max_speed_deg_s"].get(name, 60.0)) for name in motors}
        if any(not 0 < v <= 400 for v in caps.values()):
            raise bad(f"max_speed_deg_s must be in (0, 400] deg/s, got {caps}")
        pypot = {k: raw[k] for k in ("controllers", "motorgroups", "motors")}
        return cls(
            pypot=pypot, source=source, elbow=elbow, wrist=wrist, fingers=fingers, limits=limits, poses=poses,
            shake_low_deg=low, shake_high_deg=high, wrist_zero_deg=zero, wrist_sign=sign,
            grip_torque_limit=float(ours.get("grip_torque_limit_percent", 40)),
            pose_speed_deg_s=float(ours.get("pose_speed_deg_s", 40)),
            hand_speed_deg_s=float(ours.get("hand_speed_deg_s", 100)), max_speed_deg_s=caps,
            reach_tolerance_deg=float(ours.get("reach_tolerance_deg", 3.0)),
            reach_grace_s=float(ours.get("reach_grace_s", 0.25)),
            pose_timeout_s=float(ours.get("pose_timeout_s", 8.0)),
        )

    def pypot_config(self, port: str | None = None) -> dict:
        """A fresh copy of the pypot part (pypot edits what it is given), with ``port`` set if given."""
        cfg = copy.deepcopy(self.pypot)
        if port is not None:
            for c in cfg["controllers"].values():
                c["port"] = port
        return cfg

    def wrist_deg(self, angle_deg: float) -> float:
        """The wrist joint angle for ``ShakeCommand.angle_deg``."""
        return self.wrist_zero_deg + self.wrist_sign * angle_deg
