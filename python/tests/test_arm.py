"""Arm: every call against the dry run and against Sim's pty, the servos
watched through the simulator itself; stops, faults and every error."""

import _thread
import math
import signal
import threading
import time

import pytest

import armctl
from conftest import ARM, REPO, SO101, ticks_of, wait_moving


def settled(sim: armctl.Sim, within_s: float = 0.3) -> dict[int, tuple[int, int, str]]:
    """The servos' state once nothing moves for `within_s` (the simulator's
    own positions); fails if they keep moving for 5 s."""
    last = ticks_of(sim)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        time.sleep(within_s)
        now = ticks_of(sim)
        if {i: p for i, (p, _, _) in now.items()} == {i: p for i, (p, _, _) in last.items()}:
            return now
        last = now
    raise AssertionError(f"the servos kept moving: {last}")


def test_a_dry_run_reads_moves_and_reports() -> None:
    with armctl.Arm.open(SO101, dry_run=True) as arm:
        assert arm.simulated and arm.port is None and arm.baud == 1_000_000
        assert set(arm.positions()) == {d.name for d in arm.config.dofs} | {"gripper"}
        status = arm.status()
        assert [s.id for s in status] == [1, 2, 3, 4, 5, 6] and status[-1].gripper
        assert all(s.hardware_error == 0 and not s.torque for s in status)
        assert all(20 <= s.temperature_c <= 80 and 5 < s.voltage_v < 15 for s in status)
        moved = arm.reach((0.25, 0.1, 0.2), wait=True)
        assert moved.arrived and moved.solution is not None and moved.solution.reached
        assert moved.measured_error_mm is not None and moved.measured_error_mm < 1.0
        # The arm's goals, and the gripper's position beside them.
        assert set(moved.goals_deg) | {"gripper"} == set(arm.positions())
        assert moved.clamped == []
        assert all(s.torque for s in arm.status() if not s.gripper)
        at = arm.where().position
        assert math.dist(at, (0.25, 0.1, 0.2)) < 1e-3
        posed = arm.pose({"elbow_flex": 60.0}, wait=True)
        assert posed.arrived and abs(arm.positions()["elbow_flex"] - 60.0) < 0.5
        assert posed.goals_deg["elbow_flex"] == pytest.approx(60.0, abs=0.1)
        assert arm.home(wait=True).arrived
        home = arm.positions()
        assert all(abs(v) < 0.5 for name, v in home.items() if name != "gripper")
        assert arm.grip("close", wait=True) == "closed"
        assert arm.positions()["gripper"] == pytest.approx(-5.0, abs=2.0)
        assert arm.grip("open", wait=True) == "open"
        assert arm.grip(10.0) is None
    assert arm.closed
    with pytest.raises(ValueError, match="closed"):
        arm.positions()


def test_a_dry_run_is_remembered_as_the_command_line_remembers_it() -> None:
    with armctl.Arm.open(SO101, dry_run=True) as arm:
        arm.pose({"shoulder_pan": 30.0}, wait=True)
    with armctl.Arm.open(SO101, dry_run=True) as arm:
        assert abs(arm.positions()["shoulder_pan"] - 30.0) < 0.5
    with armctl.Arm.open(SO101, dry_run=True, fresh=True) as arm:
        assert abs(arm.positions()["shoulder_pan"]) < 0.5


def test_a_linear_move_follows_the_line(desk: armctl.Config) -> None:
    with armctl.Arm.open(desk, dry_run=True) as arm:
        arm.reach((0.25, 0.0, 0.2), wait=True)
        moved = arm.reach(
            (0.2, 0.0, 0.15), axis=(0, 0, -1), linear=True, speed=0.1, tolerance_deg=1.0
        )
        assert moved.arrived and moved.frames is not None and moved.frames > 10
        assert moved.measured_error_mm is not None and moved.measured_error_mm < 1.0
        with pytest.raises(armctl.KeepOut):
            arm.reach((0.25, 0.0, -0.2), linear=True)
        with pytest.raises(ValueError, match="speed"):
            arm.reach((0.2, 0.0, 0.2), linear=True, speed=-1)
        with pytest.raises(ValueError, match="linear"):
            arm.reach((0.2, 0.0, 0.2), speed=0.1)


def test_a_straight_move_with_an_orientation_on_the_widowx() -> None:
    wx250s = str(REPO / "config" / "wx250s.toml")
    with armctl.Arm.open(wx250s, dry_run=True) as arm:
        arm.reach((0.25, 0.0, 0.2), wait=True)
        moved = arm.reach((0.2, 0.0, 0.15), quat=(0, 0.707, 0, 0.707), linear=True, speed=0.05)
        assert moved.arrived and moved.frames is not None and moved.frames > 50
        assert moved.measured_error_mm is not None and moved.measured_error_mm < 1.0
        x, y, z, w = arm.where().quat
        # Within a degree of the goal's orientation, measured.
        dot = abs(0.707 * y + 0.707 * w) / math.hypot(0.707, 0.707)
        assert dot > math.cos(math.radians(0.5)), (x, y, z, w)


def test_a_move_on_the_simulators_pty_reaches_the_servos(sim: armctl.Sim) -> None:
    with armctl.Arm.open(SO101, port=sim.port) as arm:
        assert arm.port == sim.port and not arm.simulated
        before = sim.packets()
        arm.pose({"shoulder_pan": 45.0}, wait=True)
        assert sim.packets() > before
        servos = settled(sim)
        pan = arm.config.dofs[0]
        assert servos[pan.servo_id or 0][2] == "on"
        assert abs(arm.positions()["shoulder_pan"] - 45.0) < 0.5
        # Turned by hand while limp: the arm reads where it was put.
        arm.torque(False)
        assert all(not s.torque for s in arm.status() if not s.gripper)
        sim.move(3, 2500)
        assert arm.positions()["elbow_flex"] != pytest.approx(0.0, abs=1.0)
        # The next move switches torque on where the arm stands: nothing jumps.
        here = arm.positions()["elbow_flex"]
        arm.reach((0.25, 0.1, 0.2), wait=True)
        assert arm.positions()["elbow_flex"] != here


def test_the_end_of_the_with_block_stops_a_move(sim: armctl.Sim) -> None:
    with armctl.Arm.open(SO101, port=sim.port) as arm:
        arm.pose({"shoulder_pan": -100.0}, wait=True)
        arm.pose({"shoulder_pan": 100.0})
        wait_moving(sim, 1)
    stopped = settled(sim)[1][0]
    # Decelerated to rest short of the goal, never back past where it was.
    with armctl.Arm.open(SO101, port=sim.port) as arm:
        pan = arm.positions()["shoulder_pan"]
    assert -100.0 < pan < 95.0, pan
    assert stopped == settled(sim)[1][0]


def test_an_exception_in_the_block_stops_the_arm(sim: armctl.Sim) -> None:
    with pytest.raises(RuntimeError, match="camera"):
        with armctl.Arm.open(SO101, port=sim.port) as arm:
            arm.pose({"shoulder_pan": -100.0}, wait=True)
            arm.pose({"shoulder_pan": 100.0})
            wait_moving(sim, 1)
            raise RuntimeError("the camera failed")
    assert arm.closed
    servos = settled(sim)
    assert 2048 - 1200 < servos[1][0] < 2048 + 1100


def test_ctrl_c_during_a_wait_stops_the_arm_and_raises(sim: armctl.Sim) -> None:
    # Ctrl-C as Python delivers it: a process started in the background of
    # a shell inherits SIGINT ignored, and then interrupt_main (like a real
    # Ctrl-C) would reach no handler at all.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _ctrl_c_during_a_wait(sim)
    finally:
        signal.signal(signal.SIGINT, previous)


def _ctrl_c_during_a_wait(sim: armctl.Sim) -> None:
    with armctl.Arm.open(SO101, port=sim.port) as arm:
        arm.pose({"shoulder_pan": -100.0}, wait=True)
        threading.Timer(0.3, _thread.interrupt_main).start()
        t0 = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            arm.pose({"shoulder_pan": 100.0}, wait=True)
        assert time.monotonic() - t0 < 2.0
        servos = settled(sim)
        pan = arm.positions()["shoulder_pan"]
        assert -100.0 < pan < 95.0, pan
        # Stopped where it came to rest: the goal is where it is.
        position, goal, torque = servos[1]
        assert abs(position - goal) < 40 and torque == "on"
        # The arm goes on working after the interrupt.
        assert arm.home(wait=True).arrived


def test_a_servo_fault_stops_the_arm_and_names_the_servo() -> None:
    # The desk arm's Dynamixels: a reboot clears the fault (the STS3215
    # has no reboot instruction).
    with armctl.Sim(ARM) as sim, armctl.Arm.open(ARM, port=sim.port) as arm:
        arm.pose({"shoulder_yaw": -60.0}, wait=True)
        arm.pose({"shoulder_yaw": 60.0})
        sim.fault(1, "overload")
        with pytest.raises(armctl.ServoFault) as caught:
            arm.reach((0.25, 0.1, 0.2), wait=True)
        e = caught.value
        assert e.servo_id == 1 and e.dof == "shoulder_yaw", str(e)
        assert "servo 1 (shoulder_yaw)" in str(e) and "overload" in str(e).lower()
        assert e.hint is not None and "arm.clear_fault()" in e.hint
        assert isinstance(e, armctl.BusError)
        assert any(s.hardware_error for s in arm.status())
        arm.reboot([1])
        assert all(s.hardware_error == 0 for s in arm.status())
        assert arm.home(wait=True).arrived


def test_a_missing_servo_is_a_servo_fault_and_a_dead_port_a_bus_error() -> None:
    with armctl.Sim(SO101) as sim:
        sim.console("absent 4")
        with pytest.raises(armctl.ServoFault) as caught:
            armctl.Arm.open(SO101, port=sim.port)
        assert caught.value.servo_id == 4 and "does not answer" in str(caught.value)
        sim.console("present 4")
        arm = armctl.Arm.open(SO101, port=sim.port)
    # The simulator is gone: the port answers nothing at all.
    with pytest.raises(armctl.BusError):
        arm.positions()
    # Closing stops the arm first: that it could not be stopped is said.
    with pytest.raises(armctl.BusError):
        arm.close()
    assert arm.closed
    arm.close()


def test_a_port_that_is_not_there_says_what_to_do() -> None:
    with pytest.raises(armctl.PortError) as caught:
        armctl.Arm.open(SO101, port="/dev/ttyNOPE9")
    e = caught.value
    assert e.path == "/dev/ttyNOPE9" and e.reason == "no such serial port"
    assert e.hint and str(e).startswith("/dev/ttyNOPE9: no such serial port\n  hint: ")


def test_bad_arguments_send_nothing(sim: armctl.Sim) -> None:
    with armctl.Arm.open(SO101, port=sim.port) as arm:
        arm.pose({"shoulder_pan": 10.0}, wait=True)
        before = sim.packets()
        for bad in (
            lambda: arm.reach((0.2, 0.0)),
            lambda: arm.reach((0.2, math.nan, 0.2)),
            lambda: arm.reach((40.0, 0.0, 0.2)),
            lambda: arm.reach((0.2, 0.0, 0.2), timeout=-1),
            lambda: arm.pose({"elbow_flex": 400.0}),
            lambda: arm.pose({"knee": 1.0}),
            lambda: arm.grip("squeeze"),  # type: ignore[arg-type]
            lambda: arm.grip("close", current_ma=-5),
            lambda: arm.torque(False, ["knee"]),
        ):
            with pytest.raises(ValueError):
                bad()
        with pytest.raises(TypeError):
            arm.reach("up")  # type: ignore[arg-type]
        with pytest.raises(TypeError):
            arm.pose([10.0])  # type: ignore[arg-type]
        assert sim.packets() == before
        with pytest.raises(armctl.KeepOut) as caught:
            arm.reach((0.25, 0.1, -0.3))
        assert caught.value.zone == "the floor"
        with pytest.raises(armctl.NotReached):
            arm.reach((0.6, 0.0, 0.2), strict=True)
        assert sim.packets() == before
    with pytest.raises(ValueError, match="not both"):
        armctl.Arm.open(SO101, dry_run=True, port=sim.port)
    with pytest.raises(TypeError):
        armctl.Arm.open(3.5)  # type: ignore[arg-type]


def test_a_feetech_arm_has_no_reboot() -> None:
    with armctl.Arm.open(SO101, dry_run=True) as arm:
        with pytest.raises(ValueError, match="no reboot instruction") as caught:
            arm.reboot()
        assert "arm.clear_fault()" in str(caught.value)


def test_a_feetech_fault_is_cleared_the_way_its_hint_says() -> None:
    # The STS3215 has no reboot: the hint names clear_fault(), which
    # switches torque on again, and the arm moves after it.
    with armctl.Sim(SO101) as sim, armctl.Arm.open(SO101, port=sim.port) as arm:
        assert arm.pose({"elbow_flex": 20.0}, wait=True).arrived
        sim.fault(3, "overload")
        with pytest.raises(armctl.ServoFault) as caught:
            arm.pose({"elbow_flex": 40.0}, wait=True)
        e = caught.value
        assert e.servo_id == 3, str(e)
        assert e.hint is not None and "arm.clear_fault()" in e.hint, e.hint
        assert "reboot()" not in e.hint
        arm.clear_fault()
        assert all(s.hardware_error == 0 for s in arm.status())
        moved = arm.pose({"elbow_flex": 40.0}, wait=True)
        assert moved.arrived
        assert abs(arm.positions()["elbow_flex"] - 40.0) < 0.5
        # A cause that stays raises, naming the servo.
        sim.fault(2, "overheating")
        with pytest.raises(armctl.ServoFault) as caught:
            arm.clear_fault()
        assert caught.value.servo_id == 2


def test_a_config_without_a_gripper_refuses_grip() -> None:
    with armctl.Arm.open(ARM, dry_run=True) as arm:
        with pytest.raises(ValueError, match="no \\[gripper\\]"):
            arm.grip("close")


def test_the_sim_console_and_its_errors(sim: armctl.Sim) -> None:
    assert "STS3215" in sim.console("list")
    assert "fault ID" in sim.console("help")
    with pytest.raises(ValueError, match="unknown fault"):
        sim.fault(3, "melted")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        sim.console("teleport 3")
    with pytest.raises(ValueError):
        sim.move(99, 100)
    sim.close()
    with pytest.raises(ValueError, match="closed"):
        sim.console("list")


def test_an_arm_nobody_closed_is_stopped_when_it_goes(sim: armctl.Sim) -> None:
    import gc

    arm = armctl.Arm.open(SO101, port=sim.port)
    arm.pose({"shoulder_pan": -100.0}, wait=True)
    arm.pose({"shoulder_pan": 100.0})
    wait_moving(sim, 1)
    del arm
    gc.collect()
    servos = settled(sim)
    assert 2048 - 1200 < servos[1][0] < 2048 + 1100


def test_a_solution_of_another_config_is_no_start(so101: armctl.Config, desk: armctl.Config) -> None:
    other = desk.solve((0.25, 0.1, 0.2))
    with pytest.raises(ValueError, match="another config"):
        so101.solve((0.25, 0.1, 0.2), start=other)


def test_open_and_moves_take_the_command_line_s_rules() -> None:
    # A rate the family does not have is refused before anything opens.
    with pytest.raises(ValueError, match="not a feetech servo's rate"):
        armctl.Arm.open(SO101, dry_run=True, baud=12345)
    with armctl.Arm.open(SO101, dry_run=True, fresh=True) as arm:
        # speed and duration together are refused, as the CLI refuses them.
        with pytest.raises(ValueError, match="not both"):
            arm.reach((0.2, 0.05, 0.15), linear=True, speed=0.05, duration=1.0)
        # positions() has the gripper, by its name.
        positions = arm.positions()
        assert "gripper" in positions, positions
        assert len(positions) == 6, positions
        # rpy= as --rpy: the same goal as its quaternion.
        by_rpy = arm.reach((0.2, 0.05, 0.15), rpy=(90.0, 0.0, 0.0))
        assert by_rpy.solution is not None
        assert by_rpy.solution.error_mm < 0.1
        half = math.sqrt(0.5)
        cfg = armctl.Config.load(SO101)
        by_quat = cfg.solve((0.2, 0.05, 0.15), quat=(half, 0.0, 0.0, half))
        by_rpy_solve = cfg.solve((0.2, 0.05, 0.15), rpy=(90.0, 0.0, 0.0))
        assert by_quat.orientation_error_deg is not None
        assert by_rpy_solve.orientation_error_deg is not None
        assert abs(by_quat.orientation_error_deg - by_rpy_solve.orientation_error_deg) < 1e-6
        with pytest.raises(ValueError, match="one of quat, rpy and axis"):
            arm.reach((0.2, 0.05, 0.15), rpy=(0.0, 0.0, 0.0), quat=(0.0, 0.0, 0.0, 1.0))
