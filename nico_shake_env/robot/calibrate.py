"""Read NICO's arm with the torque off, to calibrate the poses of the configuration.

    python -m nico_shake_env.robot.calibrate [--config FILE] [--port /dev/ttyUSB0] [--dummy-io]

The arm goes limp (support it!). Move it by hand into a pose (ear, handover, safe, elbow low/high) and
press Enter: the joint angles are printed as a JSON fragment for the ``nico_shake.poses`` section.
Ctrl-C or an empty line after ``q`` ends.
"""

from __future__ import annotations

import argparse
import json

from ..cli import ArgumentParser, refuses_bad_input
from .arm import SafeArm, open_robot
from .config import RobotConfig


@refuses_bad_input
def main(argv: list[str] | None = None) -> None:
    p = ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", help="NICO config JSON (default: the shipped one)")
    p.add_argument("--port", help="Dynamixel serial port (default: the config's, 'auto')")
    p.add_argument("--dummy-io", action="store_true", help="pypot's dummy controller (to try the tool)")
    p.add_argument("--driver", default="auto", choices=["auto", "pypot", "nicomotion"])
    args = p.parse_args(argv)
    config = RobotConfig.load(args.config)
    robot, owner = open_robot(config, dummy_io=args.dummy_io, port=args.port, driver=args.driver)
    arm = SafeArm(robot, config)
    try:
        input("The arm will go limp: hold it, then press Enter.")
        arm.torque(False)
        while True:
            name = input("Pose it by hand; type a pose name and Enter to read it (q quits): ").strip()
            if name in ("q", "quit"):
                break
            pose = {n: round(v, 1) for n, v in arm.positions().items()}
            print(json.dumps({name or "pose": pose}))
    except (KeyboardInterrupt, EOFError):
        pass
    finally:
        arm.torque(False)
        (owner.cleanup if owner is not None and hasattr(owner, "cleanup") else robot.close)()


if __name__ == "__main__":
    main()
