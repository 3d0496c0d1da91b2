//! The library's loops from Python: `armctl.teleop` (a leader moved by
//! hand drives a follower), `armctl.record` (an arm's motion to a
//! recording, FILE.mcap or FILE.csv) and `armctl.replay` (a recording played through the safe path),
//! each a thin binding over `armctl::motion`, with the GIL released and
//! Ctrl-C (or `stop()` from another thread) ending it with a controlled
//! stop.

use crate::arm::Arm;
use crate::errors;
use crate::open_arm::{without_gil, Driven, Failure};
use armctl::config::ArmConfig;
use armctl::motion::replay::{play, prepare, Played};
use armctl::motion::teleop::{
    prepare_leader, run_pair, Mapping, MappingError, Observer, Pair, Second, SinkError,
    TeleopError, TeleopOptions, Totals,
};
use armctl::record::file::{unix_ns, Format, Writer, LEADER_TOPIC};
use armctl::record::Frame;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A rate above 0 and at most `max_hz`, and a duration above 0.
fn timing(rate: f64, max_hz: f64, duration: Option<f64>) -> PyResult<Option<Duration>> {
    if !(rate.is_finite() && rate > 0.0 && rate <= max_hz) {
        return Err(PyValueError::new_err(format!(
            "rate must be above 0 and at most {max_hz} Hz, got {rate}"
        )));
    }
    match duration {
        Some(d) if !(d.is_finite() && d > 0.0) => Err(PyValueError::new_err(format!(
            "duration must be above 0 s, got {d}"
        ))),
        d => Ok(d.map(Duration::from_secs_f64)),
    }
}

/// A file to record to: FILE.mcap (a ROS 2 bag) or FILE.csv.
fn recording_path(path: &Path) -> PyResult<()> {
    Format::of(path)
        .map(|_| ())
        .map_err(|e| PyValueError::new_err(format!("{e}; nothing was done")))
}

/// The follower's frames (and the leader's, in a bag) to a recording;
/// what is said, to stderr.
struct Teller {
    writer: Option<Writer>,
    names: Vec<String>,
    leader_names: Vec<String>,
}

impl Teller {
    /// A teller that records to `path` (when given) the joints `names`
    /// and the leader's `leader_names`.
    fn new(
        path: Option<&Path>,
        names: Vec<String>,
        leader_names: Vec<String>,
    ) -> Result<Teller, Failure> {
        let writer = path.map(|p| Writer::create(p, &names)).transpose()?;
        Ok(Teller {
            writer,
            names,
            leader_names,
        })
    }
}

/// How the leader drives the follower: its tool's pose scaled by `scale`
/// (`cartesian`), or joint by joint by name. A follower whose chain cannot
/// be formed is a `ConfigError`; a leader without the follower's DOFs a
/// `ValueError`.
fn mapping_of(
    py: Python<'_>,
    follower: &ArmConfig,
    leader: &ArmConfig,
    cartesian: bool,
    scale: f64,
) -> PyResult<Mapping> {
    Mapping::of(follower, leader, cartesian, scale).map_err(|e| match e {
        MappingError::Chain(e) => errors::chain_error(py, &e),
        e => PyValueError::new_err(e.to_string()),
    })
}

impl Observer for Teller {
    fn said(&mut self, text: &str) {
        eprintln!("armctl.teleop: {text}");
    }

    fn second(&mut self, _second: &Second) -> Result<(), SinkError> {
        if let Some(w) = &mut self.writer {
            w.flush()?;
        }
        Ok(())
    }

    fn record(&mut self, follower: &Frame, leader: &Frame) -> Result<(), SinkError> {
        if let Some(w) = &mut self.writer {
            let ns = unix_ns();
            w.write(&self.names, follower, ns)?;
            w.write_on(LEADER_TOPIC, &self.leader_names, leader, ns)?;
        }
        Ok(())
    }
}

/// A run's figures as a dict.
fn totals_dict<'py>(py: Python<'py>, t: &Totals) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("duration_s", t.duration_s)?;
    d.set_item("goals_sent", t.goals_sent)?;
    d.set_item("rate_hz", t.rate_hz)?;
    d.set_item("lag_ms", t.lag_ms)?;
    d.set_item("clamps", t.clamps)?;
    d.set_item("held", t.held)?;
    d.set_item("worst_error_deg", t.worst_error_deg)?;
    d.set_item("speed_capped_s", t.speed_capped_s)?;
    d.set_item("cycle_median_us", t.cycle.cycle_median_us)?;
    d.set_item("cycle_p99_us", t.cycle.cycle_p99_us)?;
    d.set_item("cycle_p999_us", t.cycle.cycle_p999_us)?;
    d.set_item("late_cycles", t.cycle.late_cycles)?;
    Ok(d)
}

/// A teleoperation's end as Python's exception: a servo's (of either arm)
/// as the arm's error, named; the rest as a bus error.
fn teleop_error(py: Python<'_>, e: &TeleopError) -> PyErr {
    match e.arm_error() {
        Some(a) => errors::arm_error_as(py, a, e.to_string()),
        None => match e {
            TeleopError::Refused { error, .. } => errors::move_error(py, error),
            _ => errors::BusError::new_err(e.to_string()),
        },
    }
}

/// `armctl.teleop(follower, leader, ...)`: the leader (moved by hand: its
/// torque off, or held at its config's `[teleop] hold_current_ma`) drives
/// the follower, joint by joint by name or, with `cartesian=True`, by its
/// tool's pose scaled by `scale`; at `rate` Hz until `duration` s pass or
/// Ctrl-C (or `follower.stop()`), the follower coming to a controlled
/// stop. `record` (FILE.mcap, with the leader's too, or FILE.csv; never over
/// a file that is there) keeps the follower's motion. Returns the
/// run's figures.
#[pyfunction]
#[pyo3(signature = (follower, leader, *, rate=100.0, duration=None, cartesian=false, scale=1.0, record=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn teleop<'py>(
    py: Python<'py>,
    follower: &Arm,
    leader: &Arm,
    rate: f64,
    duration: Option<f64>,
    cartesian: bool,
    scale: f64,
    record: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let duration = timing(rate, 2000.0, duration)?;
    if !(scale.is_finite() && scale > 0.0 && scale <= 10.0) {
        return Err(PyValueError::new_err(format!(
            "scale must be above 0 and at most 10, got {scale}"
        )));
    }
    if std::ptr::eq(follower, leader) {
        return Err(PyValueError::new_err(
            "the follower and the leader are one arm; open each of its own config",
        ));
    }
    if let Some(r) = &record {
        recording_path(r)?;
    }
    let (fc, lc) = (follower.config_arc().clone(), leader.config_arc().clone());
    let mapping = mapping_of(py, &fc, &lc, cartesian, scale)?;
    let mut fg = follower.lock(py)?;
    let mut lg = leader.lock(py)?;
    let (Some(fo), Some(lo)) = (fg.as_mut(), lg.as_mut()) else {
        return Err(PyValueError::new_err("the arm is closed"));
    };
    let options = TeleopOptions {
        rate_hz: rate,
        duration,
        record: record.is_some(),
    };
    let stop = follower.stop_flag();
    let ran = without_gil(
        py,
        true,
        stop,
        |stop| -> Result<Result<Totals, TeleopError>, Failure> {
            let leader_arm = lo.limp_arm()?;
            prepare_leader(leader_arm, &lc)?;
            let mover = fo.mover(&fc)?;
            let mut teller = Teller::new(
                record.as_deref(),
                mover.arm().joint_names(),
                leader_arm.joint_names(),
            )?;
            let mut pair = Pair {
                label: String::new(),
                follower: mover,
                leader: leader_arm,
                leader_config: &lc,
                mapping,
            };
            let result = run_pair(&mut pair, &options, stop, &mut teller);
            if let Some(w) = teller.writer.take() {
                w.finish()?;
            }
            Ok(result)
        },
    )?;
    drop((fg, lg));
    match ran {
        Err(f) => Err(f.into_py(py, &fc)),
        Ok(Err(e)) => Err(teleop_error(py, &e)),
        Ok(Ok(totals)) => totals_dict(py, &totals),
    }
}

/// `armctl.record(arm, path, ...)` (also `arm.record(path, ...)`): the
/// arm's motion (positions by name; the gripper's too) to `path`
/// (FILE.mcap, a ROS 2 bag, or FILE.csv; never over a file that is
/// there) at `rate` Hz until `duration` s pass or Ctrl-C; `limp=True`
/// switches its torque off first, to be moved by hand. Returns the frames
/// taken, the duration, and how they kept time (`cycles`, `cycle_median_us`,
/// `late_cycles`: the frames that began late).
#[pyfunction]
#[pyo3(signature = (arm, path, *, rate=100.0, duration=None, limp=false))]
pub(crate) fn record<'py>(
    py: Python<'py>,
    arm: &Arm,
    path: PathBuf,
    rate: f64,
    duration: Option<f64>,
    limp: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let duration = timing(rate, 1000.0, duration)?;
    recording_path(&path)?;
    let recorded = arm.with_open(py, true, |open, _config, stop| {
        let mut driven = if limp {
            Driven::Idle(open.limp_arm()?)
        } else {
            open.driven()?
        };
        let names = driven.arm().joint_names();
        let mut writer = Writer::create(&path, &names)?;
        let mut flushed = std::time::Instant::now();
        let source = driven.recordable();
        let recorded = armctl::motion::record::record(source, rate, duration, stop, |frame| {
            writer.write(&names, frame, unix_ns())?;
            if flushed.elapsed() >= Duration::from_secs(1) {
                flushed = std::time::Instant::now();
                writer.flush()?;
            }
            Ok(())
        });
        // What was recorded is kept, whatever ended it.
        writer.finish()?;
        recorded.map_err(|e| match e {
            armctl::motion::record::RecordError::Arm(e) => Failure::Arm(e),
            armctl::motion::record::RecordError::Sink(e) => Failure::Broken(e.to_string()),
        })
    })?;
    let d = PyDict::new(py);
    d.set_item("file", path.display().to_string())?;
    d.set_item("frames", recorded.frames)?;
    d.set_item("duration_s", recorded.duration_s)?;
    d.set_item("cycles", recorded.timing.cycles)?;
    d.set_item("cycle_median_us", recorded.timing.cycle_median_us)?;
    d.set_item("late_cycles", recorded.timing.late_cycles)?;
    Ok(d)
}

/// `armctl.replay(arm, path, speed=1.0)` (also `arm.replay(...)`): plays a
/// recording (FILE.mcap or FILE.csv, as `record` and `armctl record` write
/// it) through the safe path at
/// `speed` times its pace: checked whole first (names, limits, keep-out
/// zones; nothing sent if refused), eased in from where the arm is, each
/// frame at its time. Ctrl-C or `stop()` bring the arm to a controlled
/// stop. Returns the frames played and whether it was interrupted.
#[pyfunction]
#[pyo3(signature = (arm, path, *, speed=1.0))]
pub(crate) fn replay<'py>(
    py: Python<'py>,
    arm: &Arm,
    path: PathBuf,
    speed: f64,
) -> PyResult<Bound<'py, PyDict>> {
    if !(speed.is_finite() && speed > 0.0 && speed <= 10.0) {
        return Err(PyValueError::new_err(format!(
            "speed must be above 0 and at most 10, got {speed}"
        )));
    }
    let read = armctl::record::file::read(&path).map_err(|e| errors::file_error(&e))?;
    let config = arm.config_arc().clone();
    let playback = prepare(&config, &read.recording, None, None)
        .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?;
    let played = arm.with_open(py, true, |open, config, stop| {
        let mover = open.mover(config)?;
        play(mover, &playback, speed, stop).map_err(Failure::Move)
    })?;
    let (frames, interrupted) = match played {
        Played::Done { frames } => (frames, false),
        Played::Interrupted { frames } => (frames, true),
    };
    let d = PyDict::new(py);
    d.set_item("frames", playback.poses.len())?;
    d.set_item("played", frames)?;
    d.set_item("interrupted", interrupted)?;
    Ok(d)
}

/// The loops as the arm's own methods too (a second block of methods:
/// pyo3's `multiple-pymethods`, so that `arm.rs` knows nothing of the
/// loops).
#[pymethods]
impl Arm {
    /// The arm's motion to `path` (FILE.mcap or FILE.csv) until `duration` s or Ctrl-C:
    /// `armctl.record(arm, ...)`.
    #[pyo3(name = "record", signature = (path, *, rate=100.0, duration=None, limp=false))]
    fn record_method<'py>(
        &self,
        py: Python<'py>,
        path: PathBuf,
        rate: f64,
        duration: Option<f64>,
        limp: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        record(py, self, path, rate, duration, limp)
    }

    /// A recording (FILE.mcap or FILE.csv) played through the safe path:
    /// `armctl.replay(arm, ...)`.
    #[pyo3(name = "replay", signature = (path, *, speed=1.0))]
    fn replay_method<'py>(
        &self,
        py: Python<'py>,
        path: PathBuf,
        speed: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        replay(py, self, path, speed)
    }
}
