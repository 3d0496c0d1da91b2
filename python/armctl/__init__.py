"""armctl: robot arms of serial-bus servos (Dynamixel X series, Feetech STS)
from Python, on the armctl library.

Angles are degrees and lengths metres, as in the config files and on the
``armctl`` command line; batches of targets and answers are numpy arrays.

- :class:`Config` loads an arm's TOML config: its DOFs, forward kinematics,
  and the safe solve (keep-out zones refused), one target or a batch.
- :class:`Arm` opens the arm (a serial port, or ``dry_run=True`` for the
  simulated chain) and moves it through the library's safe path: every goal
  checked against the keep-out zones, clamped to every limit, sent in one
  Sync Write, the servos' health watched. Leaving a ``with`` block, an
  exception inside it, or Ctrl-C brings the arm to a controlled stop.
- :func:`teleop` has a leader arm moved by hand drive a follower;
  :func:`record` takes an arm's motion to an MCAP or CSV file and :func:`replay`
  plays one back through the safe path (also ``arm.record``,
  ``arm.replay``): the library's loops, Ctrl-C stopping each.
- :class:`Sim` serves a config's servos as a simulated chain on a
  pseudo-terminal, for any program that opens a serial port.

Solves, waits and bus transfers run with the GIL released: other Python
threads (a camera, a plot) keep running while the arm moves.

Errors are classes under :class:`ArmctlError`: :class:`ConfigError`,
:class:`BusError` (and :class:`ServoFault`, a servo to blame),
:class:`PortError`, :class:`KeepOut`, and :class:`NotReached` (only with
``strict=True``). Bad arguments raise ``ValueError`` or ``TypeError``, and
nothing is sent.
"""

from ._armctl import (
    Arm,
    ArmctlError,
    BusError,
    Config,
    ConfigError,
    Dof,
    Fk,
    KeepOut,
    Move,
    NotReached,
    PortError,
    ServoFault,
    ServoStatus,
    Sim,
    Solution,
    Solutions,
    __version__,
    record,
    replay,
    scan,
    teleop,
)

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
