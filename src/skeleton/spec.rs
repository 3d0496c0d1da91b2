//! Building a [`Skeleton`] from a description, checking every rule once.
//!
//! The config loader turns TOML into these specs; the builder is the single
//! place where the skeleton's rules are checked, so that code after it never
//! re-checks a limit's order or a home angle's place. Each error says where in
//! the specs it is (joint, DOF, field) so the loader can point at the file's
//! line.

use super::axis::Axis;
use super::bone::Bone;
use super::joint::{Dof, Joint, JointId, JointKind, Limits};
use super::Skeleton;
use crate::units::deg_to_rad;
use glam::{DMat3, DQuat, DVec3};
use std::collections::{HashMap, HashSet, VecDeque};

/// One DOF as described, degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct DofSpec {
    /// Unique name.
    pub name: String,
    /// Axis in the joint's frame.
    pub axis: Axis,
    /// Lower limit, degrees.
    pub min_deg: f64,
    /// Upper limit, degrees.
    pub max_deg: f64,
    /// Home angle, degrees.
    pub home_deg: f64,
    /// Whether the IK may move it.
    pub movable: bool,
}

/// One joint and its child bone as described.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// Unique joint name.
    pub name: String,
    /// Name of the bone that carries this joint; `None` for the root.
    pub parent_bone: Option<String>,
    /// Position in the parent joint's frame, metres; `None` = the tip of the
    /// parent bone (for the root: the world origin).
    pub offset_m: Option<[f64; 3]>,
    /// The child bone's rest direction in the parent joint's frame (world for
    /// the root); becomes the joint's local +Y.
    pub direction: [f64; 3],
    /// The joint's local +Z at rest, in the same frame; must be perpendicular
    /// to `direction`. `None` = the shortest rotation from +Y to `direction`.
    pub z_axis: Option<[f64; 3]>,
    /// The paper's joint form.
    pub kind: JointKind,
    /// The orientation vector O in the joint's local frame.
    pub orientation: [f64; 3],
    /// Name of the child bone.
    pub bone_name: String,
    /// Length of the child bone, metres.
    pub bone_length_m: f64,
    /// DOFs in product order.
    pub dofs: Vec<DofSpec>,
}

/// Where in the specs a rule was broken.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecLocation {
    /// Index of the joint in the spec list.
    pub joint: usize,
    /// Index of the DOF within that joint, if the error is about one.
    pub dof: Option<usize>,
    /// The field, as its config key (may be dotted: `servo.id`).
    pub field: &'static str,
}

/// A broken rule, with where it was broken.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{rule}")]
pub struct SpecError {
    /// Where.
    pub at: SpecLocation,
    /// The rule, in words, with the offending value.
    pub rule: String,
}

fn err(joint: usize, dof: Option<usize>, field: &'static str, rule: String) -> SpecError {
    SpecError {
        at: SpecLocation { joint, dof, field },
        rule,
    }
}

/// The longest bone and the farthest offset a skeleton may have, metres: far
/// beyond any arm or body, and small enough that every sum of them stays an
/// ordinary number (a 1e308 m bone would make the reach infinite).
pub const MAX_LENGTH_M: f64 = 100.0;
/// The shortest bone, metres (0.1 mm): a shorter one is a typo, and would
/// make the solvers divide by next to nothing.
pub const MIN_BONE_LENGTH_M: f64 = 1e-4;

/// Cosine above which two directions count as parallel.
const PARALLEL_COS: f64 = 0.999;
/// Cosine below which two directions count as perpendicular.
const PERPENDICULAR_COS: f64 = 1e-3;

fn finite_vec(v: [f64; 3]) -> Option<DVec3> {
    v.iter()
        .all(|c| c.is_finite())
        .then(|| DVec3::from_array(v))
}

fn unit_vec(v: [f64; 3], j: usize, field: &'static str) -> Result<DVec3, SpecError> {
    let d = finite_vec(v).ok_or_else(|| {
        err(
            j,
            None,
            field,
            format!("every number must be finite, got {v:?}"),
        )
    })?;
    // Scaled first, so a vector of huge (finite) numbers is still a
    // direction rather than an overflow.
    let largest = d.abs().max_element();
    (d / largest).try_normalize().ok_or_else(|| {
        err(
            j,
            None,
            field,
            format!("must not be the zero vector, got {v:?}"),
        )
    })
}

/// The joint's rest frame from its bone direction and optional +Z axis.
fn rest_rotation(spec: &JointSpec, j: usize) -> Result<DQuat, SpecError> {
    let y = unit_vec(spec.direction, j, "direction")?;
    match spec.z_axis {
        None => Ok(DQuat::from_rotation_arc(DVec3::Y, y)),
        Some(z) => {
            let z = unit_vec(z, j, "z_axis")?;
            if y.dot(z).abs() > PERPENDICULAR_COS {
                return Err(err(
                    j,
                    None,
                    "z_axis",
                    format!(
                        "must be perpendicular to `direction` {:?}, but the angle between them is {:.2}°",
                        spec.direction,
                        y.angle_between(z).to_degrees()
                    ),
                ));
            }
            let z = (z - y * y.dot(z)).normalize();
            let x = y.cross(z);
            Ok(DQuat::from_mat3(&DMat3::from_cols(x, y, z)))
        }
    }
}

fn check_dof(spec: &DofSpec, j: usize, d: usize) -> Result<Limits, SpecError> {
    for (field, v) in [
        ("min_deg", spec.min_deg),
        ("max_deg", spec.max_deg),
        ("home_deg", spec.home_deg),
    ] {
        if !v.is_finite() {
            return Err(err(
                j,
                Some(d),
                field,
                format!("must be a finite number, got {v}"),
            ));
        }
    }
    if spec.min_deg > spec.max_deg {
        return Err(err(
            j,
            Some(d),
            "min_deg",
            format!(
                "min_deg ({}) must not exceed max_deg ({})",
                spec.min_deg, spec.max_deg
            ),
        ));
    }
    if !(spec.min_deg..=spec.max_deg).contains(&spec.home_deg) {
        return Err(err(
            j,
            Some(d),
            "home_deg",
            format!(
                "home_deg ({}) must lie within the limits [{}, {}]",
                spec.home_deg, spec.min_deg, spec.max_deg
            ),
        ));
    }
    let limits = Limits {
        min_rad: deg_to_rad(spec.min_deg),
        max_rad: deg_to_rad(spec.max_deg),
    };
    Ok(limits)
}

/// Joint, bone and DOF names are each used once; returns the bones by name.
fn unique_names(specs: &[JointSpec]) -> Result<HashMap<&str, usize>, SpecError> {
    let mut joint_names = HashMap::new();
    let mut bone_names = HashMap::new();
    let mut dof_names = HashMap::new();
    for (j, s) in specs.iter().enumerate() {
        if let Some(prev) = joint_names.insert(s.name.as_str(), j) {
            return Err(err(
                j,
                None,
                "name",
                format!("joint name `{}` is already used by joint[{prev}]", s.name),
            ));
        }
        if let Some(prev) = bone_names.insert(s.bone_name.as_str(), j) {
            return Err(err(
                j,
                None,
                "bone.name",
                format!(
                    "bone name `{}` is already used by joint[{prev}]'s bone",
                    s.bone_name
                ),
            ));
        }
        for (d, dof) in s.dofs.iter().enumerate() {
            if let Some((pj, pd)) = dof_names.insert(dof.name.as_str(), (j, d)) {
                return Err(err(
                    j,
                    Some(d),
                    "name",
                    format!(
                        "DOF name `{}` is already used by joint[{pj}].dof[{pd}]",
                        dof.name
                    ),
                ));
            }
        }
    }
    Ok(bone_names)
}

/// The tree: exactly one root, and each other joint's parent (the joint
/// whose bone it hangs from), which must exist and not be itself.
fn tree(
    specs: &[JointSpec],
    bone_names: &HashMap<&str, usize>,
) -> Result<(usize, Vec<Option<usize>>), SpecError> {
    let mut root: Option<usize> = None;
    let mut parent_of = vec![None; specs.len()];
    for (j, s) in specs.iter().enumerate() {
        match &s.parent_bone {
            None => {
                if let Some(r) = root {
                    return Err(err(j, None, "parent", format!(
                        "only the root joint may have no parent, and joint[{r}] `{}` is already the root",
                        specs[r].name
                    )));
                }
                root = Some(j);
            }
            Some(b) => match bone_names.get(b.as_str()) {
                Some(&p) if p == j => {
                    return Err(err(
                        j,
                        None,
                        "parent",
                        format!("joint `{}` cannot hang from its own bone", s.name),
                    ))
                }
                Some(&p) => parent_of[j] = Some(p),
                None => {
                    let mut known: Vec<&str> = bone_names.keys().copied().collect();
                    known.sort_unstable();
                    return Err(err(
                        j,
                        None,
                        "parent",
                        format!("no bone is named `{b}` (bones: {})", known.join(", ")),
                    ));
                }
            },
        }
    }
    let root = root.ok_or_else(|| {
        err(
            0,
            None,
            "parent",
            "no root joint: exactly one joint must have no parent".into(),
        )
    })?;
    Ok((root, parent_of))
}

/// Breadth-first from the root: the joints parents first, and each joint's
/// children. A joint not reached sits on a cycle of parents.
fn parents_first(
    specs: &[JointSpec],
    root: usize,
    parent_of: &[Option<usize>],
) -> Result<(Vec<usize>, Vec<Vec<usize>>), SpecError> {
    let mut children = vec![Vec::new(); specs.len()];
    for (j, p) in parent_of.iter().enumerate() {
        if let Some(p) = p {
            children[*p].push(j);
        }
    }
    let mut order = Vec::with_capacity(specs.len());
    let mut queue = VecDeque::from([root]);
    while let Some(j) = queue.pop_front() {
        order.push(j);
        queue.extend(children[j].iter().copied());
    }
    if order.len() != specs.len() {
        let reached: HashSet<usize> = order.iter().copied().collect();
        let j = (0..specs.len()).find(|j| !reached.contains(j)).unwrap_or(0);
        return Err(err(
            j,
            None,
            "parent",
            format!(
                "joint `{}` is not connected to the root: its parents form a cycle",
                specs[j].name
            ),
        ));
    }
    Ok((order, children))
}

/// Where a joint goes: its index in the specs, its id in the skeleton, and
/// its parent's (spec index, id).
struct Place {
    j: usize,
    new: JointId,
    parent: Option<(usize, JointId)>,
}

/// Joint `j`'s DOF axes are what its kind has, and a joint that twists
/// has an O vector (`orientation`) the twist can turn.
fn check_axes(s: &JointSpec, j: usize, orientation: DVec3) -> Result<(), SpecError> {
    let axes: Vec<Axis> = s.dofs.iter().map(|d| d.axis).collect();
    if !s.kind.accepts(&axes) {
        let got: Vec<&str> = axes.iter().map(|a| a.name()).collect();
        return Err(err(
            j,
            None,
            "kind",
            format!(
                "a `{}` joint has {}; got [{}]",
                s.kind.name(),
                s.kind.expected_axes(),
                got.join(", ")
            ),
        ));
    }
    if axes.contains(&Axis::Twist) && orientation.dot(DVec3::Y).abs() > PARALLEL_COS {
        return Err(err(j, None, "orientation", format!(
            "must not lie along the bone (local +Y) on a joint that twists: twisting could not turn it, got {:?}",
            s.orientation
        )));
    }
    Ok(())
}

/// Where the joint at `place` sits in its parent's frame: `offset_m`, or
/// the tip of the parent's bone.
fn offset_of(specs: &[JointSpec], place: &Place) -> Result<DVec3, SpecError> {
    let j = place.j;
    let s = &specs[j];
    Ok(match s.offset_m {
        Some(o) => finite_vec(o)
            .filter(|v| v.abs().max_element() <= MAX_LENGTH_M)
            .ok_or_else(|| {
                err(
                    j,
                    None,
                    "offset_m",
                    format!("every number must be a distance within ±{MAX_LENGTH_M} m, got {o:?}"),
                )
            })?,
        // The tip of the parent's bone.
        None => place
            .parent
            .map_or(DVec3::ZERO, |(p, _)| DVec3::Y * specs[p].bone_length_m),
    })
}

/// One joint, checked, with its DOFs appended to `dofs`, and its bone
/// (children still to fill in).
fn joint_and_bone(
    specs: &[JointSpec],
    place: &Place,
    dofs: &mut Vec<Dof>,
) -> Result<(Joint, Bone), SpecError> {
    let j = place.j;
    let s = &specs[j];
    if !(MIN_BONE_LENGTH_M..=MAX_LENGTH_M).contains(&s.bone_length_m) {
        return Err(err(
            j,
            None,
            "bone.length_m",
            format!(
                "must be a length from {MIN_BONE_LENGTH_M} to {MAX_LENGTH_M} m, got {}",
                s.bone_length_m
            ),
        ));
    }
    let rest = rest_rotation(s, j)?;
    let orientation = unit_vec(s.orientation, j, "orientation")?;
    check_axes(s, j, orientation)?;
    let offset_m = offset_of(specs, place)?;
    let first = dofs.len();
    for (d, ds) in s.dofs.iter().enumerate() {
        let limits = check_dof(ds, j, d)?;
        dofs.push(Dof {
            name: ds.name.clone(),
            joint: place.new,
            axis: ds.axis,
            limits,
            home_rad: deg_to_rad(ds.home_deg),
            movable: ds.movable,
        });
    }
    let joint = Joint {
        name: s.name.clone(),
        parent: place.parent.map(|(_, id)| id),
        offset_m,
        rest,
        kind: s.kind,
        dofs: first..dofs.len(),
        orientation,
    };
    let bone = Bone {
        name: s.bone_name.clone(),
        length_m: s.bone_length_m,
        joint: place.new,
        children: Vec::new(),
    };
    Ok((joint, bone))
}

impl Skeleton {
    /// Builds and checks a skeleton. Joints may be listed in any order; the
    /// skeleton stores them parents first.
    pub fn from_specs(specs: &[JointSpec]) -> Result<Skeleton, SpecError> {
        if specs.is_empty() {
            return Err(err(
                0,
                None,
                "joint",
                "the skeleton needs at least one joint".into(),
            ));
        }
        let bone_names = unique_names(specs)?;
        let (root, parent_of) = tree(specs, &bone_names)?;
        let (order, children) = parents_first(specs, root, &parent_of)?;
        let new_index: HashMap<usize, usize> = order
            .iter()
            .enumerate()
            .map(|(new, &old)| (old, new))
            .collect();
        let mut joints = Vec::with_capacity(specs.len());
        let mut bones = Vec::with_capacity(specs.len());
        let mut dofs = Vec::new();
        for (new, &j) in order.iter().enumerate() {
            let place = Place {
                j,
                new: JointId(new),
                parent: parent_of[j].map(|p| (p, JointId(new_index[&p]))),
            };
            let (joint, bone) = joint_and_bone(specs, &place, &mut dofs)?;
            joints.push(joint);
            bones.push(Bone {
                children: children[j].iter().map(|c| JointId(new_index[c])).collect(),
                ..bone
            });
        }
        Ok(Skeleton::new_unchecked(joints, bones, dofs, order))
    }
}
