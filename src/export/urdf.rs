//! URDF: links, one revolute joint per DOF with its axis and limits in
//! radians, and a fixed tip link at the tool frame (its origin E).
//!
//! A joint with several DOFs becomes a chain of revolute joints at the same
//! point: the first carries the joint's offset and rest rotation, the others
//! sit at identity, exactly the ordered product the skeleton uses. The link
//! after a joint's last DOF is its bone, by name; bones are drawn as
//! cylinders along each joint's +Y.

use crate::config::ArmConfig;
use crate::skeleton::{JointId, Skeleton};
use glam::{DQuat, DVec3, EulerRot};
use std::fmt::Write;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// A number as URDF text (never `-0`).
fn num(v: f64) -> f64 {
    if v == 0.0 {
        0.0
    } else {
        v
    }
}

fn xyz(v: DVec3) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw)·Ry(pitch)·Rx(roll).
fn rpy(q: DQuat) -> String {
    let (yaw, pitch, roll) = q.to_euler(EulerRot::ZYX);
    format!("{} {} {}", num(roll), num(pitch), num(yaw))
}

/// The link that carries joint `j`'s frame (after all its DOFs): its bone.
fn frame_link(sk: &Skeleton, j: JointId) -> String {
    sk.bone(j).name.clone()
}

/// The link after DOF `k` of joint `j`: the bone after the last DOF, a
/// link of its own between two DOFs of one joint.
fn dof_link(sk: &Skeleton, j: JointId, k: usize) -> String {
    let joint = sk.joint(j);
    if k + 1 == joint.dofs.len() {
        frame_link(sk, j)
    } else {
        format!("{}__{}", joint.name, sk.dofs_of(j)[k].name)
    }
}

/// Where a joint element sits: between its two links, at its origin.
struct Place<'a> {
    parent: &'a str,
    child: &'a str,
    xyz: DVec3,
    rpy: DQuat,
}

/// A DOF's link, with its bone as a cylinder where it carries one
/// (`bone_m`, its length).
fn link_element(out: &mut String, link: &str, bone_m: Option<f64>) {
    let _ = writeln!(out, "  <link name=\"{}\">", escape(link));
    if let Some(length) = bone_m {
        // The bone, along +Y: a URDF cylinder stands on +Z, turned by -90° about X.
        let _ = writeln!(out, "    <visual>");
        let _ = writeln!(
            out,
            "      <origin xyz=\"0 {} 0\" rpy=\"{} 0 0\"/>",
            length / 2.0,
            -std::f64::consts::FRAC_PI_2
        );
        let _ = writeln!(
            out,
            "      <geometry><cylinder radius=\"0.012\" length=\"{length}\"/></geometry>"
        );
        let _ = writeln!(out, "    </visual>");
    }
    let _ = writeln!(out, "  </link>");
}

/// A DOF's revolute joint at `place`, its limits and `velocity` (rad/s).
fn joint_element(out: &mut String, dof: &crate::skeleton::Dof, place: &Place<'_>, velocity: f64) {
    let _ = writeln!(
        out,
        "  <joint name=\"{}\" type=\"revolute\">",
        escape(&dof.name)
    );
    let _ = writeln!(out, "    <parent link=\"{}\"/>", escape(place.parent));
    let _ = writeln!(out, "    <child link=\"{}\"/>", escape(place.child));
    let _ = writeln!(
        out,
        "    <origin xyz=\"{}\" rpy=\"{}\"/>",
        xyz(place.xyz),
        rpy(place.rpy)
    );
    let _ = writeln!(out, "    <axis xyz=\"{}\"/>", xyz(dof.axis.unit()));
    let _ = writeln!(
        out,
        "    <limit lower=\"{}\" upper=\"{}\" effort=\"1.0\" velocity=\"{velocity}\"/>",
        dof.limits.min_rad, dof.limits.max_rad
    );
    let _ = writeln!(out, "  </joint>");
}

/// The configured arm as a URDF document (REP 103 base frame, metres,
/// radians). Joint velocity limits come from `[motion]`.
pub fn urdf(config: &ArmConfig) -> String {
    let sk = &config.skeleton;
    let velocity = config.motion.max_velocity_dps.to_radians();
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\"?>");
    let _ = writeln!(out, "<robot name=\"{}\">", escape(&config.name));
    let _ = writeln!(out, "  <link name=\"base_link\"/>");
    for (i, joint) in sk.joints().iter().enumerate() {
        let id = JointId(i);
        let parent_link = joint
            .parent
            .map_or_else(|| "base_link".to_string(), |p| frame_link(sk, p));
        let mut parent = parent_link;
        for (k, dof) in sk.dofs_of(id).iter().enumerate() {
            let link = dof_link(sk, id, k);
            let (origin_xyz, origin_rpy) = if k == 0 {
                (joint.offset_m, joint.rest)
            } else {
                (DVec3::ZERO, DQuat::IDENTITY)
            };
            let bone_m = (k + 1 == joint.dofs.len()).then(|| sk.bone(id).length_m);
            link_element(&mut out, &link, bone_m);
            let place = Place {
                parent: &parent,
                child: &link,
                xyz: origin_xyz,
                rpy: origin_rpy,
            };
            joint_element(&mut out, dof, &place, velocity);
            parent = link;
        }
    }
    let effector = config.ik.effector;
    let _ = writeln!(out, "  <link name=\"tip\"/>");
    let _ = writeln!(out, "  <joint name=\"tip_fixed\" type=\"fixed\">");
    let _ = writeln!(
        out,
        "    <parent link=\"{}\"/>",
        escape(&frame_link(sk, effector))
    );
    let _ = writeln!(out, "    <child link=\"tip\"/>");
    // The tool frame: E and the tool's rotation in the effector's frame.
    let tool = config.ik.tool;
    let _ = writeln!(
        out,
        "    <origin xyz=\"{}\" rpy=\"{}\"/>",
        xyz(tool.point_m),
        rpy(tool.rotation)
    );
    let _ = writeln!(out, "  </joint>");
    let _ = writeln!(out, "</robot>");
    out
}
