"""Config: loading and its errors, DOFs, forward kinematics, and the safe
solve of one target or a batch, with every bad argument refused."""

import math
from pathlib import Path

import numpy as np
import pytest

import armctl
from conftest import ARM, SO101


def test_load_names_the_config_and_its_dofs(so101: armctl.Config) -> None:
    assert so101.path.endswith("so101.toml")
    names = [d.name for d in so101.dofs]
    assert names == ["shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll"]
    pan = so101.dofs[0]
    assert (pan.servo_id, pan.family, pan.model) == (1, "feetech", "STS3215")
    assert pan.min_deg < pan.home_deg < pan.max_deg
    assert so101.has_gripper
    assert set(so101.home()) == set(names)


def test_a_broken_config_names_file_line_key_and_rule(tmp_path: Path) -> None:
    text = Path(ARM).read_text().replace("floor_z_m = -0.005", "floor_z_m = \"low\"")
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(armctl.ConfigError) as caught:
        armctl.Config.load(bad)
    e = caught.value
    line = text.splitlines().index('floor_z_m = "low"') + 1
    assert (e.file, e.line, e.key) == (str(bad), line, "workspace.floor_z_m"), str(e)
    assert e.message and str(e).startswith(f"{bad}:{line}:")
    assert isinstance(e, armctl.ArmctlError)


def test_a_missing_config_is_a_config_error() -> None:
    with pytest.raises(armctl.ConfigError) as caught:
        armctl.Config.load("config/no-such.toml")
    assert caught.value.line is None and "cannot read" in str(caught.value)


def test_fk_gives_the_tool_frame_and_every_joint(so101: armctl.Config) -> None:
    home = so101.fk()
    bent = so101.fk({"elbow_flex": 45.0})
    assert bent.position != home.position
    x, y, z, w = bent.quat
    assert abs(math.sqrt(x * x + y * y + z * z + w * w) - 1) < 1e-9 and w >= 0
    m = bent.matrix
    assert m.shape == (4, 4) and np.allclose(m[:3, 3], bent.position)
    assert np.allclose(m[3], [0, 0, 0, 1]) and np.allclose(m[:3, :3] @ m[:3, :3].T, np.eye(3))
    assert "elbow_flex" in bent.joints and len(bent.joints[ "elbow_flex"]) == 3


def test_fk_refuses_unknown_names_and_angles_past_a_limit(so101: armctl.Config) -> None:
    with pytest.raises(ValueError, match="no DOF is named `knee`"):
        so101.fk({"knee": 10.0})
    with pytest.raises(ValueError, match="outside its limits"):
        so101.fk({"elbow_flex": 500.0})
    with pytest.raises(TypeError):
        so101.fk({"elbow_flex": "ten"})  # type: ignore[dict-item]
    with pytest.raises(TypeError):
        so101.fk([1.0, 2.0])  # type: ignore[arg-type]


def test_solve_reaches_a_point_and_fk_agrees(so101: armctl.Config) -> None:
    sol = so101.solve((0.25, 0.1, 0.2))
    assert sol.reached and sol.error_mm < 0.1 and sol.orientation_error_deg is None
    assert sol.passes > 0 and sol.micros > 0 and sol.tmp_root
    at = so101.fk(sol.angles_deg).position
    assert math.dist(at, (0.25, 0.1, 0.2)) < 1e-4
    # A numpy target, the plain CCD, a tighter tolerance, a start.
    again = so101.solve(np.array([0.25, 0.1, 0.2]), solver="ccd", tolerance_mm=0.01, start=sol)
    assert again.reached and again.error_mm <= 0.01
    warm = so101.solve((0.25, 0.1, 0.2), start={"elbow_flex": 30.0})
    assert warm.reached


def test_solve_with_an_orientation_or_an_axis(desk: armctl.Config) -> None:
    down = desk.solve((0.2, 0.0, 0.15), axis=(0, 0, -1))
    assert down.reached and down.orientation_error_deg is not None and down.orientation_error_deg < 0.1
    pose = desk.solve((0.2, 0.0, 0.15), quat=(0, 0.7071068, 0, 0.7071068))
    assert pose.reached and pose.orientation_error_deg is not None
    fk = desk.fk(pose.angles_deg)
    q = np.array(fk.quat)
    assert abs(abs(q @ np.array([0, 0.7071068, 0, 0.7071068]))) > 0.9999
    with pytest.raises(ValueError, match="not both"):
        desk.solve((0.2, 0.0, 0.15), axis=(0, 0, -1), quat=(0, 0, 0, 1))
    with pytest.raises(ValueError, match="non-zero"):
        desk.solve((0.2, 0.0, 0.15), quat=(0, 0, 0, 0))


def test_solve_refuses_bad_targets_and_keeps_out(desk: armctl.Config) -> None:
    with pytest.raises(armctl.KeepOut) as caught:
        desk.solve((0.25, 0.1, -0.3))
    assert caught.value.zone == "the floor" and "nothing was sent" in str(caught.value)
    with pytest.raises(ValueError, match="are refused"):
        desk.solve((50.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="finite"):
        desk.solve((math.nan, 0.0, 0.2))
    with pytest.raises(ValueError, match="3 numbers"):
        desk.solve((0.1, 0.2))
    with pytest.raises(TypeError):
        desk.solve("0.1 0.2 0.3")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="solver"):
        desk.solve((0.2, 0.0, 0.2), solver="fabrik")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="tolerance_mm"):
        desk.solve((0.2, 0.0, 0.2), tolerance_mm=-1)
    with pytest.raises(ValueError, match="start"):
        desk.solve((0.2, 0.0, 0.2), start="current")  # type: ignore[arg-type]


def test_strict_raises_not_reached_with_the_solution(so101: armctl.Config) -> None:
    far = (0.6, 0.0, 0.2)
    lean = so101.solve(far)
    assert not lean.reached
    with pytest.raises(armctl.NotReached) as caught:
        so101.solve(far, strict=True)
    s = caught.value.solution
    assert s is not None and s.error_mm == pytest.approx(lean.error_mm)


def test_solve_many_matches_single_solves_in_order(so101: armctl.Config) -> None:
    rng = np.random.default_rng(7)
    targets = np.array([0.2, 0.0, 0.15]) + rng.normal(0, 0.02, (50, 3))
    batch = so101.solve_many(targets)
    assert len(batch) == 50 and batch.angles_deg.shape == (50, len(so101.dofs))
    assert batch.names == [d.name for d in so101.dofs]
    assert batch.reached.dtype == np.bool_ and batch.error_mm.dtype == np.float64
    assert np.all(np.isnan(batch.orientation_error_deg)) and not batch.refused.any()
    # Warm-started in order: each row is the single solve from the row before.
    start: object = "home"
    for i in range(5):
        one = so101.solve(targets[i], start=start)  # type: ignore[arg-type]
        assert np.allclose([one.angles_deg[n] for n in batch.names], batch.angles_deg[i])
        start = one
    for i in np.flatnonzero(batch.reached)[:10]:
        angles = dict(zip(batch.names, batch.angles_deg[i]))
        assert math.dist(so101.fk(angles).position, targets[i]) < 1e-4


def test_solve_many_takes_poses_lists_and_ints(desk: armctl.Config) -> None:
    poses = np.array([[0.2, 0.0, 0.15, 0, 0.7071068, 0, 0.7071068]] * 3)
    batch = desk.solve_many(poses)
    assert batch.reached.all() and np.all(batch.orientation_error_deg < 0.1)
    assert desk.solve_many([[0.2, 0.0, 0.2]]).reached[0]
    assert len(desk.solve_many(np.zeros((0, 3)))) == 0
    ints = desk.solve_many(np.array([[0, 0, 1]], dtype=np.int32))
    assert ints.angles_deg.shape == (1, len(desk.dofs))


def test_solve_many_marks_rows_in_a_zone(desk: armctl.Config) -> None:
    batch = desk.solve_many([[0.2, 0.0, 0.2], [0.25, 0.1, -0.3], [0.2, 0.05, 0.2]])
    assert list(batch.refused) == [False, True, False]
    assert np.allclose(batch.angles_deg[1], batch.angles_deg[0])
    assert batch.reached[0] and batch.reached[2] and math.isnan(batch.error_mm[1])


def test_solve_many_refuses_bad_arrays(desk: armctl.Config) -> None:
    with pytest.raises(ValueError, match="3 columns"):
        desk.solve_many(np.zeros((4, 5)))
    with pytest.raises(ValueError, match="2-D"):
        desk.solve_many(np.zeros(3))
    with pytest.raises(ValueError, match="2-D"):
        desk.solve_many(np.zeros((2, 3, 3)))
    with pytest.raises(TypeError, match="dtype"):
        desk.solve_many(np.array([["a", "b", "c"]]))
    with pytest.raises(TypeError, match="dtype"):
        desk.solve_many(np.zeros((2, 3), dtype=np.complex128))
    with pytest.raises(ValueError, match=r"targets\[1\]"):
        desk.solve_many([[0.2, 0.0, 0.2], [0.2, math.inf, 0.2]])
    with pytest.raises(ValueError, match=r"targets\[0\].*non-zero"):
        desk.solve_many([[0.2, 0.0, 0.2, 0, 0, 0, 0]])
    with pytest.raises(ValueError, match=r"targets\[1\]"):
        desk.solve_many([[0.2, 0.0, 0.2], [60.0, 0.0, 0.2]])
    with pytest.raises(armctl.NotReached, match=r"targets\[1\]"):
        desk.solve_many([[0.2, 0.0, 0.2], [1.2, 0.0, 0.2]], strict=True)


def test_the_module_says_its_units_once() -> None:
    assert armctl.__doc__ is not None and "degrees" in armctl.__doc__ and "metres" in armctl.__doc__
    assert armctl.__version__ == "0.1.0"
    for name in armctl.__all__:
        assert getattr(armctl, name).__doc__, name
