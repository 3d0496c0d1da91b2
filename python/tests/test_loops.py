"""The library's loops from Python, each against simulated chains:
teleop (an SO-101 leader moved by hand driving a follower, a fault on the
leader, a stop from another thread), record and replay."""

import csv
import threading
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

import armctl
from conftest import REPO, SO101, ticks_of

LEADER = str(REPO / "config" / "so101_leader.toml")


def test_a_leader_moved_by_hand_drives_the_follower_and_is_recorded(tmp_path: Path) -> None:
    with armctl.Sim(SO101) as fs, armctl.Sim(LEADER) as ls:
        follower = armctl.Arm.open(SO101, port=fs.port)
        leader = armctl.Arm.open(LEADER, port=ls.port)
        # The hand has the leader's pan 300 ticks (26°) from centre.
        ls.move(1, 2348)
        take = tmp_path / "take.csv"
        ran = armctl.teleop(follower, leader, rate=100.0, duration=1.0, record=take)
        assert ran["goals_sent"] > 50, ran
        assert ran["cycle_median_us"] > 0 and ran["cycle_p99_us"] >= ran["cycle_median_us"]
        # The follower's goal on the pan is where the leader stands: it
        # eased there (26° at 0.5 rad/s) and followed.
        assert abs(ticks_of(fs)[1][1] - 2348) <= 3, ticks_of(fs)
        with take.open() as f:
            rows = list(csv.reader(f))
        assert rows[0][0] == "time_s" and "shoulder_pan" in rows[0][1:], rows[0]
        assert len(rows) > 50
        follower.close()
        leader.close()


def test_a_fault_on_the_leader_stops_the_follower_and_names_the_leader() -> None:
    with armctl.Sim(SO101) as fs, armctl.Sim(LEADER) as ls:
        follower = armctl.Arm.open(SO101, port=fs.port)
        leader = armctl.Arm.open(LEADER, port=ls.port)
        ls.fault(2, "overload")
        with pytest.raises(armctl.ServoFault) as caught:
            armctl.teleop(follower, leader, duration=5.0)
        e = caught.value
        assert e.servo_id == 2 and "the leader" in str(e), str(e)
        # The follower was stopped: its servos stand still.
        first = ticks_of(fs)
        assert all(torque == "on" for _, (_, _, torque) in first.items()), first


def test_a_stop_from_another_thread_ends_teleop() -> None:
    with armctl.Sim(SO101) as fs, armctl.Sim(LEADER) as ls:
        follower = armctl.Arm.open(SO101, port=fs.port)
        leader = armctl.Arm.open(LEADER, port=ls.port)
        started = threading.Event()

        def stop_soon() -> None:
            started.wait()
            follower.stop()

        t = threading.Thread(target=stop_soon)
        t.start()
        started.set()
        # No duration: only the stop ends it.
        ran = armctl.teleop(follower, leader)
        t.join()
        assert ran["duration_s"] > 0


def test_a_recording_plays_back_where_it_went(tmp_path: Path) -> None:
    take = tmp_path / "take.csv"
    with armctl.Sim(SO101) as sim, armctl.Arm.open(SO101, port=sim.port) as arm:
        assert arm.pose({"elbow_flex": 0.0}, wait=True).arrived
        arm.pose({"elbow_flex": 25.0})
        took = arm.record(take, rate=50.0, duration=1.5)
        assert took["frames"] > 50, took
        assert arm.pose({"elbow_flex": 0.0}, wait=True).arrived
        played = armctl.replay(arm, take)
        assert played["played"] == played["frames"] > 50 and not played["interrupted"], played
        # The servos trail the last frame: it comes to rest where the
        # recording ended.
        deadline = time.monotonic() + 5.0
        while abs(arm.positions()["elbow_flex"] - 25.0) > 1.0:
            assert time.monotonic() < deadline, arm.positions()


def test_a_bag_recorded_from_python_is_one_mcap_reads_and_replays(tmp_path: Path) -> None:
    take = tmp_path / "take.mcap"
    with armctl.Sim(SO101) as sim, armctl.Arm.open(SO101, port=sim.port) as arm:
        arm.pose({"elbow_flex": 10.0}, wait=True)
        took = arm.record(take, rate=50.0, duration=0.5)
        # The frames kept the pace: few, if any, began late.
        assert took["frames"] > 10 and took["late_cycles"] <= took["frames"] // 4, took
        assert took["cycles"] == took["frames"] and took["cycle_median_us"] > 0, took
        # Never over a recording that is there.
        with pytest.raises(FileExistsError, match="take.mcap exists"):
            arm.record(take, duration=0.5)
        with pytest.raises(ValueError, match="FILE.mcap .* or FILE.csv"):
            arm.record(tmp_path / "take.txt", duration=0.5)
        played = armctl.replay(arm, take)
        assert played["played"] == played["frames"] == took["frames"], played
    # The maker of the format reads it: JointState on /joint_states.
    with take.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    topics = {c.topic for c in summary.channels.values()}
    schemas = {s.name for s in summary.schemas.values()}
    assert topics == {"/joint_states"} and schemas == {"sensor_msgs/msg/JointState"}


def test_a_scan_finds_each_family_s_servos() -> None:
    with armctl.Sim(SO101) as sim:
        found = armctl.scan(SO101, port=sim.port)
    assert [s["id"] for s in found["servos"]] == [1, 2, 3, 4, 5, 6], found
    assert {s["family"] for s in found["servos"]} == {"feetech"}
    assert found["servos"][0]["model"] == "STS3215" and found["unreadable"] == []
    desk = armctl.scan(str(REPO / "config" / "arm.toml"), dry_run=True, family="all")
    assert {s["family"] for s in desk["servos"]} == {"dynamixel"}
    assert len(desk["servos"]) == 7, desk
    # Refused before the port is opened, by the command line's rules.
    with pytest.raises(ValueError, match="family `herkulex` is not dynamixel, feetech, or all"):
        armctl.scan(SO101, dry_run=True, family="herkulex")  # type: ignore[arg-type]  # wrong on purpose
    with pytest.raises(ValueError, match="id 253 is not a dynamixel servo's"):
        armctl.scan(str(REPO / "config" / "arm.toml"), dry_run=True, ids=[1, 253])
    for ids in ([300], [-1], []):
        with pytest.raises(ValueError, match="ids: "):
            armctl.scan(SO101, dry_run=True, ids=ids)
    for rates in ([123], [], [9600]):
        with pytest.raises(ValueError, match="baud: "):
            armctl.scan(SO101, dry_run=True, baud=rates)


def test_the_zero_step_makes_where_the_arm_stands_its_home(tmp_path: Path) -> None:
    config = tmp_path / "so101.toml"
    config.write_text(Path(SO101).read_text())
    with armctl.Sim(SO101) as sim:
        with armctl.Arm.open(str(config), port=sim.port) as arm:
            # The hand has the elbow 200 ticks (17.6°) from where the config
            # has its home.
            sim.move(3, 2048 + 200)
            done = arm.calibrate_zero()
        assert Path(done["file"]).exists() and done["columns"][0] == "DOF"
        assert [r[0] for r in done["rows"]][2] == "elbow_flex", done
        # Open again: the arm reads its home where it stands.
        with armctl.Arm.open(str(config), port=sim.port) as arm:
            home = armctl.Config.load(str(config)).home()
            assert abs(arm.positions()["elbow_flex"] - home["elbow_flex"]) < 0.5


def test_the_range_step_keeps_the_travel_swept_by_hand(tmp_path: Path) -> None:
    config = tmp_path / "so101.toml"
    config.write_text(Path(SO101).read_text())
    with armctl.Sim(SO101) as sim, armctl.Arm.open(str(config), port=sim.port) as arm:
        swept = threading.Event()

        def sweep() -> None:
            # Each place held until the sweep has read the arm a few times
            # (its reads reach the simulator), then the sweep is ended.
            for ticks in (1700, 2400, 2048):
                sim.move(2, ticks)
                seen = sim.packets()
                while sim.packets() < seen + 5:
                    time.sleep(0.01)
            swept.set()
            arm.stop()

        hand = threading.Thread(target=sweep)
        hand.start()
        done = arm.calibrate_range(30.0)
        hand.join()
        assert swept.is_set()
        row = next(r for r in done["rows"] if r[0] == "shoulder_lift")
        assert row[1] == "1700..2400", done["rows"]
        assert Path(done["file"]).exists()


# A LeRobot calibration of an SO-101 follower, as LeRobot writes it (the
# elbow alone: the other DOFs stay uncalibrated).
LEROBOT_ELBOW = '{"elbow_flex": {"id": 3, "drive_mode": 0, "homing_offset": -870, "range_min": 870, "range_max": 3090}}'


def test_a_lerobot_calibration_is_imported_as_the_command_line_imports_it(tmp_path: Path) -> None:
    config = tmp_path / "so101.toml"
    config.write_text(Path(SO101).read_text())
    cfg = armctl.Config.load(str(config))
    lerobot = tmp_path / "follower.json"
    lerobot.write_text(LEROBOT_ELBOW)
    done = cfg.import_calibration(lerobot)
    assert Path(done["file"]) == tmp_path / "so101.calibration.toml" and Path(done["file"]).exists()
    assert done["dofs"] == ["elbow_flex"] and done["changes"] == ["changed: no calibration before"]
    assert "shoulder_pan" in done["missing"] and "elbow_flex" not in done["missing"], done
    # The file written is the one the command line reads: the Homing Offset
    # LeRobot found, for the elbow only.
    text = Path(done["file"]).read_text()
    assert "homing_offset_ticks = -870" in text, text
    # Imported again, nothing changes; a file that is not there or does not
    # fit the config is refused and writes nothing.
    # The same object again: compared with the file as it is now.
    again = cfg.import_calibration(lerobot)
    assert again["changes"] == ["changed: nothing (the file holds what the calibration held)"]
    assert again["written"] is False and done["written"] is True
    assert not Path(done["file"] + ".bak").exists(), "left as it was, no backup"
    with pytest.raises(FileNotFoundError):
        cfg.import_calibration(tmp_path / "none.json")
    lerobot.write_text(LEROBOT_ELBOW.replace('"id": 3', '"id": 9'))
    before = Path(done["file"]).read_text()
    with pytest.raises(ValueError, match="its id is 9 in the file and 3 in the config"):
        cfg.import_calibration(lerobot)
    assert Path(done["file"]).read_text() == before
