//! Every config rule, broken once: each error names the file, line:column,
//! key and the rule.

mod common;

use armctl::config::{ArmConfig, ConfigError, Invalid};
use std::path::Path;

/// A small valid arm; tests replace one line of it.
const BASE: &str = r#"name = "test-arm"

[bus]
port = "sim"
baud = 1000000

[ik]
effector = "elbow"
movable = "servo-driven"

[[joint]]
name = "shoulder"
kind = "ball"
direction = [0, 0, 1]
z_axis = [0, 1, 0]
orientation = [-1, 0, 0]
bone = { name = "upper_arm", length_m = 0.2 }

[[joint.dof]]
name = "yaw"
axis = "twist"
min_deg = -90
max_deg = 90
servo = { id = 1, model = "XM430-W350" }

[[joint.dof]]
name = "pitch"
axis = "swing_z"
min_deg = -45
max_deg = 45
home_deg = 10
servo = { id = 2, model = "XM430-W350" }

[[joint.dof]]
name = "roll"
axis = "swing_x"
min_deg = -30
max_deg = 30
servo = { id = 3, model = "XL430-W250", direction = "reversed" }

[[joint]]
name = "elbow"
parent = "upper_arm"
kind = "hinge"
bone = { name = "forearm", length_m = 0.15 }

[[joint.dof]]
name = "flex"
axis = "swing_z"
min_deg = 0
max_deg = 120
home_deg = 45
servo = { id = 4, model = "XC330-M288" }
"#;

fn with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "the base config has no `{from}`");
    BASE.replacen(from, to, 1)
}

fn load(text: &str) -> Result<ArmConfig, ConfigError> {
    ArmConfig::from_toml(text, Path::new("arms/test.toml"))
}

/// The 1-based number of the `n`th line (from 1) that holds `pattern`.
fn nth_line(text: &str, pattern: &str, n: usize) -> usize {
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.contains(pattern))
        .nth(n - 1)
        .map(|(i, _)| i + 1)
        .unwrap_or_else(|| panic!("no line {n} holds `{pattern}`"))
}

/// Loads `text`, expects it to be refused, and checks the error's key, line
/// (the first line holding `line_text`) and rule.
fn refused(text: &str, key: &str, line_text: &str, rule: &str) -> Invalid {
    refused_at(text, key, nth_line(text, line_text, 1), rule)
}

/// As [`refused`], with the line given by number.
fn refused_at(text: &str, key: &str, line: usize, rule: &str) -> Invalid {
    let err = match load(text) {
        Ok(_) => panic!("accepted a config that breaks `{rule}`"),
        Err(e) => e,
    };
    let inv = err
        .invalid()
        .unwrap_or_else(|| panic!("not an Invalid error: {err}"))
        .clone();
    let msg = err.to_string();
    assert_eq!(inv.path, key, "{msg}");
    assert_eq!(inv.line, line, "{msg}");
    assert!(
        inv.rule.contains(rule),
        "rule `{}` lacks `{rule}`",
        inv.rule
    );
    assert!(
        msg.starts_with(&format!(
            "arms/test.toml:{}:{}: `{}`: ",
            inv.line, inv.column, inv.key
        )),
        "{msg}"
    );
    inv
}

#[test]
fn the_base_config_is_valid() {
    let cfg = load(BASE).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(cfg.skeleton.dofs().len(), 4);
    assert_eq!(cfg.name, "test-arm");
}

#[test]
fn shipped_configs_are_valid() {
    assert_eq!(common::arm().skeleton.dofs().len(), 7);
    assert_eq!(common::humanoid().skeleton.joints().len(), 23);
}

#[test]
fn unknown_keys_are_rejected_everywhere() {
    refused(
        &with("name = \"test-arm\"", "name = \"test-arm\"\ncolour = 3"),
        "colour",
        "colour",
        "unknown field `colour`",
    );
    refused(
        &with("kind = \"hinge\"", "kind = \"hinge\"\nstiffness = 2"),
        "joint[1].stiffness",
        "stiffness",
        "unknown field `stiffness`",
    );
    refused(
        &with("home_deg = 45", "home_deg = 45\nspeed = 1"),
        "joint[1].dof[0].speed",
        "speed",
        "unknown field `speed`",
    );
    refused(
        &with(
            "model = \"XC330-M288\" }",
            "model = \"XC330-M288\", torque = 1 }",
        ),
        "joint[1].dof[0].servo.torque",
        "torque = 1",
        "unknown field `torque`",
    );
    refused(
        &with("baud = 1000000", "baud = 1000000\nparity = 1"),
        "bus.parity",
        "parity",
        "unknown field `parity`",
    );
}

#[test]
fn a_wrong_type_names_its_key() {
    refused(
        &with("min_deg = -45", "min_deg = \"low\""),
        "joint[0].dof[1].min_deg",
        "min_deg = \"low\"",
        "expected",
    );
}

#[test]
fn a_syntax_error_names_its_line() {
    let inv = refused(
        &with("max_deg = 45", "max_deg = = 45"),
        "(syntax)",
        "max_deg = = 45",
        "",
    );
    assert!(inv.column > 1);
}

#[test]
fn min_must_not_exceed_max() {
    refused(
        &with("min_deg = -45", "min_deg = 50"),
        "joint[0].dof[1].min_deg",
        "min_deg = 50",
        "must not exceed max_deg",
    );
}

#[test]
fn home_must_lie_within_limits() {
    refused(
        &with("home_deg = 10", "home_deg = 60"),
        "joint[0].dof[1].home_deg",
        "home_deg = 60",
        "within the limits",
    );
    // The default home (0) must fit too; a missing key is shown at its table.
    let text = with(
        "min_deg = 0\nmax_deg = 120\nhome_deg = 45",
        "min_deg = 10\nmax_deg = 120",
    );
    refused_at(
        &text,
        "joint[1].dof[0].home_deg",
        nth_line(&text, "[[joint.dof]]", 4),
        "within the limits",
    );
}

#[test]
fn lengths_must_be_finite_and_positive() {
    refused(
        &with("length_m = 0.15", "length_m = 0"),
        "joint[1].bone.length_m",
        "length_m = 0 ",
        "must be a length from 0.0001 to 100 m",
    );
    refused(
        &with("length_m = 0.15", "length_m = -0.1"),
        "joint[1].bone.length_m",
        "length_m = -0.1",
        "must be a length from 0.0001 to 100 m",
    );
    refused(
        &with("length_m = 0.15", "length_m = nan"),
        "joint[1].bone.length_m",
        "length_m = nan",
        "must be a length from 0.0001 to 100 m",
    );
    refused(
        &with("length_m = 0.15", "length_m = inf"),
        "joint[1].bone.length_m",
        "length_m = inf",
        "must be a length from 0.0001 to 100 m",
    );
}

#[test]
fn every_number_must_be_finite() {
    refused(
        &with("max_deg = 45", "max_deg = inf"),
        "joint[0].dof[1].max_deg",
        "max_deg = inf",
        "finite",
    );
    refused(
        &with("home_deg = 10", "home_deg = nan"),
        "joint[0].dof[1].home_deg",
        "home_deg = nan",
        "finite",
    );
    refused(
        &with("direction = [0, 0, 1]", "direction = [0, nan, 1]"),
        "joint[0].direction",
        "nan, 1",
        "finite",
    );
    refused(
        &with(
            "kind = \"hinge\"",
            "kind = \"hinge\"\noffset_m = [0, inf, 0]",
        ),
        "joint[1].offset_m",
        "offset_m",
        "distance within ±100 m",
    );
    refused(
        &with("orientation = [-1, 0, 0]", "orientation = [-inf, 0, 0]"),
        "joint[0].orientation",
        "-inf",
        "finite",
    );
    refused(
        &with(
            "movable = \"servo-driven\"",
            "movable = \"servo-driven\"\ntolerance_mm = nan",
        ),
        "ik.tolerance_mm",
        "tolerance_mm",
        "above 0 and at most 100 mm",
    );
}

#[test]
fn finite_but_absurd_numbers_are_refused_by_the_right_key() {
    for (line, rule) in [
        ("length_m = 1e308", "must be a length from"),
        ("length_m = 5e-324", "must be a length from"),
        ("length_m = 100.5", "must be a length from"),
    ] {
        refused(
            &with("length_m = 0.15", line),
            "joint[1].bone.length_m",
            line,
            rule,
        );
    }
    refused(
        &with(
            "kind = \"hinge\"",
            "kind = \"hinge\"\noffset_m = [1e308, 0, 0]",
        ),
        "joint[1].offset_m",
        "offset_m",
        "distance within ±100 m",
    );
    refused(
        &with(
            "movable = \"servo-driven\"",
            "movable = \"servo-driven\"\ntolerance_mm = 1e308",
        ),
        "ik.tolerance_mm",
        "tolerance_mm",
        "at most 100 mm",
    );
    refused(
        &with(
            "movable = \"servo-driven\"",
            "movable = \"servo-driven\"\npointer = [0, 0, 0]",
        ),
        "ik.pointer",
        "pointer",
        "not all zero",
    );
}

#[test]
fn huge_direction_vectors_are_directions() {
    // Only the direction of these matters: 1e308 along x is +x, not an
    // overflow to infinity (or to "the zero vector").
    let cfg = load(&with(
        "movable = \"servo-driven\"",
        "movable = \"servo-driven\"\npointer = [1e308, 0, 0]",
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert!((cfg.ik.pointer_local - glam::DVec3::X).length() < 1e-12);
    let cfg = load(&with("direction = [0, 0, 1]", "direction = [0, 0, 1e308]"))
        .unwrap_or_else(|e| panic!("{e}"));
    let plain = load(BASE).unwrap_or_else(|e| panic!("{e}"));
    let (a, b) = (cfg.skeleton.home_angles(), plain.skeleton.home_angles());
    let tip = |c: &armctl::config::ArmConfig, p| c.skeleton.forward(p).tip(c.ik.effector);
    assert!((tip(&cfg, &a) - tip(&plain, &b)).length() < 1e-12);
}

#[test]
fn names_must_be_unique() {
    let text = with("name = \"elbow\"", "name = \"shoulder\"");
    refused_at(
        &text,
        "joint[1].name",
        nth_line(&text, "name = \"shoulder\"", 2),
        "already used",
    );
    refused(
        &with("name = \"forearm\"", "name = \"upper_arm\""),
        "joint[1].bone.name",
        "name = \"upper_arm\", length_m = 0.15",
        "already used",
    );
    let text = with("name = \"flex\"", "name = \"yaw\"");
    refused_at(
        &text,
        "joint[1].dof[0].name",
        nth_line(&text, "name = \"yaw\"", 2),
        "already used",
    );
}

#[test]
fn servo_ids_must_be_unique_and_in_range() {
    refused(
        &with("id = 4,", "id = 2,"),
        "joint[1].dof[0].servo.id",
        "id = 2, model = \"XC330",
        "already used",
    );
    refused(
        &with("id = 4,", "id = 253,"),
        "joint[1].dof[0].servo.id",
        "id = 253",
        "0..=252",
    );
    refused(
        &with("id = 4,", "id = 300,"),
        "joint[1].dof[0].servo.id",
        "id = 300",
        "0..=252",
    );
    refused(
        &with("id = 4,", "id = -1,"),
        "joint[1].dof[0].servo.id",
        "id = -1",
        "0..=252",
    );
}

#[test]
fn dof_count_must_match_the_joint_kind() {
    // A hinge with a twist.
    refused(
        &with(
            "axis = \"swing_z\"\nmin_deg = 0",
            "axis = \"twist\"\nmin_deg = 0",
        ),
        "joint[1].kind",
        "kind = \"hinge\"",
        "exactly one DOF",
    );
    // A ball with two DOFs.
    refused(
        &with("kind = \"ball\"", "kind = \"swing_twist\"\n# was ball"),
        "joint[0].kind",
        "kind = \"swing_twist\"",
        "one twist and one swing",
    );
    // A swing2 with a twist.
    let two_swings = with("kind = \"hinge\"", "kind = \"swing2\"");
    refused(
        &two_swings,
        "joint[1].kind",
        "kind = \"swing2\"",
        "swing_x and one about swing_z",
    );
}

#[test]
fn unknown_names_in_values_are_rejected() {
    refused(
        &with("kind = \"hinge\"", "kind = \"saddle\""),
        "joint[1].kind",
        "saddle",
        "unknown joint kind",
    );
    refused(
        &with("axis = \"swing_x\"", "axis = \"swing_y\""),
        "joint[0].dof[2].axis",
        "swing_y",
        "unknown axis",
    );
    refused(
        &with("model = \"XC330-M288\"", "model = \"AX-12A\""),
        "joint[1].dof[0].servo.model",
        "AX-12A",
        "unknown servo model",
    );
    refused(
        &with("model = \"XC330-M288\"", "model = \"XC330-M288\", mode = \"velocity\""),
        "joint[1].dof[0].servo.mode",
        "velocity",
        "unknown operating mode \"velocity\" (known: position, extended-position, current-position)",
    );
    // A mode the model does not have: the XL430 senses no current.
    refused(
        &with(
            "model = \"XL430-W250\", direction = \"reversed\"",
            "model = \"XL430-W250\", direction = \"reversed\", mode = \"current-position\"",
        ),
        "joint[0].dof[2].servo.mode",
        "model = \"XL430-W250\"",
        "the XL430-W250 has no current-position mode (it senses no current)",
    );
    refused(
        &with("direction = \"reversed\"", "direction = \"backwards\""),
        "joint[0].dof[2].servo.direction",
        "backwards",
        "\"normal\" or \"reversed\"",
    );
    refused(
        &with("movable = \"servo-driven\"", "movable = \"some\""),
        "ik.movable",
        "movable = \"some\"",
        "\"all\" or \"servo-driven\"",
    );
}

#[test]
fn the_tree_must_have_one_root_and_known_parents() {
    refused(
        &with("parent = \"upper_arm\"", "parent = \"femur\""),
        "joint[1].parent",
        "femur",
        "no bone is named `femur`",
    );
    let text = with("parent = \"upper_arm\"\n", "");
    refused_at(
        &text,
        "joint[1].parent",
        nth_line(&text, "[[joint]]", 2),
        "only the root joint may have no parent",
    );
    refused(
        &with(
            "direction = [0, 0, 1]",
            "parent = \"forearm\"\ndirection = [0, 0, 1]",
        ),
        "joint[0].parent",
        "parent = \"forearm\"",
        "no root joint",
    );
}

#[test]
fn frames_must_be_well_formed() {
    refused(
        &with("z_axis = [0, 1, 0]", "z_axis = [0, 1, 1]"),
        "joint[0].z_axis",
        "z_axis = [0, 1, 1]",
        "perpendicular",
    );
    refused(
        &with("direction = [0, 0, 1]", "direction = [0, 0, 0]"),
        "joint[0].direction",
        "direction = [0, 0, 0]",
        "zero vector",
    );
    refused(
        &with("orientation = [-1, 0, 0]", "orientation = [0, 2, 0]"),
        "joint[0].orientation",
        "orientation = [0, 2, 0]",
        "must not lie along the bone",
    );
}

#[test]
fn ik_settings_are_checked() {
    refused(
        &with("effector = \"elbow\"", "effector = \"hand\""),
        "ik.effector",
        "effector = \"hand\"",
        "no joint is named \"hand\"",
    );
    refused(
        &with(
            "movable = \"servo-driven\"",
            "movable = \"servo-driven\"\nmax_passes = 0",
        ),
        "ik.max_passes",
        "max_passes",
        "1..=100000",
    );
    refused(
        &with(
            "movable = \"servo-driven\"",
            "movable = \"servo-driven\"\npointer = [0, 0, 0]",
        ),
        "ik.pointer",
        "pointer",
        "not all zero",
    );
    // No servo at all and only servo-driven DOFs may move: nothing to move.
    let no_servos: String = BASE
        .lines()
        .filter(|l| !l.starts_with("servo"))
        .collect::<Vec<_>>()
        .join("\n");
    refused(
        &no_servos,
        "ik.movable",
        "movable = \"servo-driven\"",
        "nothing to turn",
    );
}

#[test]
fn the_bus_is_checked() {
    refused(
        &with("baud = 1000000", "baud = 1234"),
        "bus.baud",
        "baud = 1234",
        "must be one of",
    );
    refused(
        &with("baud = 1000000", "baud = 1000000\nlow_latency = \"yes\""),
        "bus.low_latency",
        "low_latency = \"yes\"",
        "expected a boolean",
    );
    refused(
        &with("port = \"sim\"", "port = \"\""),
        "bus.port",
        "port = \"\"",
        "serial device path",
    );
}

#[test]
fn servo_ranges_must_fit_the_position_range() {
    refused(
        &with("max_deg = 120", "max_deg = 190"),
        "joint[1].dof[0].max_deg",
        "max_deg = 190",
        "outside the position range",
    );
    refused(
        &with(
            "model = \"XC330-M288\" }",
            "model = \"XC330-M288\", zero_offset_ticks = -2100 }",
        ),
        "joint[1].dof[0].min_deg",
        "min_deg = 0",
        "outside the position range",
    );
}

#[test]
fn an_unreadable_file_names_it() {
    let err = ArmConfig::load(Path::new("no/such/arm.toml"))
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.starts_with("no/such/arm.toml: cannot read"), "{err}");
}

#[test]
fn the_real_arms_load() {
    for (file, dofs, gripper) in [
        ("config/wx250s.toml", 6, 9),
        ("config/vx300s.toml", 6, 9),
        ("config/open_manipulator_x.toml", 4, 15),
    ] {
        let cfg = common::load(file);
        assert_eq!(cfg.skeleton.dofs().len(), dofs, "{file}");
        assert_eq!(
            cfg.gripper.as_ref().map(|g| g.servo.spec.id),
            Some(gripper),
            "{file}"
        );
    }
}

#[test]
fn a_shadow_needs_its_own_id_and_a_servo_to_follow() {
    let shadowed = |shadow: &str| {
        with(
            "servo = { id = 2, model = \"XM430-W350\" }",
            &format!("servo = {{ id = 2, model = \"XM430-W350\" }}\nshadow = {shadow}"),
        )
    };
    let ok = shadowed("{ id = 7, model = \"XM430-W350\", direction = \"reversed\" }");
    let cfg = load(&ok).unwrap_or_else(|e| panic!("{e}"));
    let pitch = cfg
        .skeleton
        .find_dof("pitch")
        .unwrap_or_else(|| panic!("pitch"));
    let shadow = cfg.actuators.servo_of(pitch).and_then(|s| s.shadow);
    assert_eq!(shadow.map(|s| (s.id, s.reversed)), Some((7, true)));
    let text = shadowed("{ id = 2, model = \"XM430-W350\" }");
    refused(
        &text,
        "joint[0].dof[1].shadow.id",
        "shadow =",
        "not its primary's (2)",
    );
    let text = shadowed("{ id = 3, model = \"XM430-W350\" }");
    refused(
        &text,
        "joint[0].dof[1].shadow.id",
        "shadow =",
        "already used by",
    );
    let text = shadowed("{ id = 9, model = \"XM430-W350\", speed = 3 }");
    assert!(load(&text).is_err_and(|e| e.to_string().contains("speed")));
    // A DOF without a servo has nothing for a shadow to follow.
    let text = with(
        "servo = { id = 4, model = \"XC330-M288\" }",
        "shadow = { id = 9, model = \"XC330-M288\" }",
    );
    refused(
        &text,
        "joint[1].dof[0].shadow",
        "shadow =",
        "a shadow follows a servo",
    );
}

#[test]
fn the_gripper_s_rules() {
    let gripper = |body: &str| format!("{BASE}\n[gripper]\n{body}\n");
    let ok = gripper(
        "servo = { id = 9, model = \"XM430-W350\" }\nopen_deg = 30\nclosed_deg = -30\ncurrent_limit_ma = 300",
    );
    let cfg = load(&ok).unwrap_or_else(|e| panic!("{e}"));
    let g = cfg.gripper.unwrap_or_else(|| panic!("no gripper"));
    assert_eq!(
        g.servo.current_limit_units,
        Some(112),
        "300 mA in 2.69 mA units"
    );
    assert_eq!(g.servo.range_ticks(), (2048 - 341, 2048 + 341));
    let base_lines = BASE.lines().count();
    // Its id is the arm's already.
    let text = gripper("servo = { id = 3, model = \"XM430-W350\" }\nopen_deg = 30\nclosed_deg = -30\ncurrent_limit_ma = 300");
    refused_at(
        &text,
        "gripper.servo.id",
        base_lines + 3,
        "already used by the arm",
    );
    // Current-based position control needs its current, and a model that senses one.
    let text =
        gripper("servo = { id = 9, model = \"XM430-W350\" }\nopen_deg = 30\nclosed_deg = -30");
    refused_at(
        &text,
        "gripper.current_limit_ma",
        base_lines + 2,
        "give it in mA",
    );
    let text = gripper("servo = { id = 9, model = \"XL430-W250\", mode = \"current-position\" }\nopen_deg = 30\nclosed_deg = -30");
    refused_at(
        &text,
        "gripper.servo.mode",
        base_lines + 3,
        "senses no current",
    );
    let text = gripper("servo = { id = 9, model = \"XM430-W350\" }\nopen_deg = 30\nclosed_deg = -30\ncurrent_limit_ma = 9000");
    refused_at(&text, "gripper.current_limit_ma", base_lines + 6, "at most");
    // Degrees without a map, metres with one; open and closed apart.
    let text = gripper("servo = { id = 9, model = \"XM430-W350\" }\nopen_m = 0.02\nclosed_deg = -30\ncurrent_limit_ma = 300");
    refused_at(
        &text,
        "gripper.open_deg",
        base_lines + 2,
        "degrees go without `opening`",
    );
    let text = gripper("servo = { id = 9, model = \"XM430-W350\" }\nopen_deg = 30\nclosed_deg = 30\ncurrent_limit_ma = 300");
    refused_at(&text, "gripper.closed_deg", base_lines + 5, "must differ");
    let text = gripper("servo = { id = 9, model = \"XM430-W350\" }\nopen_deg = 200\nclosed_deg = -30\ncurrent_limit_ma = 300");
    refused_at(
        &text,
        "gripper.open_deg",
        base_lines + 4,
        "outside the position range",
    );
}

#[test]
fn the_stop_deceleration_is_one_the_servos_can_give() {
    let motion = |value: &str| {
        with(
            "[ik]",
            &format!("[motion]\nmax_velocity_dps = 90\nstop_deceleration_dps2 = {value}\n\n[ik]"),
        )
    };
    for bad in ["0", "-900", "nan", "inf", "10", "1e6"] {
        refused(
            &motion(bad),
            "motion.stop_deceleration_dps2",
            "stop_deceleration_dps2",
            "a deceleration the servos can give",
        );
    }
    let cfg = load(&motion("2000")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(cfg.motion.stop_deceleration_dps2, 2000.0);
    // 2000 °/s² is 93.2 units: rounded up, never a softer stop than asked.
    assert_eq!(cfg.arm_options().stop_deceleration, 94);
    // The default: the profile velocity actually written (66 units, 90.68
    // °/s) to rest within 100 ms.
    let cfg = load(BASE).unwrap_or_else(|e| panic!("{e}"));
    let o = cfg.arm_options();
    assert_eq!((o.profile_velocity, o.stop_deceleration), (66, 43));
    let v_dps = 66.0 * 0.229 * 6.0;
    let a_dps2 = 43.0 * 21.4577;
    assert!(v_dps / a_dps2 <= 0.1, "{}", v_dps / a_dps2);
}

#[test]
fn the_target_bounds_are_at_least_the_arms_reach() {
    let workspace = |line: &str| with("[ik]", &format!("[workspace]\n{line}\n\n[ik]"));
    let cfg = load(BASE).unwrap_or_else(|e| panic!("{e}"));
    let b = cfg.target_bound;
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(b.reach_m, chain.reach_m());
    assert!((b.max_target_m - 3.0 * b.reach_m).abs() < 1e-12);
    assert_eq!(b.max_aim_m, 1000.0);
    for bad in ["0", "-1", "nan", "inf", &format!("{}", b.reach_m * 0.9)] {
        refused(
            &workspace(&format!("max_target_m = {bad}")),
            "workspace.max_target_m",
            "max_target_m",
            "at least",
        );
    }
    // The aim bound is at least the target bound.
    refused(
        &workspace(&format!("max_aim_m = {}", b.max_target_m * 0.5)),
        "workspace.max_aim_m",
        "max_aim_m",
        "at least",
    );
    let cfg =
        load(&workspace("max_target_m = 2.5\nmax_aim_m = 50")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (cfg.target_bound.max_target_m, cfg.target_bound.max_aim_m),
        (2.5, 50.0)
    );
}

#[test]
fn errors_name_the_dof_and_say_a_number() {
    // The message names the DOF by its name, its place in the file is kept
    // in `path`, and a wrong type is said in words.
    let inv = refused(
        &with("min_deg = -45", "min_deg = \"low\""),
        "joint[0].dof[1].min_deg",
        "min_deg = \"low\"",
        "expected a number",
    );
    let base = load(BASE).unwrap_or_else(|e| panic!("{e}"));
    let dof = base.skeleton.dofs()[1].name.clone();
    assert_eq!(inv.key, format!("{dof}.min_deg"));
    assert!(!inv.rule.contains("f64"), "{}", inv.rule);
}

#[test]
fn one_family_a_bus_is_refused_at_the_servo_of_the_other() {
    // A Feetech servo on the default Dynamixel bus: named at its model.
    let inv = refused(
        &with(
            "servo = { id = 1, model = \"XM430-W350\" }",
            "servo = { id = 1, model = \"STS3215\" }",
        ),
        "joint[0].dof[0].servo.model",
        "model = \"STS3215\"",
        "the STS3215 speaks the feetech protocol, but [bus] family is \"dynamixel\": one family a bus",
    );
    assert!(
        inv.rule.contains("set family = \"feetech\""),
        "{}",
        inv.rule
    );
    // A Feetech bus of Dynamixel servos: the first named.
    let feetech = with("baud = 1000000", "baud = 1000000\nfamily = \"feetech\"");
    refused(
        &feetech,
        "joint[0].dof[0].servo.model",
        "model = \"XM430-W350\"",
        "the XM430-W350 speaks the dynamixel protocol, but [bus] family is \"feetech\"",
    );
    // An unknown family, and a rate the family lacks.
    refused(
        &with("baud = 1000000", "baud = 1000000\nfamily = \"herkulex\""),
        "bus.family",
        "family = ",
        "must be \"dynamixel\" or \"feetech\"",
    );
    refused(
        &with("baud = 1000000", "baud = 500000"),
        "bus.baud",
        "baud = 500000",
        "must be one of the dynamixel servos' rates",
    );
    // Feetech's own rates are its, not Dynamixel's.
    let so101 = common::load("config/so101.toml");
    assert_eq!(so101.bus.family, armctl::servo::Protocol::Feetech);
    assert!(armctl::servo::Protocol::Feetech.bauds().contains(&500_000));
}

#[test]
fn teleop_settings_are_checked() {
    let teleop = |section: &str| with("[ik]\n", &format!("{section}\n\n[ik]\n"));
    let good = load(&teleop(
        "[teleop]\nease_s = 2\nmax_leader_speed_dps = 1000\nmap = { yaw = \"waist\" }",
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(good.teleop.ease_s, Some(2.0));
    assert!((good.teleop.max_leader_speed_rad_s - 1000f64.to_radians()).abs() < 1e-12);
    assert_eq!(
        good.teleop.map,
        vec![("yaw".to_string(), "waist".to_string())]
    );
    let default = load(BASE).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        default.teleop.max_leader_speed_rad_s,
        armctl::config::DEFAULT_MAX_LEADER_SPEED_RAD_S
    );
    let text = teleop("[teleop]\nease_s = 0");
    refused(
        &text,
        "teleop.ease_s",
        "ease_s",
        "must be above 0 and at most 60 s",
    );
    let text = teleop("[teleop]\nmax_leader_speed_dps = 12000");
    refused(
        &text,
        "teleop.max_leader_speed_dps",
        "max_leader_speed_dps",
        "at most 9000",
    );
    // The old step bound is refused with the key and the value that replace it.
    let text = teleop("[teleop]\nmax_step_deg = 10");
    refused(
        &text,
        "teleop.max_step_deg",
        "max_step_deg",
        "max_leader_speed_dps = 1000",
    );
    let text = teleop("[teleop]\nmap = { knee = \"waist\" }");
    refused(&text, "teleop.map.knee", "map", "no DOF named `knee`");
    let text = teleop("[teleop]\nspeed = 3");
    assert!(load(&text).is_err_and(|e| e.to_string().contains("speed")));
}

#[test]
fn a_leader_holds_itself_at_a_current_only_where_its_servos_sense_one() {
    let file = |name: &str| {
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(name))
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let as_leader = |text: &str, hold: &str| {
        text.replacen(
            "\n[bus]",
            &format!("role = \"leader\"\n\n[teleop]\n{hold}\n\n[bus]"),
            1,
        )
    };
    let omx = file("config/open_manipulator_x.toml");
    let held = load(&as_leader(&omx, "hold_current_ma = 40")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(held.teleop.hold_current_ma, Some(40.0));
    // Its DOFs' servos run in current-based position control.
    for a in held.actuators.iter() {
        assert_eq!(a.servo.mode, armctl::servo::OperatingMode::CurrentPosition);
    }
    let text = as_leader(&omx, "hold_current_ma = 0");
    refused(
        &text,
        "teleop.hold_current_ma",
        "hold_current_ma",
        "must be above 0 and at most 1000 mA",
    );
    let text = omx.replacen("\n[bus]", "[teleop]\nhold_current_ma = 40\n\n[bus]", 1);
    refused(
        &text,
        "teleop.hold_current_ma",
        "hold_current_ma",
        "only a leader arm holds itself",
    );
    let text = as_leader(&omx, "hold_current_ma = 40").replacen(
        "model = \"XM430-W350\", direction = \"normal\", zero_offset_ticks = 0 }",
        "model = \"XM430-W350\", direction = \"normal\", zero_offset_ticks = 0, mode = \"position\" }",
        1,
    );
    let err = load(&text).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(
        err.contains("runs in current-position mode, not position"),
        "{err}"
    );
    // The STS3215 senses no current: an SO-101 leader is held limp.
    let so101 = file("config/so101_leader.toml").replacen(
        "\n[bus]",
        "\n[teleop]\nhold_current_ma = 40\n\n[bus]",
        1,
    );
    refused(
        &so101,
        "teleop.hold_current_ma",
        "hold_current_ma",
        "the STS3215 of `shoulder_pan` senses no current",
    );
}

/// Ids and Return Delay Times are each family's: a Feetech servo takes id
/// 253 (the Dynamixel X series keeps it reserved), and a delay is a whole
/// number of the family's units its item holds.
#[test]
fn ids_and_return_delays_are_the_familys() {
    let so101 = std::fs::read_to_string(common::repo_path("config/so101.toml")).unwrap_or_default();
    let at_253 = so101.replacen("servo = { id = 6,", "servo = { id = 253,", 1);
    assert_ne!(at_253, so101, "the SO-101's gripper servo is id 6");
    let loaded = ArmConfig::from_toml(&at_253, Path::new("arms/so101.toml"));
    assert!(loaded.is_ok(), "{:?}", loaded.err().map(|e| e.to_string()));
    let odd = with("baud = 1000000", "baud = 1000000\nreturn_delay_us = 7");
    refused(
        &odd,
        "bus.return_delay_us",
        "return_delay_us = 7",
        "a multiple of 2 µs in 0..=508 (the X series counts 2 µs units)",
    );
}
