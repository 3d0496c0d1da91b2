"""Fixtures of the armctl package's tests: the repository's configs, and a
state folder of each test's own for the simulated arms dry runs remember."""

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
