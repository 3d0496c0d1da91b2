"""A tracking loop: the tool point follows a target that moves with time
(a circle), a new goal every 10 ms (100 Hz), each solved warm from the last
and sent through the safe path. Dry run unless a port is given:

    python examples/python/tracking.py [--port /dev/ttyUSB0] [--seconds 5]
"""

import argparse
import math
import time
from pathlib import Path

import armctl

CONFIG = Path(__file__).resolve().parents[2] / "config" / "arm.toml"
RATE_HZ = 100.0


def target_at(t: float) -> tuple[float, float, float]:
    """A circle of 4 cm radius in a plane above the table, once in 4 s."""
    a = 2 * math.pi * t / 4.0
    return (0.22 + 0.04 * math.cos(a), 0.04 * math.sin(a), 0.18)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--config", default=str(CONFIG))
    parser.add_argument("--port", help="a serial port (default: the simulated arm)")
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    with armctl.Arm.open(args.config, port=args.port, dry_run=args.port is None) as arm:
        # Ease to the circle's start first, and wait there.
        arm.reach(target_at(0.0), wait=True)
        period = 1.0 / RATE_HZ
        start = time.monotonic()
        cycles, worst_mm, late = 0, 0.0, 0
        while (now := time.monotonic() - start) < args.seconds:
            moved = arm.reach(target_at(now))
            if moved.solution is not None:
                worst_mm = max(worst_mm, moved.solution.error_mm)
            cycles += 1
            due = start + cycles * period
            wait = due - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            else:
                late += 1
        elapsed = time.monotonic() - start
        print(
            f"{cycles} goals in {elapsed:.2f} s ({cycles / elapsed:.1f} Hz), "
            f"worst solve error {worst_mm:.3f} mm, {late} late"
        )
        # Follow the last goal, and say where the tool point came.
        arrived = arm.reach(target_at(elapsed), wait=True)
        print(f"measured error at the end: {arrived.measured_error_mm:.3f} mm")


if __name__ == "__main__":
    main()
