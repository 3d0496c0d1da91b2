//! The one place the command line prints `error:`: every message that ends
//! a command, or a stream's line, goes through [`error`], so they all read
//! alike (and a test can find them); [`report`] says a command's failure
//! with the hint that clears it.

/// How the arm of this run is reached (`armctl -c CONFIG --port PORT `),
/// once the options are read.
static REACHED_WITH: std::sync::OnceLock<String> = std::sync::OnceLock::new();

/// Says how this run reaches its arm (`command`: `armctl` and the options
/// that do, as `Target::command` makes it): every `` `armctl …` `` a
/// message then names is that command, so it works as printed.
pub(crate) fn reached_with(command: &str) {
    let _ = REACHED_WITH.set(command.trim_end().to_string());
}

/// `text` with each `` `armctl `` command in it given the options that
/// reach this run's arm (where it names none of its own): for a message
/// printed elsewhere than `error:` lines (a scan's report on stdout).
pub(crate) fn with_options(text: &str) -> String {
    match REACHED_WITH.get() {
        Some(armctl) if !text.contains("`armctl -c ") => {
            text.replace("`armctl ", &format!("`{armctl} "))
        }
        _ => text.to_string(),
    }
}

/// Prints `error: TEXT` on stderr.
pub(crate) fn error(text: &str) {
    eprintln!("error: {}", with_options(text));
}

/// Writes `error: TEXT` as a line of `out` (a console's answer, such as
/// `armctl sim`'s on its stdout).
pub(crate) fn error_to(out: &mut dyn std::io::Write, text: &str) -> std::io::Result<()> {
    writeln!(out, "error: {}", with_options(text))
}

/// Prints an error the one way every command does, with what to try when
/// a servo is silent (most often the baud rate, the power or a cable).
pub(crate) fn report(err: &crate::exit::CliError) {
    // The error and each of its causes, as anyhow's `{:#}` prints them.
    let mut text = err.to_string();
    let mut cause = std::error::Error::source(err);
    while let Some(c) = cause {
        text.push_str(&format!(": {c}"));
        cause = c.source();
    }
    error(&text);
    if let Some(hint) = arm_hint(err) {
        eprintln!("hint: {}", with_options(&hint));
    }
    if is_silent(err) {
        eprintln!(
            "hint: {}",
            with_options("check that the servo has power and its cable is seated, and that the bus runs at the servos' baud rate: `armctl scan --baud all` looks for servos at every rate")
        );
    }
}

/// The library's hint for an arm error, as the command that does it.
fn arm_hint(err: &crate::exit::CliError) -> Option<String> {
    let hint = err.arm()?.hint()?;
    // A leader's servo: the command that clears it names the leader's
    // config, not the follower's.
    let text = arm_hint_text(hint)?;
    Some(match err {
        crate::exit::CliError::Teleop {
            leader: Some(options),
            ..
        } => format!(
            "on the leader: {}",
            text.replace("`armctl ", &format!("`armctl {options} "))
        ),
        _ => text,
    })
}

/// The words of a library hint.
fn arm_hint_text(hint: armctl::servo::Hint) -> Option<String> {
    use armctl::servo::{FaultClearing, Hint};
    Some(match hint {
        Hint::ClearFault(FaultClearing::Reboot) => "`armctl reboot` clears a hardware error (look at why first: it names each servo's error bits)".to_string(),
        Hint::ClearFault(FaultClearing::TorqueReenable) => "once the cause is gone, `armctl clear-fault` clears it (torque switched on again: these servos have no reboot; look at why first: it names each servo's error bits); a cause that stays needs the power switched off and on".to_string(),
        Hint::TorqueOff => "run `armctl torque off` (hold the arm: it goes limp), then the command again".to_string(),
        Hint::SetUp { dof } => format!("set it up with `armctl setup --dof {dof}` (torque off)"),
        _ => return None,
    })
}

/// Whether the root of `err` is a servo that does not answer.
pub(crate) fn is_silent(err: &crate::exit::CliError) -> bool {
    err.arm()
        .is_some_and(|e| matches!(e.root(), armctl::servo::ArmError::Missing { .. }))
}
