"""The optik peer for `cargo bench --bench ik` (pose goals side by side).

Run by the bench, not by hand: argv is URDF BASE_LINK EE_LINK; stdin has one
goal per line, the tool's 4x4 transform in the base frame, row-major (16
numbers). For each goal it prints "reached micros": optik's `ik` from the
zero pose, single-threaded, timed around the call alone, and reached when
optik's own forward kinematics puts the tool within 0.1 mm and 0.1 degrees.

optik refuses a URDF that has a continuous joint anywhere, even off the
chain (the Interbotix gripper's prop), so such joints are made fixed in a
temporary copy first: none lies between the base and the tool.
"""

import math
import os
import sys
import tempfile
import time

import optik

TOL_M = 1e-4
TOL_RAD = math.radians(0.1)


def angle_between(a, b):
    """The angle of the rotation a^T b, radians (3x3 row-major lists)."""
    trace = sum(a[k][i] * b[k][i] for i in range(3) for k in range(3))
    return math.acos(max(-1.0, min(1.0, (trace - 1.0) / 2.0)))


def main():
    urdf, base, ee = sys.argv[1:4]
    with open(urdf, encoding="utf-8") as f:
        text = f.read().replace('type="continuous"', 'type="fixed"')
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(text)
        path = f.name
    try:
        robot = optik.Robot.from_urdf_file(path, base, ee)
    finally:
        os.unlink(path)
    robot.set_parallelism(1)
    # The loosest tolerance on its cost that meets 0.1 mm and 0.1 degrees
    # on these arms (with its default it met them on 6 of 300 goals here).
    config = optik.SolverConfig(tol_f=1e-8)
    zero = [0.0] * robot.num_positions()
    for line in sys.stdin:
        v = [float(x) for x in line.split()]
        target = [v[0:4], v[4:8], v[8:12], v[12:16]]
        t0 = time.perf_counter()
        found = robot.ik(config, target, zero)
        micros = (time.perf_counter() - t0) * 1e6
        reached = False
        if found is not None:
            got = robot.fk(found[0])
            dp = math.dist([got[i][3] for i in range(3)], [target[i][3] for i in range(3)])
            rot_got = [row[:3] for row in got[:3]]
            rot_want = [row[:3] for row in target[:3]]
            reached = dp <= TOL_M and angle_between(rot_got, rot_want) <= TOL_RAD
        print(int(reached), f"{micros:.1f}", flush=False)


if __name__ == "__main__":
    main()
