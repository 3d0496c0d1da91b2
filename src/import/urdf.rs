//! A URDF's chain as the paper's skeleton: one 1-DOF joint per revolute or
//! continuous joint from the base link to the tip link, fixed joints folded
//! into the offsets, the tip link's frame as the tool.
//!
//! The mapping. A URDF joint turns its child link about an axis `a` of any
//! direction; the skeleton's joints turn about their local X, Y (the twist,
//! along the bone) or Z. So each joint's frame is the URDF frame turned by a
//! constant change of basis `C` that carries the local axis onto `a`:
//!
//! - the joint is a **twist** when the next point of the chain (the next
//!   joint, or the tool) lies along `a`: local +Y is `a` (a waist under its
//!   shoulder, a forearm or wrist roll);
//! - otherwise a **hinge**: local +Z is `a` and local +Y points toward the
//!   next point, square to `a`.
//!
//! With `C_k` for joint k (the base link's frame for the world), the
//! skeleton's rest rotation is `C_{k−1}⁻¹ · R_k · C_k` and its offset
//! `C_{k−1}⁻¹ · p_k`, where `(R_k, p_k)` is the URDF origin of joint k with
//! every fixed joint before it folded in; the tool is `C_n⁻¹` times the fixed
//! transform from the last joint's link to the tip link. The skeleton's
//! frames are then the URDF link frames turned by `C`, at every joint value:
//! positions and the tool's frame agree exactly.

use super::ImportError;
use crate::skeleton::{Axis, JointKind, MIN_BONE_LENGTH_M};
use crate::units::{rad_to_deg, rotation_rpy, rpy_rotation};
use glam::{DMat3, DQuat, DVec3};
use std::collections::{HashMap, HashSet};

/// Cosine above which the next point counts as lying along the axis.
const ALONG_AXIS_COS: f64 = 0.999;

/// A rigid transform: rotation, then translation.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Transform {
    rotation: DQuat,
    translation: DVec3,
}

impl Transform {
    const IDENTITY: Transform = Transform {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    fn of(origin: &urdf_rs::Pose) -> Transform {
        let [r, p, y] = *origin.rpy;
        Transform {
            rotation: rpy_rotation(r, p, y),
            translation: DVec3::from_array(*origin.xyz),
        }
    }

    /// `self` then `next` (next expressed in self's frame).
    fn then(&self, next: &Transform) -> Transform {
        Transform {
            rotation: (self.rotation * next.rotation).normalize(),
            translation: self.translation + self.rotation * next.translation,
        }
    }
}

/// One DOF as imported.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedDof {
    /// The URDF joint's name.
    pub name: String,
    /// The local axis it turns about.
    pub axis: Axis,
    /// Lower limit, degrees.
    pub min_deg: f64,
    /// Upper limit, degrees.
    pub max_deg: f64,
    /// Home: 0 clamped into the limits, degrees.
    pub home_deg: f64,
    /// Whether the URDF joint is `continuous` (limits −180…180°).
    pub continuous: bool,
}

/// One skeleton joint as imported: a URDF revolute or continuous joint.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedJoint {
    /// The URDF joint's name.
    pub name: String,
    /// The bone it hangs from; `None` for the root.
    pub parent_bone: Option<String>,
    /// Where it sits in its parent's frame (the base link's for the root), m.
    pub offset_m: DVec3,
    /// Its local +Y at rest, in the parent's frame.
    pub direction: DVec3,
    /// Its local +Z at rest, in the parent's frame.
    pub z_axis: DVec3,
    /// Twist or hinge.
    pub kind: JointKind,
    /// The orientation vector O, local: for a twist, which way the rest of
    /// the arm stands off the axis at rest.
    pub orientation: DVec3,
    /// The bone: the URDF child link.
    pub bone_name: String,
    /// The distance to the next point of the chain, metres.
    pub bone_length_m: f64,
    /// Its one DOF.
    pub dof: ImportedDof,
    /// The line of its `<joint>` element.
    pub line: Option<usize>,
}

/// A URDF chain, imported.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfArm {
    /// The robot's name.
    pub name: String,
    /// The base link (the world frame of the config).
    pub base_link: String,
    /// The tip link (the tool frame).
    pub tip_link: String,
    /// The joints, base first.
    pub joints: Vec<ImportedJoint>,
    /// The tool point in the last joint's frame, metres.
    pub tool_m: DVec3,
    /// The tool frame's rotation in the last joint's frame.
    pub tool_rotation: DQuat,
    /// The fixed joints folded into offsets, in chain order.
    pub folded: Vec<String>,
}

impl UrdfArm {
    /// The tool frame's roll, pitch, yaw, degrees.
    pub fn tool_rpy_deg(&self) -> [f64; 3] {
        rotation_rpy(self.tool_rotation).map(rad_to_deg)
    }
}

/// The line of the element that starts with `<tag` and names `name`.
fn line_of(text: &str, tag: &str, name: &str) -> Option<usize> {
    let needle_dq = format!("name=\"{name}\"");
    let needle_sq = format!("name='{name}'");
    let mut at = 0;
    while let Some(found) = text[at..].find(&format!("<{tag}")) {
        let start = at + found;
        let end = text[start..].find('>').map_or(text.len(), |e| start + e);
        let element = &text[start..end];
        if element.contains(&needle_dq) || element.contains(&needle_sq) {
            return Some(text[..start].matches('\n').count() + 1);
        }
        at = start + 1;
    }
    None
}

/// The robot's tree: each link's joint to its parent, checked.
struct Tree<'a> {
    robot: &'a urdf_rs::Robot,
    /// child link → the joint that carries it.
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
    /// parent link → its child joints.
    children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot, text: &str) -> Result<Tree<'a>, ImportError> {
        let links: HashSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        for j in &robot.joints {
            for link in [&j.parent.link, &j.child.link] {
                if !links.contains(link.as_str()) {
                    return Err(ImportError::MissingLink {
                        joint: j.name.clone(),
                        link: link.clone(),
                        line: line_of(text, "joint", &j.name),
                    });
                }
            }
            if let Some(other) = parent_joint.insert(j.child.link.as_str(), j) {
                return Err(ImportError::Loop {
                    link: j.child.link.clone(),
                    detail: format!("it is the child of both `{}` and `{}`", other.name, j.name),
                    line: line_of(text, "joint", &j.name),
                });
            }
            children.entry(j.parent.link.as_str()).or_default().push(j);
        }
        Ok(Tree {
            robot,
            parent_joint,
            children,
        })
    }

    /// The links no joint carries.
    fn roots(&self) -> Vec<&'a str> {
        self.robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !self.parent_joint.contains_key(l))
            .collect()
    }

    /// The joints from `base` down to `tip`, base first.
    fn path(
        &self,
        base: &str,
        tip: &str,
        text: &str,
    ) -> Result<Vec<&'a urdf_rs::Joint>, ImportError> {
        let mut path = Vec::new();
        let mut seen = HashSet::new();
        let mut at = tip;
        while at != base {
            if !seen.insert(at) {
                return Err(ImportError::Loop {
                    link: at.to_string(),
                    detail: "following the parents from the tip comes back to it".into(),
                    line: line_of(text, "link", at),
                });
            }
            let Some(j) = self.parent_joint.get(at) else {
                return Err(ImportError::NotBelow {
                    tip: tip.to_string(),
                    base: base.to_string(),
                });
            };
            path.push(*j);
            at = j.parent.link.as_str();
        }
        path.reverse();
        Ok(path)
    }

    /// The leaves below `base`, each with how many movable (not fixed)
    /// joints lead to it.
    fn leaves_below(&self, base: &'a str) -> Vec<(&'a str, usize)> {
        let mut out = Vec::new();
        let mut stack = vec![(base, 0usize)];
        let mut seen = HashSet::new();
        while let Some((link, movable)) = stack.pop() {
            if !seen.insert(link) {
                continue;
            }
            match self.children.get(link) {
                Some(kids) if !kids.is_empty() => {
                    for j in kids {
                        let m = movable + usize::from(j.joint_type != urdf_rs::JointType::Fixed);
                        stack.push((j.child.link.as_str(), m));
                    }
                }
                _ => out.push((link, movable)),
            }
        }
        out.sort_unstable();
        out
    }
}

/// The joint's axis, unit, or the error naming it.
fn unit_axis(j: &urdf_rs::Joint, text: &str) -> Result<DVec3, ImportError> {
    DVec3::from_array(*j.axis.xyz)
        .try_normalize()
        .filter(|a| a.is_finite())
        .ok_or_else(|| ImportError::Refused {
            joint: j.name.clone(),
            rule: format!("its axis {:?} is not a direction", *j.axis.xyz),
            line: line_of(text, "joint", &j.name),
        })
}

/// The joint's limits, degrees.
fn limits_deg(j: &urdf_rs::Joint, text: &str) -> Result<(f64, f64, bool), ImportError> {
    if j.joint_type == urdf_rs::JointType::Continuous {
        return Ok((-180.0, 180.0, true));
    }
    let (lo, hi) = (j.limit.lower, j.limit.upper);
    let refuse = |rule: String| ImportError::Refused {
        joint: j.name.clone(),
        rule,
        line: line_of(text, "joint", &j.name),
    };
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(refuse(format!("its limits {lo} … {hi} are not finite")));
    }
    if lo >= hi {
        return Err(refuse(format!(
            "its <limit> lower {lo} must be below upper {hi} (a revolute joint needs a range)"
        )));
    }
    Ok((rad_to_deg(lo), rad_to_deg(hi), false))
}

/// The rotation whose columns are `x`, `y`, `z`.
fn basis(x: DVec3, y: DVec3, z: DVec3) -> DQuat {
    DQuat::from_mat3(&DMat3::from_cols(x, y, z)).normalize()
}

/// `v` made square to unit `a`, or `None` when it lies along `a`.
fn square_to(v: DVec3, a: DVec3) -> Option<DVec3> {
    (v - a * a.dot(v)).try_normalize()
}

/// A chain's movable joints with the fixed transforms around them.
struct Steps<'a> {
    /// Per movable joint: the joint, and its origin with every fixed joint
    /// since the previous movable one folded in.
    joints: Vec<(&'a urdf_rs::Joint, Transform)>,
    /// The fixed transform from the last movable joint's link to the tip.
    tool: Transform,
    folded: Vec<String>,
}

fn steps<'a>(path: &[&'a urdf_rs::Joint], text: &str) -> Result<Steps<'a>, ImportError> {
    use urdf_rs::JointType as T;
    let mut joints = Vec::new();
    let mut pending = Transform::IDENTITY;
    let mut folded = Vec::new();
    for j in path {
        let refuse = |rule: &str| ImportError::Refused {
            joint: j.name.clone(),
            rule: rule.to_string(),
            line: line_of(text, "joint", &j.name),
        };
        if j.mimic.is_some() {
            return Err(refuse(
                "it mimics another joint (a `<mimic>`): a chain's joints move on their own",
            ));
        }
        match j.joint_type {
            T::Fixed => {
                pending = pending.then(&Transform::of(&j.origin));
                folded.push(j.name.clone());
            }
            T::Revolute | T::Continuous => {
                joints.push((*j, pending.then(&Transform::of(&j.origin))));
                pending = Transform::IDENTITY;
            }
            T::Prismatic => {
                return Err(refuse(
                    "it is prismatic: the skeleton's joints only turn (use --tip or --base to leave it off the chain)",
                ))
            }
            _ => {
                return Err(refuse(
                    "it is floating, planar or spherical: only revolute, continuous and fixed joints can be on the chain",
                ))
            }
        }
    }
    Ok(Steps {
        joints,
        tool: pending,
        folded,
    })
}

/// Where the next points of the chain lie from joint `k`, in its link's
/// frame at rest (all joints at 0): the next joint's origin, then the ones
/// after, then the tool.
fn points_after(steps: &Steps<'_>, k: usize) -> Vec<DVec3> {
    let mut at = Transform::IDENTITY;
    let mut out = Vec::new();
    for (_, origin) in &steps.joints[k + 1..] {
        at = at.then(origin);
        out.push(at.translation);
    }
    out.push(at.then(&steps.tool).translation);
    out
}

/// Imports the chain from `base` (default: the root link) to `tip`
/// (default: the leaf below the most movable joints) of the URDF `text`.
pub fn import(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<UrdfArm, ImportError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| ImportError::Xml {
        message: e.to_string(),
    })?;
    let tree = Tree::new(&robot, text)?;
    let known = |link: &str| robot.links.iter().any(|l| l.name == link);
    let base = match base {
        Some(b) if known(b) => b.to_string(),
        Some(b) => {
            return Err(ImportError::NoSuchLink {
                link: b.to_string(),
                option: "--base",
            })
        }
        None => match tree.roots().as_slice() {
            [one] => (*one).to_string(),
            [] => {
                return Err(ImportError::Loop {
                    link: robot
                        .links
                        .first()
                        .map(|l| l.name.clone())
                        .unwrap_or_default(),
                    detail: "every link is some joint's child, so there is no root".into(),
                    line: None,
                })
            }
            many => {
                return Err(ImportError::Ambiguous {
                    what: "base",
                    candidates: many.iter().map(|r| (*r).to_string()).collect(),
                })
            }
        },
    };
    let tip = match tip {
        Some(t) if known(t) => t.to_string(),
        Some(t) => {
            return Err(ImportError::NoSuchLink {
                link: t.to_string(),
                option: "--tip",
            })
        }
        None => default_tip(&tree, &base)?,
    };
    let path = tree.path(&base, &tip, text)?;
    let steps = steps(&path, text)?;
    if steps.joints.is_empty() {
        return Err(ImportError::NothingToTurn { base, tip });
    }
    let joints = map_joints(&steps, text)?;
    let last_c = joints.1.last().copied().unwrap_or(DQuat::IDENTITY);
    Ok(UrdfArm {
        name: robot.name.clone(),
        base_link: base,
        tip_link: tip,
        tool_m: last_c.inverse() * steps.tool.translation,
        tool_rotation: (last_c.inverse() * steps.tool.rotation).normalize(),
        joints: joints.0,
        folded: steps.folded,
    })
}

/// The leaf below `base` with the most movable joints above it.
fn default_tip(tree: &Tree<'_>, base: &str) -> Result<String, ImportError> {
    let leaves = tree.leaves_below(base_ref(tree, base));
    let most = leaves.iter().map(|(_, m)| *m).max().unwrap_or(0);
    let best: Vec<&(&str, usize)> = leaves.iter().filter(|(_, m)| *m == most).collect();
    match best.as_slice() {
        [(one, _)] => Ok((*one).to_string()),
        _ => Err(ImportError::Ambiguous {
            what: "tip",
            candidates: leaves
                .iter()
                .map(|(l, m)| format!("{l} ({m} movable joints)"))
                .collect(),
        }),
    }
}

/// `base` as borrowed from the robot (the tree's keys live as long as it).
fn base_ref<'a>(tree: &Tree<'a>, base: &str) -> &'a str {
    tree.robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .find(|l| *l == base)
        .unwrap_or_default()
}

/// Each movable joint as a skeleton joint, with its change of basis `C`.
fn map_joints(
    steps: &Steps<'_>,
    text: &str,
) -> Result<(Vec<ImportedJoint>, Vec<DQuat>), ImportError> {
    let mut out = Vec::with_capacity(steps.joints.len());
    let mut cs: Vec<DQuat> = Vec::with_capacity(steps.joints.len());
    for (k, (j, origin)) in steps.joints.iter().enumerate() {
        let a = unit_axis(j, text)?;
        let after = points_after(steps, k);
        // The next point that is not on top of this joint gives the bone.
        let next = after
            .iter()
            .copied()
            .find(|p| p.length() >= MIN_BONE_LENGTH_M);
        let along = next.is_some_and(|p| a.dot(p.normalize()).abs() > ALONG_AXIS_COS);
        let (c, kind, axis) = if along {
            // Twist: local +Y is the axis; +Z the link's z (or x) square to it.
            let z = square_to(DVec3::Z, a)
                .or_else(|| square_to(DVec3::X, a))
                .unwrap_or(DVec3::Z);
            (basis(a.cross(z), a, z), JointKind::Twist, Axis::Twist)
        } else {
            // Hinge: local +Z is the axis; +Y toward the next point.
            // With nothing beyond (the tool at the joint), the link's own y
            // (or x) square to the axis: a frame that is already the
            // skeleton's maps onto itself, so an export imports back the same.
            let y = next
                .and_then(|p| square_to(p, a))
                .or_else(|| square_to(DVec3::Y, a))
                .or_else(|| square_to(DVec3::X, a))
                .unwrap_or(DVec3::Y);
            (basis(y.cross(a), y, a), JointKind::Hinge, Axis::SwingZ)
        };
        let parent_c = cs.last().copied().unwrap_or(DQuat::IDENTITY);
        let rest = (parent_c.inverse() * origin.rotation * c).normalize();
        // O: which way the rest of the arm (its tool) stands off a twist's
        // axis at rest; a twist turns it toward the target.
        let tool_at_rest = after.last().copied().unwrap_or(DVec3::ZERO);
        let orientation = match kind {
            JointKind::Twist => square_to(c.inverse() * tool_at_rest, DVec3::Y).unwrap_or(DVec3::X),
            _ => DVec3::X,
        };
        let (min_deg, max_deg, continuous) = limits_deg(j, text)?;
        out.push(ImportedJoint {
            name: j.name.clone(),
            parent_bone: out.last().map(|p: &ImportedJoint| p.bone_name.clone()),
            offset_m: parent_c.inverse() * origin.translation,
            direction: rest * DVec3::Y,
            z_axis: rest * DVec3::Z,
            kind,
            orientation,
            bone_name: j.child.link.clone(),
            bone_length_m: next.map_or(MIN_BONE_LENGTH_M, DVec3::length),
            dof: ImportedDof {
                name: j.name.clone(),
                axis,
                min_deg,
                max_deg,
                home_deg: 0f64.clamp(min_deg, max_deg),
                continuous,
            },
            line: line_of(text, "joint", &j.name),
        });
        cs.push(c);
    }
    Ok((out, cs))
}
