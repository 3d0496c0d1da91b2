//! Exit codes: one table, one meaning each, printed by `armctl --help` and
//! copied into the README (a test keeps the two the same), and the one place
//! that turns an error into its code.

use armctl::config::ConfigError;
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
         for it (a stream goes on with the next line)",
    ),
    (
        Exit::Interrupted,
        "interrupted: SIGINT (Ctrl-C), SIGTERM, SIGHUP or SIGQUIT brought the arm to a \
         controlled stop (decelerated to rest, never turning back), or input ended before a \
         calibration or set-up step completed (`serve` and `sim` end on a signal as their \
         normal end: exit 0)",
    ),
    (
        Exit::Servo,
        "servo fault: a servo missing, silent or garbled after the retries, the wrong model, \
         a hardware error (`armctl reboot`), torque off or refused, or limits not writable \
         with torque on; every servo still answering was decelerated to rest",
    ),
    (
        Exit::Port,
        "the serial port could not be opened: missing, busy (held by another program), \
         not permitted, not a serial port; or the config's simulated arm is in use by \
         another dry run or `armctl sim`",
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
#[derive(Debug, thiserror::Error)]
#[error("{path}: {reason}\n  hint: {hint}")]
pub(crate) struct PortError {
    pub(crate) path: String,
    pub(crate) reason: String,
    pub(crate) hint: String,
}

/// A rejected argument or input value: exit 5, nothing was sent.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub(crate) struct BadInput(pub(crate) String);

/// How a command that failed with `err` ends.
pub(crate) fn code_for(err: &anyhow::Error) -> Exit {
    if err.downcast_ref::<PortError>().is_some() {
        return Exit::Port;
    }
    if err.downcast_ref::<CpuLatencyError>().is_some() {
        return Exit::Host;
    }
    if err.downcast_ref::<BadInput>().is_some() {
        return Exit::BadInput;
    }
    if err.downcast_ref::<ConfigError>().is_some() {
        return Exit::Config;
    }
    if let Some(r) = err.downcast_ref::<armctl::safe::Refusal>() {
        return if r.is_bad_goal() {
            Exit::BadInput
        } else {
            Exit::NotReached
        };
    }
    match err.downcast_ref::<ArmError>() {
        Some(e) if e.is_servo_fault() => Exit::Servo,
        _ => Exit::Failure,
    }
}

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
