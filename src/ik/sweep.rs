//! The CCD step at one joint, shared by both solvers.
//!
//! Each DOF is one revolute axis through the joint's pivot, so the step of
//! the paper ("rotate V1 toward V2 about VR, within the joint's range") is
//! taken one axis at a time: the angle about axis `a` that best turns V1
//! toward V2 is the signed angle between their projections on the plane
//! normal to `a`. That is Welman's per-DOF form of CCD, and it keeps every
//! DOF inside its own limits.

use super::chain::Chain;
use super::goal::Goal;
use super::state::ChainState;
use crate::skeleton::Limits;
use glam::DVec3;
use std::f64::consts::TAU;

/// Below this squared length (m²) a projected vector has no direction: the
/// target or the effector lies on the axis, and turning would only spin.
const DEGENERATE_SQ: f64 = 1e-20;

/// The twist step turns O toward the target's direction around the bone.
/// When the target lies nearly along the bone that direction is ill-defined
/// and swings wildly with tiny target motions, so the twist is scaled down
/// smoothly as the sine of the angle between target and bone falls from
/// `TWIST_FULL_SIN` to `TWIST_NONE_SIN` (no spinning on a target along the axis).
const TWIST_FULL_SIN: f64 = 0.25;
const TWIST_NONE_SIN: f64 = 0.05;

/// How much of the twist to apply for a target at `to_target` from the
/// joint, with twist axis `a`: 1 well off the axis, 0 along it.
fn twist_weight(a: DVec3, to_target: DVec3) -> f64 {
    let len = to_target.length();
    if len == 0.0 {
        return 0.0;
    }
    let sin = a.cross(to_target).length() / len;
    ((sin - TWIST_NONE_SIN) / (TWIST_FULL_SIN - TWIST_NONE_SIN)).clamp(0.0, 1.0)
}

/// How a sweep treats twist DOFs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Twist {
    /// Swing only (the plain CCD).
    Off,
    /// Turn O toward the target the shorter way round, within the range.
    Shorter,
    /// As `Shorter`, but when the range blocks the shorter way, go the other
    /// way round if that faces O clearly better at the target. Used on a
    /// solve's first pass only: it settles which way the twist goes (palm up,
    /// target below the hand: turn the palm over through the open side of
    /// the range), and later passes then refine without flipping across the
    /// range whenever the target drifts behind the range's middle.
    EitherWay,
}

/// How much better (in cosine) the other way round must face the target.
const OTHER_WAY_GAIN: f64 = 0.5;

/// The twist "as far as it can" within the range, from `angle_rad`, for a
/// wanted turn of `wanted_rad` (in (−π, π]).
fn twist_within_limits(limits: Limits, angle_rad: f64, wanted_rad: f64, mode: Twist) -> f64 {
    let short = limits.clamp(angle_rad + wanted_rad) - angle_rad;
    if mode != Twist::EitherWay {
        return short;
    }
    let other_turn = if wanted_rad > 0.0 {
        wanted_rad - TAU
    } else {
        wanted_rad + TAU
    };
    let other = limits.clamp(angle_rad + other_turn) - angle_rad;
    let facing = |turn: f64| (wanted_rad - turn).cos();
    if facing(other) > facing(short) + OTHER_WAY_GAIN {
        other
    } else {
        short
    }
}

/// What a sweep of one joint did.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct JointStep {
    /// Some DOF wanted to go past a limit and was clamped (the paper's
    /// at-limit flag).
    pub(crate) at_limit: bool,
}

/// The signed angle about unit axis `a` that turns `v1` onto `v2`, both
/// projected on the plane normal to `a`; `None` when either projection is
/// too short to have a direction.
pub(crate) fn angle_about(a: DVec3, v1: DVec3, v2: DVec3) -> Option<f64> {
    let p1 = v1 - a * a.dot(v1);
    let p2 = v2 - a * a.dot(v2);
    if p1.length_squared() < DEGENERATE_SQ || p2.length_squared() < DEGENERATE_SQ {
        return None;
    }
    Some(a.dot(p1.cross(p2)).atan2(p1.dot(p2)))
}

/// `v` rotated about unit axis `a` by the angle whose cosine and sine are
/// `c` and `s` (Rodrigues).
pub(crate) fn rotate(v: DVec3, a: DVec3, c: f64, s: f64) -> DVec3 {
    v * c + a.cross(v) * s + a * (a.dot(v) * (1.0 - c))
}

/// Turns chain DOF `k` by as much of `wanted_rad` as its limits allow, and
/// carries everything distal to it along: E, the pointing axis, `o` (the
/// joint's orientation vector, world) and the axes of the joint's later
/// factors. Returns whether the limits cut the turn short.
fn turn(chain: &Chain, st: &mut ChainState, k: usize, wanted_rad: f64, o: &mut DVec3) -> bool {
    let dof = &chain.dofs[k];
    let old = st.angles[k];
    let new = dof.limits.clamp(old + wanted_rad);
    let clamped = new != old + wanted_rad;
    let applied = new - old;
    if applied == 0.0 {
        return clamped;
    }
    st.angles[k] = new;
    let a = st.axis[k];
    let p = st.pos[dof.joint];
    let (s, c) = applied.sin_cos();
    st.effector = p + rotate(st.effector - p, a, c, s);
    st.pointer = rotate(st.pointer, a, c, s);
    *o = rotate(*o, a, c, s);
    for m in k + 1..chain.joints[dof.joint].dofs.end {
        st.axis[m] = rotate(st.axis[m], a, c, s);
    }
    clamped
}

/// One CCD visit of chain joint `i` toward `goal`.
///
/// Unless `twist` is off, the joint's twist DOF first turns its orientation
/// O toward the target (the improved algorithm); then each swing DOF, the
/// joint's last factor first, turns the driven point toward the target.
pub(crate) fn sweep_joint(
    chain: &Chain,
    st: &mut ChainState,
    i: usize,
    goal: &Goal,
    twist: Twist,
) -> JointStep {
    let joint = &chain.joints[i];
    let d = goal.target();
    let p = st.pos[i];
    let mut o = st.rot[i] * joint.orientation * st.facing;
    let mut step = JointStep::default();
    if twist != Twist::Off {
        for k in joint.dofs.clone() {
            let dof = &chain.dofs[k];
            if !(dof.movable && dof.axis.is_twist()) {
                continue;
            }
            let weight = twist_weight(st.axis[k], d - p);
            if weight == 0.0 {
                continue;
            }
            if let Some(angle) = angle_about(st.axis[k], o, d - p) {
                let best = twist_within_limits(dof.limits, st.angles[k], angle, twist);
                step.at_limit |= turn(chain, st, k, weight * best, &mut o);
            }
        }
    }
    for k in joint.dofs.clone().rev() {
        let dof = &chain.dofs[k];
        if !dof.movable || dof.axis.is_twist() {
            continue;
        }
        let driven = goal.driven_point(st.effector, st.pointer);
        if let Some(angle) = angle_about(st.axis[k], driven - p, d - p) {
            step.at_limit |= turn(chain, st, k, angle, &mut o);
        }
    }
    step
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_about_is_signed_and_projected() {
        let a = DVec3::Z;
        let got = angle_about(a, DVec3::new(1.0, 0.0, 5.0), DVec3::new(0.0, 2.0, -1.0));
        assert!((got.unwrap_or(f64::NAN) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let back = angle_about(a, DVec3::Y, DVec3::X);
        assert!((back.unwrap_or(f64::NAN) + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn angle_about_refuses_vectors_along_the_axis() {
        assert_eq!(angle_about(DVec3::Z, DVec3::Z * 3.0, DVec3::X), None);
        assert_eq!(angle_about(DVec3::Z, DVec3::X, DVec3::ZERO), None);
    }

    #[test]
    fn a_blocked_twist_goes_the_other_way_round() {
        let limits = Limits {
            min_rad: -1.5,
            max_rad: 1.5,
        };
        // At the upper end, asked to turn +3: only the way down gets closer.
        assert_eq!(twist_within_limits(limits, 1.5, 3.0, Twist::Shorter), 0.0);
        assert_eq!(
            twist_within_limits(limits, 1.5, 3.0, Twist::EitherWay),
            -3.0
        );
        // A turn within the range is taken as it is.
        assert_eq!(twist_within_limits(limits, 0.0, 0.5, Twist::EitherWay), 0.5);
        // Blocked, but the other way is no clear gain: stay on this side.
        assert_eq!(twist_within_limits(limits, 0.0, 2.0, Twist::EitherWay), 1.5);
    }

    #[test]
    fn twist_fades_out_toward_the_axis() {
        assert_eq!(twist_weight(DVec3::Y, DVec3::X), 1.0);
        assert_eq!(twist_weight(DVec3::Y, DVec3::Y), 0.0);
        assert_eq!(twist_weight(DVec3::Y, DVec3::ZERO), 0.0);
        let w = twist_weight(DVec3::Y, DVec3::new(0.15, 1.0, 0.0));
        assert!(w > 0.0 && w < 1.0, "{w}");
    }

    #[test]
    fn rotate_matches_quaternion() {
        let a = DVec3::new(1.0, 2.0, 3.0).normalize();
        let v = DVec3::new(-0.3, 0.8, 0.1);
        let (s, c) = 0.7f64.sin_cos();
        let q = glam::DQuat::from_axis_angle(a, 0.7);
        assert!((rotate(v, a, c, s) - q * v).length() < 1e-12);
    }
}
