"""Type stubs of armctl's extension module. Angles are degrees, lengths metres."""

from os import PathLike
from typing import Any, Literal, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt
from typing_extensions import Self, final

__version__: str
__all__ = [
    "Arm",
    "ArmctlError",
    "BusError",
    "Config",
    "ConfigError",
    "Dof",
    "Fk",
    "KeepOut",
    "Move",
    "NotReached",
    "PortError",
    "ServoFault",
    "ServoStatus",
    "Sim",
    "Solution",
    "Solutions",
    "__version__",
    "record",
    "replay",
    "scan",
    "teleop",
]

_Path = Union[str, PathLike[str]]
_Vec3 = Union[Sequence[float], npt.NDArray[np.floating]]
_Quat = Union[Sequence[float], npt.NDArray[np.floating]]
_Angles = Mapping[str, float]

class ArmctlError(Exception):
    """The base of every error armctl raises (bad arguments raise ValueError or TypeError)."""

class ConfigError(ArmctlError):
    """A config that cannot be used: the file, line, column, key and the rule broken."""

    file: Optional[str]
    line: Optional[int]
    column: Optional[int]
    key: Optional[str]
    message: Optional[str]

class BusError(ArmctlError):
    """The bus failed; `servo_id` where one is to blame."""

    servo_id: Optional[int]
    dof: Optional[str]
    hint: Optional[str]

class ServoFault(BusError):
    """A servo is to blame (a hardware error, missing, the wrong model). The arm was stopped."""

class PortError(ArmctlError):
    """A port that could not be opened, and what to do."""

    path: Optional[str]
    reason: Optional[str]
    hint: Optional[str]

class KeepOut(ArmctlError):
    """A goal refused by the config's keep-out zones. Nothing was sent."""

    zone: Optional[str]

class NotReached(ArmctlError):
    """With strict=True: the target is out of reach. Nothing was sent."""

    solution: Optional[Solution]

@final
class Dof:
    """One DOF of a config: its joint, axis, limits, home and servo."""

    @property
    def name(self) -> str: ...
    @property
    def joint(self) -> str: ...
    @property
    def axis(self) -> str: ...
    @property
    def min_deg(self) -> float: ...
    @property
    def max_deg(self) -> float: ...
    @property
    def home_deg(self) -> float: ...
    @property
    def servo_id(self) -> Optional[int]: ...
    @property
    def family(self) -> Optional[str]: ...
    @property
    def model(self) -> Optional[str]: ...

@final
class Fk:
    """Forward kinematics: the tool frame, and where every joint is."""

    @property
    def position(self) -> tuple[float, float, float]: ...
    @property
    def quat(self) -> tuple[float, float, float, float]:
        """(x, y, z, w), w >= 0."""
    @property
    def matrix(self) -> npt.NDArray[np.float64]:
        """The tool frame, a 4x4 homogeneous matrix."""
    @property
    def joints(self) -> dict[str, tuple[float, float, float]]: ...

@final
class Solution:
    """One solve's answer."""

    @property
    def reached(self) -> bool: ...
    @property
    def error_mm(self) -> float: ...
    @property
    def orientation_error_deg(self) -> Optional[float]: ...
    @property
    def angles_deg(self) -> dict[str, float]: ...
    @property
    def position(self) -> tuple[float, float, float]: ...
    @property
    def tmp_root(self) -> str: ...
    @property
    def passes(self) -> int: ...
    @property
    def at_limit(self) -> list[str]: ...
    @property
    def micros(self) -> float: ...

@final
class Solutions:
    """A batch's answers, one row per target."""

    @property
    def names(self) -> list[str]: ...
    @property
    def angles_deg(self) -> npt.NDArray[np.float64]: ...
    @property
    def reached(self) -> npt.NDArray[np.bool_]: ...
    @property
    def refused(self) -> npt.NDArray[np.bool_]: ...
    @property
    def error_mm(self) -> npt.NDArray[np.float64]: ...
    @property
    def orientation_error_deg(self) -> npt.NDArray[np.float64]: ...
    @property
    def passes(self) -> npt.NDArray[np.uint32]: ...
    @property
    def micros(self) -> float: ...
    def __len__(self) -> int: ...

@final
class Config:
    """An arm's config, loaded and checked."""

    @staticmethod
    def load(path: _Path) -> Config:
        """Loads and checks a config file; ConfigError names file, line, key and rule."""
    @property
    def path(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def dofs(self) -> list[Dof]: ...
    @property
    def has_gripper(self) -> bool: ...
    def home(self) -> dict[str, float]: ...
    def fk(self, angles: Optional[_Angles] = None) -> Fk:
        """The tool frame for `angles` ({name: degrees}; the rest at home)."""
    def solve(
        self,
        target: _Vec3,
        *,
        quat: Optional[_Quat] = None,
        rpy: Optional[_Vec3] = None,
        axis: Optional[_Vec3] = None,
        tolerance_mm: Optional[float] = None,
        tolerance_deg: Optional[float] = None,
        start: Union[Literal["home"], _Angles, Solution, None] = None,
        solver: Literal["improved", "ccd"] = ...,
        strict: bool = False,
    ) -> Solution:
        """Solves for a point (an orientation with `quat` or `rpy` in degrees, a pointing axis with `axis`)."""
    def import_calibration(self, path: _Path) -> dict[str, Any]:
        """LeRobot's calibration file made this config's and written: {"file", "written", "dofs", "changes", "left_out", "missing"}."""
    def solve_many(
        self,
        targets: npt.ArrayLike,
        *,
        tolerance_mm: Optional[float] = None,
        tolerance_deg: Optional[float] = None,
        start: Union[Literal["home"], _Angles, Solution, None] = None,
        solver: Literal["improved", "ccd"] = ...,
        strict: bool = False,
    ) -> Solutions:
        """Solves (N, 3) points or (N, 7) poses in one call, each warm-started from the one before."""

@final
class ServoStatus:
    """A servo's state."""

    @property
    def dof(self) -> str: ...
    @property
    def id(self) -> int: ...
    @property
    def model(self) -> str: ...
    @property
    def position_deg(self) -> float: ...
    @property
    def temperature_c(self) -> float: ...
    @property
    def voltage_v(self) -> float: ...
    @property
    def current_ma(self) -> Optional[float]: ...
    @property
    def hardware_error(self) -> int: ...
    @property
    def torque(self) -> bool: ...
    @property
    def moving(self) -> bool: ...
    @property
    def gripper(self) -> bool: ...

@final
class Move:
    """What a move did."""

    @property
    def solution(self) -> Optional[Solution]: ...
    @property
    def goals_deg(self) -> dict[str, float]: ...
    @property
    def clamped(self) -> list[str]: ...
    @property
    def arrived(self) -> Optional[bool]: ...
    @property
    def outcome(self) -> Optional[Literal["arrived", "interrupted"]]: ...
    @property
    def measured_position(self) -> Optional[tuple[float, float, float]]: ...
    @property
    def measured_error_mm(self) -> Optional[float]: ...
    @property
    def frames(self) -> Optional[int]: ...

@final
class Arm:
    """A connected arm, moved through the library's safe path."""

    @staticmethod
    def open(
        config: Union[Config, _Path],
        *,
        dry_run: bool = False,
        port: Optional[_Path] = None,
        baud: Optional[int] = None,
        fresh: bool = False,
    ) -> Arm:
        """Opens the arm: a serial port, or the simulated chain with dry_run=True."""
    @property
    def config(self) -> Config: ...
    @property
    def port(self) -> Optional[str]: ...
    @property
    def baud(self) -> int: ...
    @property
    def simulated(self) -> bool: ...
    @property
    def closed(self) -> bool: ...
    def positions(self) -> dict[str, float]:
        """Present positions, {name: degrees}: one (Fast) Sync Read."""
    def where(self) -> Fk:
        """Where the tool is now."""
    def status(self) -> list[ServoStatus]: ...
    def reach(
        self,
        target: _Vec3,
        *,
        quat: Optional[_Quat] = None,
        rpy: Optional[_Vec3] = None,
        axis: Optional[_Vec3] = None,
        wait: bool = False,
        timeout: Optional[float] = None,
        linear: bool = False,
        speed: Optional[float] = None,
        duration: Optional[float] = None,
        tolerance_mm: Optional[float] = None,
        tolerance_deg: Optional[float] = None,
        strict: bool = False,
    ) -> Move:
        """Moves the tool point to `target` through the safe path."""
    def pose(self, angles: _Angles, *, wait: bool = False, timeout: Optional[float] = None) -> Move:
        """Moves to a pose given joint by joint ({name: degrees})."""
    def home(self, *, wait: bool = False, timeout: Optional[float] = None) -> Move: ...
    def grip(
        self,
        goal: Union[Literal["open", "close", "closed"], float],
        *,
        wait: bool = False,
        current_ma: Optional[float] = None,
        timeout: Optional[float] = None,
    ) -> Optional[str]:
        """The gripper; with wait, "open", "closed", "arrived" or "holding"."""
    def torque(self, on: bool, dofs: Optional[Sequence[str]] = None) -> None: ...
    def reboot(self, ids: Optional[Sequence[int]] = None) -> None: ...
    def clear_fault(self, ids: Optional[Sequence[int]] = None) -> None:
        """Clears hardware errors the family's way (a reboot on Dynamixel, torque on again on Feetech)."""
    def stop(self) -> None:
        """A controlled stop: every servo decelerates to rest, never turning back."""
    def record(
        self,
        path: _Path,
        *,
        rate: float = 100.0,
        duration: Optional[float] = None,
        limp: bool = False,
    ) -> dict[str, Any]:
        """The arm's motion to FILE.mcap or FILE.csv until duration or Ctrl-C: {"file", "frames", "duration_s", "cycles", "cycle_median_us", "late_cycles"}."""
    def replay(self, path: _Path, *, speed: float = 1.0) -> dict[str, Any]:
        """A recording (FILE.mcap or FILE.csv) played through the safe path: {"frames", "played", "interrupted"}."""
    def calibrate_zero(self) -> dict[str, Any]:
        """Torque off; each servo's zero read in the home pose and written: {"file", "columns", "rows", "notes"}."""
    def calibrate_range(self, duration: float) -> dict[str, Any]:
        """Torque off; each joint's travel tracked for duration s and written: {"file", "columns", "rows", "notes"}."""
    def write_limits(self) -> dict[str, tuple[int, int]]:
        """Each servo's Min/Max Position Limit written from the config, read back: by DOF, ticks."""
    def close(self) -> None: ...
    def __enter__(self) -> Arm: ...
    def __exit__(self, *_exc: object) -> bool: ...

@final
class Sim:
    """A config's servos as a simulated chain on a pseudo-terminal."""

    def __new__(cls, config: Union[Config, _Path], *, wire_timing: bool = True) -> Self: ...
    @property
    def port(self) -> str: ...
    @property
    def baud(self) -> int: ...
    def fault(self, id: int, kind: Literal["overload", "overheating", "voltage"]) -> None: ...
    def move(self, id: int, ticks: int) -> None: ...
    def console(self, line: str) -> str: ...
    def packets(self) -> int: ...
    def close(self) -> None: ...
    def __enter__(self) -> Sim: ...
    def __exit__(self, *_exc: object) -> bool: ...

def teleop(
    follower: Arm,
    leader: Arm,
    *,
    rate: float = 100.0,
    duration: Optional[float] = None,
    cartesian: bool = False,
    scale: float = 1.0,
    record: Optional[_Path] = None,
) -> dict[str, Any]:
    """The leader, moved by hand, drives the follower until duration or Ctrl-C; the run's figures."""

def record(
    arm: Arm,
    path: _Path,
    *,
    rate: float = 100.0,
    duration: Optional[float] = None,
    limp: bool = False,
) -> dict[str, Any]:
    """The arm's motion to FILE.mcap or FILE.csv until duration or Ctrl-C."""

def replay(arm: Arm, path: _Path, *, speed: float = 1.0) -> dict[str, Any]:
    """A recording (FILE.mcap or FILE.csv) played through the safe path."""

def scan(
    config: Union[Config, _Path],
    *,
    port: Optional[_Path] = None,
    dry_run: bool = False,
    family: Optional[Literal["dynamixel", "feetech", "all"]] = None,
    baud: Union[None, Sequence[int], Literal["all"]] = None,
    ids: Optional[Sequence[int]] = None,
) -> dict[str, list[dict[str, Any]]]:
    """The servos on the config's port: {"servos": [...], "unreadable": [...]}, as `armctl scan --json`."""
