//! The exceptions `armctl` raises, and the library's errors turned into
//! them: each carries the message the command line prints, and the servo
//! (or the file and line) where there is one.

use armctl::config::ConfigError as LibConfigError;
use armctl::connection::{advise, OpenError};
use armctl::ik::{ChainError, IkError};
use armctl::motion::linear::PathRefusal;
use armctl::motion::{MoveError, Refusal};
use armctl::record::file::FileError;
use armctl::servo::{ArmError, FaultClearing, Hint};
use pyo3::exceptions::{PyException, PyFileExistsError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;

pyo3::create_exception!(
    armctl,
    ArmctlError,
    PyException,
    "The base of every error armctl raises (bad arguments raise ValueError or TypeError)."
);
pyo3::create_exception!(
    armctl,
    ConfigError,
    ArmctlError,
    "A config that cannot be used: `file`, `line`, `column`, `key` and `message` (the rule broken)."
);
pyo3::create_exception!(
    armctl,
    BusError,
    ArmctlError,
    "The bus failed (a port that stopped working, a reply that never came): `servo_id` where one is to blame."
);
pyo3::create_exception!(
    armctl,
    ServoFault,
    BusError,
    "A servo is to blame (a hardware error, missing, the wrong model): `servo_id`, `dof`, `hint`. The arm was stopped."
);
pyo3::create_exception!(
    armctl,
    PortError,
    ArmctlError,
    "A port that could not be opened: `path`, `reason`, `hint`."
);
pyo3::create_exception!(
    armctl,
    KeepOut,
    ArmctlError,
    "A goal refused by the config's keep-out zones: `zone`. Nothing was sent."
);
pyo3::create_exception!(
    armctl,
    NotReached,
    ArmctlError,
    "With strict=True: the target is out of reach (`solution` says how near). Nothing was sent."
);

/// An exception of class `E` with `message`, and these attributes set.
fn raise<E: pyo3::type_object::PyTypeInfo>(
    py: Python<'_>,
    message: String,
    attributes: &[(&str, Py<PyAny>)],
) -> PyErr {
    let err = PyErr::from_type(py.get_type::<E>(), message);
    let value = err.value(py);
    for (name, v) in attributes {
        // Setting an attribute on a fresh exception instance cannot fail
        // but for memory; the exception is raised either way.
        let _ = value.setattr(*name, v.bind(py));
    }
    err
}

fn none(py: Python<'_>) -> Py<PyAny> {
    py.None()
}

fn object<'py, T>(py: Python<'py>, value: T) -> Py<PyAny>
where
    T: IntoPyObject<'py>,
{
    value
        .into_bound_py_any(py)
        .map(Bound::unbind)
        .unwrap_or_else(|_| py.None())
}

/// A config that could not be loaded.
pub(crate) fn config_error(py: Python<'_>, e: &LibConfigError) -> PyErr {
    let message = e.to_string();
    match (e, e.invalid()) {
        (_, Some(i)) => raise::<ConfigError>(
            py,
            message,
            &[
                ("file", object(py, i.file.display().to_string())),
                ("line", object(py, i.line)),
                ("column", object(py, i.column)),
                ("key", object(py, i.key.clone())),
                ("message", object(py, i.rule.clone())),
            ],
        ),
        (LibConfigError::Read { file, source }, None) => raise::<ConfigError>(
            py,
            message,
            &[
                ("file", object(py, file.display().to_string())),
                ("line", none(py)),
                ("column", none(py)),
                ("key", none(py)),
                ("message", object(py, format!("cannot read: {source}"))),
            ],
        ),
        (_, None) => unlocated(py, message),
    }
}

/// A config error that no line of the file is to blame for.
fn unlocated(py: Python<'_>, message: String) -> PyErr {
    raise::<ConfigError>(
        py,
        message.clone(),
        &[
            ("file", none(py)),
            ("line", none(py)),
            ("column", none(py)),
            ("key", none(py)),
            ("message", object(py, message)),
        ],
    )
}

/// A config whose chain cannot be formed (a config error with no line).
pub(crate) fn chain_error(py: Python<'_>, e: &ChainError) -> PyErr {
    unlocated(py, e.to_string())
}

/// What would fix an arm's error, in this module's words.
fn hint_text(hint: &Hint) -> Option<String> {
    match hint {
        Hint::ClearFault(FaultClearing::Reboot) => Some(
            "arm.clear_fault() (a reboot on these servos) clears a hardware error (look at why first: arm.status() shows each servo's error bits)"
                .to_string(),
        ),
        Hint::ClearFault(FaultClearing::TorqueReenable) => Some(
            "once the cause is gone, arm.clear_fault() clears it (torque switched on again: these servos have no reboot; look at why first: arm.status() shows each servo's error bits); a cause that stays needs the power switched off and on"
                .to_string(),
        ),
        Hint::TorqueOff => {
            Some("arm.torque(False) (hold the arm: it goes limp), then try again".to_string())
        }
        Hint::SetUp { dof } => Some(format!(
            "set it up with `armctl setup --dof {dof}` (torque off)"
        )),
        _ => None,
    }
}

/// The arm's error: a servo's fault, or the bus's.
pub(crate) fn arm_error(py: Python<'_>, e: &ArmError) -> PyErr {
    arm_error_as(py, e, e.to_string())
}

/// [`arm_error`] said as `message` (the arm named: a leader's servo).
pub(crate) fn arm_error_as(py: Python<'_>, e: &ArmError, message: String) -> PyErr {
    let servo_id = e.servo_id();
    let dof = match e.root() {
        ArmError::Hardware(faults) => faults.first().map(|f| f.dof.clone()),
        _ => None,
    };
    let hint = e.hint().as_ref().and_then(hint_text);
    let attributes = [
        ("servo_id", object(py, servo_id)),
        ("dof", object(py, dof)),
        ("hint", object(py, hint)),
    ];
    match e.root() {
        ArmError::BadGoal { .. } => PyValueError::new_err(message),
        ArmError::NoGripper | ArmError::InstructionNotInFamily { .. } => {
            PyValueError::new_err(message)
        }
        _ if e.is_servo_fault() => raise::<ServoFault>(py, message, &attributes),
        _ => raise::<BusError>(py, message, &attributes),
    }
}

/// A goal refused before anything was sent.
pub(crate) fn refusal(py: Python<'_>, r: &Refusal) -> PyErr {
    let zone = match r {
        Refusal::InZone { zone, .. } => Some(zone.clone()),
        Refusal::JointsEnterZone(i) | Refusal::AnswerEntersZone(i) => Some(i.zone.clone()),
        _ => None,
    };
    match zone {
        Some(zone) => raise::<KeepOut>(py, r.to_string(), &[("zone", object(py, zone))]),
        // Too far to be meant, or not finite: a bad argument.
        None => PyValueError::new_err(r.to_string()),
    }
}

/// A straight path refused before anything moved.
pub(crate) fn path_refusal(py: Python<'_>, target: glam::DVec3, r: &PathRefusal) -> PyErr {
    let message = format!(
        "the straight line to ({:.4}, {:.4}, {:.4}) cannot be followed: {r}",
        target.x, target.y, target.z
    );
    if r.why.contains("keep-out zone") {
        raise::<KeepOut>(py, message, &[("zone", none(py))])
    } else {
        raise::<NotReached>(py, message, &[("solution", none(py))])
    }
}

/// A move that was not made.
pub(crate) fn move_error(py: Python<'_>, e: &MoveError) -> PyErr {
    match e {
        MoveError::Refused(r) => refusal(py, r),
        MoveError::Ik(e) => ik_error(e),
        MoveError::Chain(e) => chain_error(py, e),
        MoveError::Arm(e) => arm_error(py, e),
        other => BusError::new_err(other.to_string()),
    }
}

/// A goal the solver cannot work on: a bad argument.
pub(crate) fn ik_error(e: &IkError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A bus that could not be opened, with what to do.
/// A recording file's error as Python's own: a name that is there
/// `FileExistsError`, one the system refused `OSError`, a wrong extension
/// or a file that holds no recording `ValueError`.
pub(crate) fn file_error(e: &FileError) -> PyErr {
    let text = e.to_string();
    match e {
        FileError::Exists { .. } => {
            PyFileExistsError::new_err(format!("{text} (nothing was recorded)"))
        }
        FileError::Io { .. } => PyOSError::new_err(text),
        _ => PyValueError::new_err(text),
    }
}

pub(crate) fn open_error(py: Python<'_>, e: &OpenError) -> PyErr {
    match advise(e, &serial_ports()) {
        Some(a) => raise::<PortError>(
            py,
            a.to_string(),
            &[
                ("path", object(py, a.path.clone())),
                ("reason", object(py, a.reason.clone())),
                ("hint", object(py, a.hint.clone())),
            ],
        ),
        None => raise::<PortError>(
            py,
            e.to_string(),
            &[
                ("path", none(py)),
                ("reason", object(py, e.to_string())),
                ("hint", none(py)),
            ],
        ),
    }
}

/// The serial ports there are now, for a hint.
fn serial_ports() -> Vec<String> {
    // serialport panics where /sys/class/tty is missing (containers).
    if !std::path::Path::new("/sys/class/tty").is_dir() {
        return Vec::new();
    }
    serialport::available_ports()
        .unwrap_or_default()
        .into_iter()
        .map(|p| p.port_name)
        .collect()
}

/// The classes, added to the module.
pub(crate) fn add_to(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ArmctlError", py.get_type::<ArmctlError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("BusError", py.get_type::<BusError>())?;
    m.add("ServoFault", py.get_type::<ServoFault>())?;
    m.add("PortError", py.get_type::<PortError>())?;
    m.add("KeepOut", py.get_type::<KeepOut>())?;
    m.add("NotReached", py.get_type::<NotReached>())?;
    // Each attribute has its class's default (None), so that it can be
    // read on any instance, and the stubs' declarations exist at runtime.
    let defaults: [(Bound<'_, pyo3::types::PyType>, &[&str]); 5] = [
        (
            py.get_type::<ConfigError>(),
            &["file", "line", "column", "key", "message"],
        ),
        (py.get_type::<BusError>(), &["servo_id", "dof", "hint"]),
        (py.get_type::<PortError>(), &["path", "reason", "hint"]),
        (py.get_type::<KeepOut>(), &["zone"]),
        (py.get_type::<NotReached>(), &["solution"]),
    ];
    for (class, names) in defaults {
        for name in names {
            class.setattr(*name, py.None())?;
        }
    }
    Ok(())
}
