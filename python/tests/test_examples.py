"""The examples in examples/python run, on the simulated arm."""

import re
import subprocess
import sys

from conftest import REPO


def run(name: str, *args: str) -> str:
    out = subprocess.run(
        [sys.executable, str(REPO / "examples" / "python" / name), *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_the_tracking_loop_keeps_its_rate() -> None:
    out = run("tracking.py", "--seconds", "1.5")
    rate = re.search(r"\(([\d.]+) Hz\)", out)
    assert rate and float(rate.group(1)) > 90.0, out
    end = re.search(r"measured error at the end: ([\d.]+) mm", out)
    assert end and float(end.group(1)) < 1.0, out


def test_the_status_printer_shows_every_servo() -> None:
    out = run("status.py", "--times", "2")
    rows = [line for line in out.splitlines() if re.match(r"\s+\d+\s+\w", line)]
    assert len(rows) == 12, out
    assert "gripper" in out and "STS3215" in out


def test_the_so101_picks_and_places_by_end_effector_targets() -> None:
    out = run("so101_ee.py")
    steps = [line for line in out.splitlines() if " mm off" in line]
    assert len(steps) == 8, out
    for line in steps:
        off = re.search(r"([\d.]+) mm off", line)
        assert off and float(off.group(1)) < 1.0, line
    assert "gripper closed" in out or "gripper holding" in out
    assert out.rstrip().endswith("home")
