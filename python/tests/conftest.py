"""Fixtures of the armctl package's tests: the repository's configs, and a
state folder of each test's own for the simulated arms dry runs remember."""

import time
from pathlib import Path
from typing import Iterator

import pytest

import armctl

REPO = Path(__file__).resolve().parents[2]
ARM = str(REPO / "config" / "arm.toml")
SO101 = str(REPO / "config" / "so101.toml")


@pytest.fixture(autouse=True)
def own_state(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Dry runs remember their arm here, not in the user's state folder."""
    monkeypatch.setenv("ARMCTL_STATE_DIR", str(tmp_path / "state"))


@pytest.fixture
def so101() -> armctl.Config:
    return armctl.Config.load(SO101)


@pytest.fixture
def desk() -> armctl.Config:
    return armctl.Config.load(ARM)


@pytest.fixture
def sim() -> Iterator[armctl.Sim]:
    with armctl.Sim(SO101) as s:
        yield s


def ticks_of(sim: armctl.Sim) -> dict[int, tuple[int, int, str]]:
    """Each simulated servo's (position, goal, torque), read off the
    simulator itself (its console's `list`), not through armctl's bus."""
    out: dict[int, tuple[int, int, str]] = {}
    for line in sim.console("list").splitlines()[1:]:
        words = line.split()
        if len(words) >= 6 and words[0].isdigit():
            out[int(words[0])] = (int(words[4]), int(words[5]), words[3])
    return out


def wait_moving(sim: armctl.Sim, servo: int, by: int = 100) -> None:
    """Waits (5 s at most) until `servo` has moved `by` ticks from where it
    stands now, on the simulator itself: a move under way, however loaded
    the machine."""
    start = ticks_of(sim)[servo][0]
    deadline = time.monotonic() + 5
    while abs(ticks_of(sim)[servo][0] - start) < by:
        assert time.monotonic() < deadline, f"servo {servo} never moved from {start}"
        time.sleep(0.01)
