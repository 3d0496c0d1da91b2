//! Python arguments read and checked: targets, quaternions, axes and
//! angles by name (degrees at this edge, radians inside), each refused with
//! a `ValueError` or `TypeError` that says what was wanted, before anything
//! is solved or sent.

use armctl::config::ArmConfig;
use armctl::ik::{unit_quaternion, Goal, Orientation, OrientationError, PoseGoal};
use armctl::skeleton::{DofId, JointAngles};
use glam::{DQuat, DVec3};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// `N` numbers from any sequence (a tuple, a list, a numpy array).
fn numbers<const N: usize>(value: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; N]> {
    if value.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{what} must be {N} numbers, got a string"
        )));
    }
    let items: Vec<f64> = value.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what} must be a sequence of {N} numbers, got {}",
            type_name(value)
        ))
    })?;
    let array: [f64; N] = items.as_slice().try_into().map_err(|_| {
        PyValueError::new_err(format!("{what} must be {N} numbers, got {}", items.len()))
    })?;
    if let Some(bad) = array.iter().find(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: {bad} is not a finite number"
        )));
    }
    Ok(array)
}

pub(crate) fn type_name(value: &Bound<'_, PyAny>) -> String {
    value
        .get_type()
        .name()
        .map_or_else(|_| "an object".to_string(), |n| n.to_string())
}

/// A point, metres: `(x, y, z)`.
pub(crate) fn point(value: &Bound<'_, PyAny>, what: &str) -> PyResult<DVec3> {
    numbers::<3>(value, what).map(DVec3::from_array)
}

/// A unit quaternion from `(x, y, z, w)` (normalised; a zero one refused).
pub(crate) fn quaternion(q: [f64; 4], what: &str) -> PyResult<DQuat> {
    unit_quaternion(q).map_err(|e| PyValueError::new_err(format!("{what} {e}")))
}

/// `made`, or its refusal named as `what`.
fn checked(what: &str, made: Result<Orientation, OrientationError>) -> PyResult<Orientation> {
    made.map_err(|e| PyValueError::new_err(format!("{what} {e}")))
}

/// The goal: a point to reach, with an orientation (`quat`) or a pointing
/// axis (`axis`), never both.
pub(crate) fn goal(
    target: &Bound<'_, PyAny>,
    quat: Option<&Bound<'_, PyAny>>,
    axis: Option<&Bound<'_, PyAny>>,
) -> PyResult<Goal> {
    let position = point(target, "target")?;
    let orientation = match (quat, axis) {
        (Some(_), Some(_)) => {
            return Err(PyValueError::new_err(
                "give quat (a full orientation) or axis (a pointing direction), not both",
            ))
        }
        (Some(q), None) => Some(checked(
            "quat",
            Orientation::quaternion(numbers::<4>(q, "quat")?),
        )?),
        (None, Some(a)) => Some(checked(
            "axis",
            Orientation::axis(numbers::<3>(a, "axis")?),
        )?),
        (None, None) => None,
    };
    Ok(match orientation {
        Some(orientation) => Goal::Pose(PoseGoal {
            position,
            orientation,
        }),
        None => Goal::Reach(position),
    })
}

/// As [`goal`], the orientation given as `rpy` (roll, pitch, yaw in
/// degrees, URDF/ROS fixed axes, as `--rpy` takes it) as well: at most one
/// of `quat`, `rpy` and `axis`.
pub(crate) fn goal_with_rpy(
    target: &Bound<'_, PyAny>,
    quat: Option<&Bound<'_, PyAny>>,
    rpy: Option<&Bound<'_, PyAny>>,
    axis: Option<&Bound<'_, PyAny>>,
) -> PyResult<Goal> {
    let Some(rpy) = rpy else {
        return goal(target, quat, axis);
    };
    if quat.is_some() || axis.is_some() {
        return Err(PyValueError::new_err(
            "give one of quat, rpy and axis, not several",
        ));
    }
    let orientation = checked("rpy", Orientation::rpy_deg(numbers::<3>(rpy, "rpy")?))?;
    Ok(Goal::Pose(PoseGoal {
        position: point(target, "target")?,
        orientation,
    }))
}

/// A tolerance, mm, above 0 and at most 100.
pub(crate) fn tolerance_m(tolerance_mm: f64) -> PyResult<f64> {
    if tolerance_mm.is_finite() && tolerance_mm > 0.0 && tolerance_mm <= 100.0 {
        Ok(tolerance_mm * 1e-3)
    } else {
        Err(PyValueError::new_err(format!(
            "tolerance_mm must be above 0 and at most 100, got {tolerance_mm}"
        )))
    }
}

/// An orientation tolerance given in degrees, above 0 and at most 180, as
/// radians; `None` for the default.
pub(crate) fn orientation_tolerance_rad(deg: Option<f64>) -> PyResult<Option<f64>> {
    match deg {
        None => Ok(None),
        Some(d) if d.is_finite() && d > 0.0 && d <= 180.0 => Ok(Some(d.to_radians())),
        Some(d) => Err(PyValueError::new_err(format!(
            "tolerance_deg must be above 0 and at most 180, got {d}"
        ))),
    }
}

/// The angles of `angles` (`{name: degrees}`), radians by DOF: every name
/// a DOF's, every angle finite and within its limits (nothing is clamped).
pub(crate) fn named_angles(
    config: &ArmConfig,
    angles: &Bound<'_, PyAny>,
) -> PyResult<Vec<(DofId, f64)>> {
    let dict = angles.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "angles must be a dict of DOF names to degrees, got {}",
            type_name(angles)
        ))
    })?;
    // A pose to check each angle on (set_named checks name, finiteness
    // and limits, and says which DOF).
    let mut scratch = config.skeleton.home_angles();
    let mut named = Vec::with_capacity(dict.len());
    for (k, v) in dict.iter() {
        let name: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!("a DOF's name must be a str, got {}", type_name(&k)))
        })?;
        let deg: f64 = v.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{name}: the angle must be a number of degrees, got {}",
                type_name(&v)
            ))
        })?;
        let id = scratch
            .set_named(&config.skeleton, &name, deg.to_radians())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        named.push((id, deg.to_radians()));
    }
    Ok(named)
}

/// `base` with the angles of `angles` (`{name: degrees}`) set; see
/// [`named_angles`].
pub(crate) fn angles_onto(
    config: &ArmConfig,
    base: &JointAngles,
    angles: &Bound<'_, PyAny>,
) -> PyResult<JointAngles> {
    let mut pose = base.clone();
    for (id, a) in named_angles(config, angles)? {
        pose.set(id, a);
    }
    Ok(pose)
}

/// `{name: degrees}` of a pose, in DOF order.
pub(crate) fn angles_dict<'py>(
    py: Python<'py>,
    config: &ArmConfig,
    pose: &JointAngles,
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (dof, a) in config.skeleton.dofs().iter().zip(pose.angles_rad()) {
        dict.set_item(&dof.name, a.to_degrees())?;
    }
    Ok(dict)
}
