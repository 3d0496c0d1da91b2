//! Keep-out zones: a floor no point of the arm may go below, and boxes no
//! point of it may enter. "The arm" is every joint, every bone as the
//! segment from a joint to each joint it carries, and the tool point with
//! the segment from its joint to it.

use crate::skeleton::{Frames, JointId, Skeleton, Tool};
use glam::DVec3;

/// A box no point of the arm may be inside, metres, base frame.
#[derive(Debug, Clone, PartialEq)]
pub struct KeepOutBox {
    /// Its name in messages (`box[i]` when the config gives none).
    pub name: String,
    /// Its lowest corner.
    pub min_m: DVec3,
    /// Its highest corner.
    pub max_m: DVec3,
}

impl KeepOutBox {
    /// Whether `p` lies inside (the faces included).
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min_m).all() && p.cmple(self.max_m).all()
    }

    /// Whether the segment `a`–`b` passes through the box (slab method).
    pub fn crossed_by(&self, a: DVec3, b: DVec3) -> bool {
        let d = b - a;
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for i in 0..3 {
            let (lo, hi, from, step) = (self.min_m[i], self.max_m[i], a[i], d[i]);
            if step.abs() < 1e-15 {
                if from < lo || from > hi {
                    return false;
                }
                continue;
            }
            let (mut near, mut far) = ((lo - from) / step, (hi - from) / step);
            if near > far {
                std::mem::swap(&mut near, &mut far);
            }
            t0 = t0.max(near);
            t1 = t1.min(far);
            if t0 > t1 {
                return false;
            }
        }
        true
    }
}

/// The keep-out zones of a config's `[workspace]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Workspace {
    /// No point of the arm below this height, metres.
    pub floor_z_m: Option<f64>,
    /// No point of the arm inside these.
    pub boxes: Vec<KeepOutBox>,
}

/// Where the arm meets a zone.
#[derive(Debug, Clone, PartialEq)]
pub struct Intrusion {
    /// The zone: `the floor` or the box's name.
    pub zone: String,
    /// What of the arm: a joint, a bone (`joint → joint`), or the tool.
    pub part: String,
}

impl std::fmt::Display for Intrusion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} enters {}", self.part, self.zone)
    }
}

impl Workspace {
    /// Whether there is any zone.
    pub fn is_empty(&self) -> bool {
        self.floor_z_m.is_none() && self.boxes.is_empty()
    }

    /// The zone `p` lies in, if any.
    pub fn zone_of(&self, p: DVec3) -> Option<String> {
        if self.floor_z_m.is_some_and(|z| p.z < z) {
            return Some("the floor".into());
        }
        self.boxes
            .iter()
            .find(|b| b.contains(p))
            .map(|b| format!("box `{}`", b.name))
    }

    /// The first zone a segment enters (the floor: an end below it).
    fn segment(&self, a: DVec3, b: DVec3) -> Option<String> {
        if self.floor_z_m.is_some_and(|z| a.z < z || b.z < z) {
            return Some("the floor".into());
        }
        self.boxes
            .iter()
            .find(|bx| bx.crossed_by(a, b))
            .map(|bx| format!("box `{}`", bx.name))
    }

    /// Where the arm posed as `frames` enters a zone, if it does: its
    /// joints, its bones from each joint to the joints it carries, and the
    /// segment from the effector joint to the tool point.
    pub fn intrusion(
        &self,
        skeleton: &Skeleton,
        frames: &Frames,
        effector: JointId,
        tool: &Tool,
    ) -> Option<Intrusion> {
        if self.is_empty() {
            return None;
        }
        for (i, joint) in skeleton.joints().iter().enumerate() {
            let here = frames.joint(JointId(i)).position_m;
            if let Some(zone) = self.zone_of(here) {
                return Some(Intrusion {
                    zone,
                    part: format!("joint `{}`", joint.name),
                });
            }
            if let Some(p) = joint.parent {
                let there = frames.joint(p).position_m;
                if let Some(zone) = self.segment(there, here) {
                    return Some(Intrusion {
                        zone,
                        part: format!("the bone `{}` → `{}`", skeleton.joint(p).name, joint.name),
                    });
                }
            }
        }
        let j = frames.joint(effector);
        let e = j.point(tool.point_m);
        self.segment(j.position_m, e).map(|zone| Intrusion {
            zone,
            part: "the tool".into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> KeepOutBox {
        KeepOutBox {
            name: "b".into(),
            min_m: DVec3::ZERO,
            max_m: DVec3::ONE,
        }
    }

    #[test]
    fn points_and_segments_against_a_box() {
        let b = unit_box();
        assert!(b.contains(DVec3::splat(0.5)) && !b.contains(DVec3::new(1.5, 0.5, 0.5)));
        // Through it, though both ends are outside.
        assert!(b.crossed_by(DVec3::new(-1.0, 0.5, 0.5), DVec3::new(2.0, 0.5, 0.5)));
        // Beside it, and short of it.
        assert!(!b.crossed_by(DVec3::new(-1.0, 1.5, 0.5), DVec3::new(2.0, 1.5, 0.5)));
        assert!(!b.crossed_by(DVec3::new(-1.0, 0.5, 0.5), DVec3::new(-0.1, 0.5, 0.5)));
        // Parallel to an axis, inside the slab of the others.
        assert!(b.crossed_by(DVec3::new(0.5, 0.5, -1.0), DVec3::new(0.5, 0.5, 0.2)));
    }

    #[test]
    fn the_floor_takes_anything_below_it() {
        let w = Workspace {
            floor_z_m: Some(0.0),
            boxes: vec![unit_box()],
        };
        assert_eq!(
            w.zone_of(DVec3::new(0.0, 0.0, -0.01)).as_deref(),
            Some("the floor")
        );
        assert_eq!(w.zone_of(DVec3::splat(0.5)).as_deref(), Some("box `b`"));
        assert_eq!(w.zone_of(DVec3::new(3.0, 0.0, 0.1)), None);
    }
}
