"""An SO-101 driven by end-effector targets, as a LeRobot policy drives it
(a pick and place: above the object, down, close, up, across, down, open),
each target solved by armctl's IK and moved through the safe path (keep-out
zones, clamps, the gripper at its current limit). The simulated arm unless
a port is given (LeRobot's follower port, e.g. /dev/ttyACM0):

    python examples/python/so101_ee.py [--port /dev/ttyACM0]
"""

import argparse
from pathlib import Path
from typing import Literal, Optional

import armctl

CONFIG = Path(__file__).resolve().parents[2] / "config" / "so101.toml"

# (x, y, z) metres in the arm's base frame, and the gripper there.
PICK = (0.22, 0.08, 0.06)
PLACE = (0.22, -0.08, 0.06)
LIFT_M = 0.06


def above(p: tuple[float, float, float]) -> tuple[float, float, float]:
    return (p[0], p[1], p[2] + LIFT_M)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--config", default=str(CONFIG))
    parser.add_argument("--port", help="the follower's serial port (default: the simulated arm)")
    args = parser.parse_args()
    plan: list[tuple[str, tuple[float, float, float], Optional[Literal["open", "close"]]]] = [
        ("above the object", above(PICK), "open"),
        ("down to it", PICK, None),
        ("grasp", PICK, "close"),
        ("lift", above(PICK), None),
        ("across", above(PLACE), None),
        ("down", PLACE, None),
        ("release", PLACE, "open"),
        ("up", above(PLACE), None),
    ]
    with armctl.Arm.open(args.config, port=args.port, dry_run=args.port is None) as arm:
        for step, target, grip in plan:
            # strict: a target out of reach is refused before anything moves.
            moved = arm.reach(target, wait=True, strict=True)
            line = f"{step:<17} ({target[0]:.3f}, {target[1]:.3f}, {target[2]:.3f}) m: {moved.measured_error_mm:.2f} mm off"
            if grip is not None:
                line += f", gripper {arm.grip(grip, wait=True)}"
            print(line)
        arm.home(wait=True)
        print("home")


if __name__ == "__main__":
    main()
