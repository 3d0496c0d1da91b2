//! Exit codes: one table, one meaning each, printed by `armctl --help` and
//! copied into the README (a test keeps the two the same), and the one place
//! that turns an error into its code.

use armctl::config::ConfigError;
use armctl::motion::Refusal;
use armctl::servo::cpu_latency::CpuLatencyError;
use armctl::servo::ArmError;
use std::process::ExitCode;

/// Every way a command ends, with its exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Exit {
    /// Everything worked.
    Ok = 0,
    /// A failure at run time that no one servo is to blame for.
    Failure = 1,
    /// The command line was not understood (clap's own code).
    #[allow(dead_code)]
    Usage = 2,
    /// The config or calibration file is invalid or unreadable.
    Config = 3,
    /// A target was not reached within the tolerance.
    NotReached = 4,
    /// Bad input: an argument value or a line on stdin was rejected.
    BadInput = 5,
    /// A signal (or end of input before a step completed) stopped the command.
    Interrupted = 6,
    /// A servo fault.
    Servo = 7,
    /// The serial port could not be opened.
    Port = 8,
    /// `--low-latency` could not hold the CPUs awake.
    Host = 9,
    /// `--wait` ran out of time before the servos arrived.
    TimedOut = 10,
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> ExitCode {
        ExitCode::from(e as u8)
    }
}

/// Every code with its meaning, as `--help` and the README give them.
pub(crate) const TABLE: [(Exit, &str); 11] = [
    (Exit::Ok, "success"),
    (
        Exit::Failure,
        "run-time failure no one servo is to blame for: the port failed while in use, \
         reading input or writing output failed",
    ),
    (Exit::Usage, "the command line was not understood"),
    (
        Exit::Config,
        "the config or the calibration file is invalid or unreadable",
    ),
    (
        Exit::NotReached,
        "a target was not reached within the tolerance (the leaning pose is still sent or printed)",
    ),
    (
        Exit::BadInput,
        "bad input: an argument value or a line on stdin was rejected and nothing was sent \
         for it (a stream goes on with the next line), or the address `panel --listen` \
         asks for is in use",
    ),
    (
        Exit::Interrupted,
        "interrupted: SIGINT (Ctrl-C), SIGTERM, SIGHUP or SIGQUIT brought the arm to a \
         controlled stop (decelerated to rest, never turning back), or input ended before a \
         calibration or set-up step completed, or a signal ended a set-up or a scan (`serve`, \
         `panel` and `sim` end on a signal as their normal end: exit 0)",
    ),
    (
        Exit::Servo,
        "servo fault: a servo missing (or a scan that found none), silent or garbled after \
         the retries, the wrong model, a hardware error (`status` says it too; `armctl \
         clear-fault`), torque off or refused, or limits not writable with torque on; every \
         servo still answering was decelerated to rest",
    ),
    (
        Exit::Port,
        "the serial port could not be opened: missing, busy (held by another program), \
         not permitted, not a serial port; or every simulated arm the config may have \
         (16) is in use by other dry runs or `armctl sim`s",
    ),
    (
        Exit::Host,
        "--low-latency could not hold /dev/cpu_dma_latency (not permitted, or no such device)",
    ),
    (
        Exit::TimedOut,
        "--wait timed out before the servos arrived; the arm was decelerated to rest",
    ),
];

/// The text for `--help`: the table, each meaning wrapped under its code.
pub(crate) fn help() -> String {
    let mut s = String::from("Exit codes:");
    for (code, meaning) in TABLE {
        let mut line = format!("  {:>2} ", code as u8);
        for word in meaning.split(' ') {
            if line.chars().count() + 1 + word.chars().count() > 78 {
                s.push('\n');
                s.push_str(&line);
                line = "     ".to_string();
            }
            line.push(' ');
            line.push_str(word);
        }
        s.push('\n');
        s.push_str(&line);
    }
    s
}

/// A port that could not be opened, with what to do about it: exit 8.
pub(crate) use armctl::connection::PortAdvice as PortError;

/// A rejected argument or input value: exit 5, nothing was sent.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub(crate) struct BadInput(pub(crate) String);

/// Every way a command fails, by what decides its exit code: the library's
/// errors a command lets through, each in its own variant, and the command
/// line's own. [`CliError::exit`] is one exhaustive match, so a new kind of
/// failure gets its code where it is added; what no servo is to blame for
/// (I/O, a file that cannot be written, zenoh) is [`CliError::Failure`].
#[derive(Debug, thiserror::Error)]
pub(crate) enum CliError {
    /// A rejected argument or input value.
    #[error(transparent)]
    BadInput(#[from] BadInput),
    /// The config or calibration file.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A port that could not be opened.
    #[error(transparent)]
    Port(#[from] PortError),
    /// `--low-latency` could not hold the CPUs awake.
    #[error(transparent)]
    Host(#[from] CpuLatencyError),
    /// A goal the safe path refused.
    #[error(transparent)]
    Refused(#[from] Refusal),
    /// The servos refused or failed.
    #[error(transparent)]
    Arm(#[from] ArmError),
    /// The solver could not start (a target that is not finite).
    #[error(transparent)]
    Ik(#[from] armctl::ik::IkError),
    /// The config's chain could not be formed.
    #[error(transparent)]
    Chain(#[from] armctl::ik::ChainError),
    /// The bus itself, used without an arm (scan, set-up).
    #[error(transparent)]
    Bus(#[from] armctl::servo::BackendError),
    /// Teleoperation's end: a servo of either arm (the table's servo
    /// code), a refusal while easing in, a leader lost; with the leader's
    /// config where the leader is what failed, for a hint that names it.
    #[error("{error}")]
    Teleop {
        /// Why it ended (boxed: the other errors stay small).
        error: Box<armctl::motion::teleop::TeleopError>,
        /// The options that reach the leader (`-c LEADER.toml`, and its
        /// `--port` or `--dry-run`), when the leader failed: a hint's
        /// command names them.
        leader: Option<String>,
    },
    /// A run-time failure no one servo is to blame for.
    #[error(transparent)]
    Failure(#[from] anyhow::Error),
}

/// Errors that are failures of the run, not of a servo or the input.
macro_rules! failures {
    ($($t:ty),*) => {$(
        impl From<$t> for CliError {
            fn from(e: $t) -> CliError {
                CliError::Failure(e.into())
            }
        }
    )*};
}

failures!(
    std::io::Error,
    serde_json::Error,
    armctl_ros2::names::NameError
);

/// The node's errors: what was given, bad input; the rest, failures.
impl From<armctl_node::NodeError> for CliError {
    fn from(e: armctl_node::NodeError) -> CliError {
        match e {
            armctl_node::NodeError::BadInput(text) => CliError::BadInput(BadInput(text)),
            other => CliError::Failure(other.into()),
        }
    }
}

impl CliError {
    /// How a command that failed so ends.
    pub(crate) fn exit(&self) -> Exit {
        match self {
            CliError::BadInput(_) => Exit::BadInput,
            CliError::Config(_) => Exit::Config,
            CliError::Port(_) => Exit::Port,
            CliError::Host(_) => Exit::Host,
            CliError::Refused(r) if r.is_bad_goal() => Exit::BadInput,
            CliError::Refused(_) => Exit::NotReached,
            CliError::Arm(e) if e.is_servo_fault() => Exit::Servo,
            CliError::Teleop { error, .. } => teleop_exit(error),
            // A servo that stays silent or garbled on a bare bus (the
            // servo tools): the table's code for a servo missing.
            CliError::Bus(e) if is_servo_silent(e) => Exit::Servo,
            CliError::Arm(_)
            | CliError::Ik(_)
            | CliError::Chain(_)
            | CliError::Bus(_)
            | CliError::Failure(_) => Exit::Failure,
        }
    }

    /// The arm's error, when the servos are what failed.
    pub(crate) fn arm(&self) -> Option<&ArmError> {
        match self {
            CliError::Arm(e) => Some(e),
            CliError::Teleop { error, .. } => error.arm_error(),
            _ => None,
        }
    }
}

/// Whether the bus's error is a servo's silence or garbled replies.
fn is_servo_silent(e: &armctl::servo::BackendError) -> bool {
    use armctl::servo::{BusError, ErrorKind};
    e.servo().is_some() && matches!(e.kind(), ErrorKind::Timeout | ErrorKind::Corrupted)
}

/// A teleoperation's end as the table has it: a servo of either arm by its
/// error, a refusal by its kind, the rest a failure of the run.
fn teleop_exit(e: &armctl::motion::teleop::TeleopError) -> Exit {
    use armctl::motion::teleop::TeleopError;
    use armctl::motion::MoveError;
    match (e.arm_error(), e) {
        (Some(a), _) if a.is_servo_fault() => Exit::Servo,
        (
            None,
            TeleopError::Refused {
                error: MoveError::Refused(r),
                ..
            },
        ) => {
            if r.is_bad_goal() {
                Exit::BadInput
            } else {
                Exit::NotReached
            }
        }
        _ => Exit::Failure,
    }
}

/// Ends the function with a [`CliError::Failure`] of this message (as
/// `anyhow::bail!`, for the command line's error type).
macro_rules! fail {
    ($($message:tt)*) => {
        return Err($crate::exit::CliError::Failure(anyhow::anyhow!($($message)*)))
    };
}
pub(crate) use fail;

/// What a command returns: its exit code, or why it failed.
pub(crate) type CliResult<T> = Result<T, CliError>;

/// Combines the outcome of many items: bad input outranks a timeout, which
/// outranks not reached.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Outcome {
    pub(crate) bad_input: bool,
    pub(crate) timed_out: bool,
    pub(crate) not_reached: bool,
}

impl Outcome {
    pub(crate) fn code(self) -> ExitCode {
        ExitCode::from(if self.bad_input {
            Exit::BadInput
        } else if self.timed_out {
            Exit::TimedOut
        } else if self.not_reached {
            Exit::NotReached
        } else {
            Exit::Ok
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_of_failure_has_its_code() {
        use armctl::workspace::Intrusion;
        let bad = CliError::from(BadInput("x".into()));
        assert_eq!(bad.exit(), Exit::BadInput);
        let port = CliError::from(PortError {
            path: "/dev/ttyUSB0".into(),
            reason: "busy".into(),
            hint: "stop the other".into(),
        });
        assert_eq!(port.exit(), Exit::Port);
        let io = CliError::from(std::io::Error::other("disk full"));
        assert_eq!(io.exit(), Exit::Failure);
        let ik = CliError::from(armctl::ik::IkError::BadTolerance(0.0));
        assert_eq!(ik.exit(), Exit::Failure);
        let cfg = armctl::config::ArmConfig::load("../config/arm.toml".as_ref())
            .unwrap_or_else(|e| panic!("{e}"));
        let below = armctl::motion::check_target(&cfg, glam::DVec3::new(0.2, 0.0, -0.5))
            .err()
            .unwrap_or_else(|| panic!("below the floor is refused"));
        assert_eq!(CliError::from(below).exit(), Exit::BadInput);
        let no_answer = Refusal::AnswerEntersZone(Intrusion {
            zone: "the floor".into(),
            part: "the tool".into(),
        });
        assert_eq!(CliError::from(no_answer).exit(), Exit::NotReached);
    }

    #[test]
    fn every_code_once_in_order_and_help_fits_a_terminal() {
        for (i, (code, _)) in TABLE.iter().enumerate() {
            assert_eq!(usize::from(*code as u8), i);
        }
        let text = help();
        assert!(text.lines().all(|l| l.chars().count() <= 80), "{text}");
        assert!(text.lines().all(|l| !l.ends_with(' ')), "{text}");
        assert!(text.contains("\n  10  --wait timed out"));
    }
}
