//! An imported arm as a commented config file that `armctl check` accepts.

use super::urdf::{ImportedJoint, UrdfArm};
use glam::DVec3;
use std::fmt::Write;

/// Below this a coordinate is rounding noise of the frame arithmetic
/// (1e-12 m is a millionth of a micrometre): written as 0.
const NOISE: f64 = 1e-12;

/// How far below the base link's origin an imported config's floor lies,
/// metres: a little, so the base's own joints never count as under it.
const FLOOR_BELOW_BASE_M: f64 = 0.005;

/// A number as TOML: the shortest text that reads back as the same f64,
/// rounding noise as 0 and never `-0`.
fn num(v: f64) -> String {
    // A value a hair from a round one (0.09357500000000002) is the round
    // one plus rounding noise: written round, it reads better and moves
    // nothing by more than 1e-13.
    let round = (v * 1e12).round() / 1e12;
    let v = if (round - v).abs() < 1e-13 { round } else { v };
    if v.abs() < NOISE {
        "0".to_string()
    } else {
        format!("{v}")
    }
}

fn vec3(v: DVec3) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

/// A TOML basic string.
fn quoted(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The config for `arm`, imported from the file `source`: its joints and
/// DOFs, no servos (a DOF without one is still moved by the IK), the
/// simulated bus.
pub fn config_text(arm: &UrdfArm, source: &str) -> String {
    let mut t = String::new();
    header(&mut t, arm, source);
    let _ = writeln!(t, "name = {}", quoted(&arm.name));
    let _ = writeln!(t);
    let _ = writeln!(t, "[bus]");
    let _ = writeln!(
        t,
        "port = \"sim\"      # the simulated bus; or a device, e.g. \"/dev/ttyUSB0\""
    );
    let _ = writeln!(t, "baud = 1000000");
    let _ = writeln!(t);
    ik_section(&mut t, arm);
    workspace_section(&mut t, arm);
    for j in &arm.joints {
        joint_section(&mut t, j);
    }
    t
}

/// The file's opening comment: where it came from and how to read it.
fn header(t: &mut String, arm: &UrdfArm, source: &str) {
    let _ = writeln!(
        t,
        "# {}: imported from {} by `armctl import urdf`",
        arm.name, source
    );
    let _ = writeln!(
        t,
        "# (the chain from link `{}` to link `{}`).",
        arm.base_link, arm.tip_link
    );
    let _ = writeln!(t, "#");
    let _ = writeln!(
        t,
        "# One joint per revolute or continuous URDF joint, its DOF named as the"
    );
    let _ = writeln!(
        t,
        "# URDF joint, so angles read as the URDF's. Each joint's frame is the URDF"
    );
    let _ = writeln!(
        t,
        "# link's turned so that its axis is local +Y (`twist`: the next joint or the"
    );
    let _ = writeln!(
        t,
        "# tool lies along it) or local +Z (`hinge`, `swing_z`: local +Y points on"
    );
    let _ = writeln!(
        t,
        "# toward the next joint); `direction` and `z_axis` are those axes at rest in"
    );
    let _ = writeln!(
        t,
        "# the parent joint's frame. Fixed joints are folded into the offsets{}.",
        if arm.folded.is_empty() {
            String::new()
        } else {
            format!(" ({})", arm.folded.join(", "))
        }
    );
    let _ = writeln!(
        t,
        "# The tool (`tool_m`, `tool_rpy_deg`) is the tip link's frame; its origin is E."
    );
    let _ = writeln!(
        t,
        "# No servos yet: add `servo = {{ id, model, ... }}` to each DOF (or run"
    );
    let _ = writeln!(
        t,
        "# `armctl setup`); until then `--dry-run` and the IK use the DOFs as they are."
    );
    let _ = writeln!(t);
}

/// `[ik]`: the tip link's frame as the tool, every DOF movable.
fn ik_section(t: &mut String, arm: &UrdfArm) {
    let _ = writeln!(t, "[ik]");
    let last = arm
        .joints
        .last()
        .map(|j| j.name.as_str())
        .unwrap_or_default();
    let _ = writeln!(
        t,
        "effector = {}       # the joint that carries the tool",
        quoted(last)
    );
    let _ = writeln!(
        t,
        "tool_m = {}          # E, in that joint's frame",
        vec3(arm.tool_m)
    );
    let rpy = arm.tool_rpy_deg();
    let _ = writeln!(
        t,
        "tool_rpy_deg = [{}, {}, {}]   # the tip link's rotation there (URDF roll, pitch, yaw)",
        num(rpy[0]),
        num(rpy[1]),
        num(rpy[2])
    );
    let pointer = arm.tool_rotation * DVec3::X;
    let _ = writeln!(
        t,
        "pointer = {}         # `point` aims the tool's +x",
        vec3(pointer)
    );
    let _ = writeln!(
        t,
        "movable = \"all\"      # every DOF may move, with a servo or not"
    );
    let _ = writeln!(t, "tolerance_mm = 0.1");
}

/// `[workspace]`: a floor a little below the base link's origin.
fn workspace_section(t: &mut String, arm: &UrdfArm) {
    // The base link's origin is where a maker's URDF puts the mounting
    // face; the floor goes a little below it (and never above the first
    // joint, which the config's rules refuse).
    let first_z = arm.joints.first().map_or(0.0, |j| j.offset_m.z);
    let floor_z_m = first_z.min(0.0) - FLOOR_BELOW_BASE_M;
    let _ = writeln!(t);
    let _ = writeln!(t, "[workspace]");
    let _ = writeln!(
        t,
        "# The surface the arm stands on: no point of it may go below this height"
    );
    let _ = writeln!(
        t,
        "# (metres, base frame; 5 mm below the base link's origin). Lower it if the"
    );
    let _ = writeln!(
        t,
        "# arm is mounted above its surface; delete the line for no floor."
    );
    let _ = writeln!(t, "floor_z_m = {}", num(floor_z_m));
}

/// One `[[joint]]` and its `[[joint.dof]]`.
fn joint_section(t: &mut String, j: &ImportedJoint) {
    let _ = writeln!(t);
    let _ = writeln!(
        t,
        "# URDF joint `{}`{}.",
        j.name,
        j.line.map_or_else(String::new, |l| format!(" (line {l})"))
    );
    let _ = writeln!(t, "[[joint]]");
    let _ = writeln!(t, "name = {}", quoted(&j.name));
    if let Some(p) = &j.parent_bone {
        let _ = writeln!(t, "parent = {}", quoted(p));
    }
    let _ = writeln!(t, "kind = \"{}\"", j.kind.name());
    let _ = writeln!(t, "offset_m = {}", vec3(j.offset_m));
    let _ = writeln!(t, "direction = {}", vec3(j.direction));
    let _ = writeln!(t, "z_axis = {}", vec3(j.z_axis));
    let _ = writeln!(t, "orientation = {}", vec3(j.orientation));
    let _ = writeln!(
        t,
        "bone = {{ name = {}, length_m = {} }}",
        quoted(&j.bone_name),
        num(j.bone_length_m)
    );
    let _ = writeln!(t);
    let _ = writeln!(t, "[[joint.dof]]");
    let _ = writeln!(t, "name = {}", quoted(&j.dof.name));
    let _ = writeln!(t, "axis = \"{}\"", j.dof.axis.name());
    let _ = writeln!(
        t,
        "min_deg = {}{}",
        num(j.dof.min_deg),
        if j.dof.continuous {
            "       # continuous: a full turn"
        } else {
            ""
        }
    );
    let _ = writeln!(t, "max_deg = {}", num(j.dof.max_deg));
    let _ = writeln!(t, "home_deg = {}", num(j.dof.home_deg));
}
