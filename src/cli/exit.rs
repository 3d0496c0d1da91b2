//! Exit codes, documented in `armctl --help`.

use std::process::ExitCode;

/// Everything worked (for `solve`: every target was reached).
pub(crate) const OK: u8 = 0;
/// A failure at run time: reading input or writing output failed.
pub(crate) const FAILURE: u8 = 1;
/// The command line was not understood (clap's own code).
#[allow(dead_code)]
pub(crate) const USAGE: u8 = 2;
/// The config file is invalid or unreadable.
pub(crate) const CONFIG: u8 = 3;
/// `solve`: a target was not reached within the tolerance (the pose that
/// leans toward it is still printed).
pub(crate) const NOT_REACHED: u8 = 4;
/// Bad input: a value on the command line or a line on stdin was rejected
/// (a stream goes on with the next line).
pub(crate) const BAD_INPUT: u8 = 5;

/// Ctrl-C during a move: the motion was stopped where it was.
pub(crate) const INTERRUPTED: u8 = 6;
/// A servo fault: a configured servo missing, the wrong model, a hardware
/// error, or limits that cannot be written with torque on.
pub(crate) const SERVO: u8 = 7;
/// The serial port could not be opened (missing, busy, not permitted).
pub(crate) const PORT: u8 = 8;
/// `--low-latency` could not hold the CPUs awake (no permission on
/// `/dev/cpu_dma_latency`, or no such device).
pub(crate) const HOST: u8 = 9;

/// The text for `--help`.
pub(crate) const HELP: &str = "\
Exit codes:
  0  success (solve: every target reached)
  1  run-time failure (reading input or writing output)
  2  the command line was not understood
  3  the config file is invalid or unreadable
  4  solve: a target was not reached within the tolerance
  5  bad input: an argument value or a line on stdin was rejected
     (streams go on with the next line)
  6  interrupted by Ctrl-C during a move (the arm was stopped where it was)
  7  servo fault: a configured servo missing, a model mismatch, a hardware
     error (run `armctl reboot`), or limits not writable with torque on
  8  the serial port could not be opened (see `armctl ports`)
  9  --low-latency: /dev/cpu_dma_latency could not be held (permission?)";

/// Combines the outcome of many items: bad input outranks not reached.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Outcome {
    pub(crate) bad_input: bool,
    pub(crate) not_reached: bool,
}

impl Outcome {
    pub(crate) fn code(self) -> ExitCode {
        ExitCode::from(if self.bad_input {
            BAD_INPUT
        } else if self.not_reached {
            NOT_REACHED
        } else {
            OK
        })
    }
}
