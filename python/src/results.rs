//! What `armctl.Arm` tells Python: a servo's status, a move's result.

use crate::moves::Done;
use crate::solutions::Solution;
use armctl::config::ArmConfig;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A servo's state.
#[pyclass(frozen, get_all, module = "armctl")]
pub(crate) struct ServoStatus {
    /// What it drives: a DOF's name, or the gripper's.
    pub(crate) dof: String,
    /// Its bus id.
    pub(crate) id: u8,
    /// Its model.
    pub(crate) model: String,
    /// Present position, degrees of its DOF.
    pub(crate) position_deg: f64,
    /// Temperature, °C.
    pub(crate) temperature_c: f64,
    /// Input voltage, V.
    pub(crate) voltage_v: f64,
    /// Present current, mA; None for a model that measures load instead.
    pub(crate) current_ma: Option<f64>,
    /// Hardware Error Status (0: none).
    pub(crate) hardware_error: u8,
    /// Torque Enable.
    pub(crate) torque: bool,
    /// Whether it is moving.
    pub(crate) moving: bool,
    /// Whether it is the gripper.
    pub(crate) gripper: bool,
}

#[pymethods]
impl ServoStatus {
    fn __repr__(&self) -> String {
        format!(
            "ServoStatus(dof={:?}, id={}, model={:?}, position_deg={:.2}, temperature_c={}, voltage_v={:.1}, current_ma={}, hardware_error={}, torque={})",
            self.dof,
            self.id,
            self.model,
            self.position_deg,
            self.temperature_c,
            self.voltage_v,
            self.current_ma.map_or("None".to_string(), |c| format!("{c:.1}")),
            self.hardware_error,
            if self.torque { "True" } else { "False" }
        )
    }
}

/// What a move did.
#[pyclass(frozen, get_all, module = "armctl")]
pub(crate) struct Move {
    /// The answer sent, for a solved goal (None for a pose, home, or a
    /// straight path, which sends many).
    pub(crate) solution: Option<Py<Solution>>,
    /// The goals the servos were sent (the last, for a straight path),
    /// degrees by DOF, after clamping.
    pub(crate) goals_deg: Py<PyDict>,
    /// The DOFs whose goal the limits changed.
    pub(crate) clamped: Vec<String>,
    /// With wait: whether the servos arrived (False when Ctrl-C or
    /// `stop()` stopped them); None without.
    pub(crate) arrived: Option<bool>,
    /// With wait: "arrived", or "interrupted" (Ctrl-C, or `stop()` from
    /// another thread, brought the arm to a controlled stop); None without.
    pub(crate) outcome: Option<&'static str>,
    /// With wait: where the tool point came, metres, measured.
    pub(crate) measured_position: Option<(f64, f64, f64)>,
    /// With wait: how far that is from the target, mm.
    pub(crate) measured_error_mm: Option<f64>,
    /// For a straight path: its goals.
    pub(crate) frames: Option<usize>,
}

#[pymethods]
impl Move {
    fn __repr__(&self) -> String {
        format!(
            "Move(arrived={}, measured_error_mm={}, clamped={:?})",
            self.arrived
                .map_or("None".to_string(), |a| if a { "True" } else { "False" }
                    .to_string()),
            self.measured_error_mm
                .map_or("None".to_string(), |e| format!("{e:.3}")),
            self.clamped
        )
    }
}

impl Move {
    /// What a move did, as Python is told it.
    pub(crate) fn of(py: Python<'_>, config: &ArmConfig, done: Done) -> PyResult<Move> {
        let goals = PyDict::new(py);
        for (name, deg) in &done.sent.goals_deg {
            goals.set_item(name, deg)?;
        }
        // By the goal's own measure (a point's distance, an aim's miss).
        let measured_error_mm = done
            .measured
            .filter(|_| done.to_target)
            .map(|a| a.error_m * 1e3);
        let solution = done
            .solution
            .map(|(s, us)| Py::new(py, Solution::of(config, s, us)))
            .transpose()?;
        Ok(Move {
            solution,
            goals_deg: goals.unbind(),
            clamped: done.sent.clamped,
            arrived: done.waited.then_some(done.measured.is_some()),
            outcome: done.waited.then_some(if done.measured.is_some() {
                "arrived"
            } else {
                "interrupted"
            }),
            measured_position: done
                .measured
                .map(|a| (a.effector_m.x, a.effector_m.y, a.effector_m.z)),
            measured_error_mm,
            frames: done.frames,
        })
    }
}
