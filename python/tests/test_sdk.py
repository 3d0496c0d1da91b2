"""armctl.Sim's port read by SDKs armctl did not write: Feetech's
scservo_sdk on the SO-101, ROBOTIS's dynamixel_sdk on the desk arm."""

import time

import dynamixel_sdk  # type: ignore[import-untyped]
import scservo_sdk  # type: ignore[import-untyped]

import armctl
from conftest import ARM, SO101, ticks_of


def test_feetechs_sdk_pings_and_reads_the_sim() -> None:
    with armctl.Sim(SO101) as sim:
        sim.move(3, 2500)
        port = scservo_sdk.PortHandler(sim.port)
        assert port.openPort() and port.setBaudRate(sim.baud)
        ph = scservo_sdk.PacketHandler(0)
        try:
            for i in range(1, 7):
                model, result, error = ph.ping(port, i)
                assert result == scservo_sdk.COMM_SUCCESS and error == 0, (i, result)
            position, result, _ = ph.read2ByteTxRx(port, 3, 56)
            assert result == scservo_sdk.COMM_SUCCESS and position == 2500
            _, result, _ = ph.ping(port, 9)
            assert result != scservo_sdk.COMM_SUCCESS
        finally:
            port.closePort()


def test_robotis_sdk_moves_a_servo_armctl_then_reads(desk: armctl.Config) -> None:
    with armctl.Sim(ARM) as sim:
        port = dynamixel_sdk.PortHandler(sim.port)
        assert port.openPort() and port.setBaudRate(sim.baud)
        ph = dynamixel_sdk.PacketHandler(2.0)
        try:
            model, result, _ = ph.ping(port, 1)
            assert result == dynamixel_sdk.COMM_SUCCESS and model > 0
            assert ph.write1ByteTxRx(port, 1, 64, 1)[0] == dynamixel_sdk.COMM_SUCCESS
            assert ph.write4ByteTxRx(port, 1, 116, 2548)[0] == dynamixel_sdk.COMM_SUCCESS
            deadline = time.monotonic() + 5
            while ticks_of(sim)[1][0] != 2548 and time.monotonic() < deadline:
                time.sleep(0.05)
            position, result, _ = ph.read4ByteTxRx(port, 1, 132)
            assert result == dynamixel_sdk.COMM_SUCCESS and position == 2548
            # Torque off, so that armctl may write the limits it checks.
            assert ph.write1ByteTxRx(port, 1, 64, 0)[0] == dynamixel_sdk.COMM_SUCCESS
        finally:
            port.closePort()
        # armctl, on the same pty after the SDK, reads where the SDK left it.
        with armctl.Arm.open(ARM, port=sim.port) as arm:
            first = desk.dofs[0].name
            moved = abs(arm.positions()[first] - desk.dofs[0].home_deg)
            assert moved > 10.0, moved
