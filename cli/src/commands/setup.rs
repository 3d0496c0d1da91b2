//! `armctl setup`: give factory-new servos their ids, baud and Return Delay
//! Time, one at a time.

use crate::connect::{self, Target};
use crate::exit;
use crate::input::InputLine;
use crate::waiting::SIGNAL_POLL;
use armctl::config::ArmConfig;
use armctl::servo::setup::{as_factory, factory_last, setup_one_watched, SetupError, SetupTarget};
use std::io::Write;
use std::ops::ControlFlow;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};

#[derive(Debug, clap::Args)]
pub(crate) struct SetupArgs {
    /// Set up only these DOFs (default: every servo, in config order).
    #[arg(long = "dof", value_name = "NAME")]
    dofs: Vec<String>,

    /// Servos set up in an earlier run that are on the line too (their DOFs).
    #[arg(long = "done", value_name = "NAME")]
    done: Vec<String>,
}

/// Whether `--dof name` (or `--done name`) takes target `t`: the DOF's
/// servo and its shadow, or the shadow alone by its own name.
fn is_for(t: &SetupTarget, name: &str) -> bool {
    t.dof == name || t.dof.strip_suffix("'s shadow") == Some(name)
}

/// `bauds`: the global `--baud LIST|all` (default all).
pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    bauds: Option<&crate::baud::Bauds>,
    args: &SetupArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let family = config.bus.family;
    if let Some(b) = bauds {
        b.check_for(&[family]).map_err(exit::BadInput)?;
    }
    let bauds = bauds.map_or_else(|| family.bauds().to_vec(), |b| b.rates(family));
    let all = config.setup_targets();
    let Some((todo, mut done)) = chosen(&all, args) else {
        return Ok(exit::Exit::BadInput.into());
    };
    // A signal ends the set-up between two steps or two bauds of a scan,
    // never in the middle of a servo's writes.
    let stop = crate::signals::catch()?;
    let mut connection = connect::open(config, target)?;
    let lines = crate::input::stdin_lines();
    // With --json the prompts go to stderr and stdout gets one line at the end.
    let mut stderr = std::io::stderr();
    let text = crate::report::text_sink(json_out, out, &mut stderr);
    let mut set_up = Vec::new();
    for t in &todo {
        writeln!(text, "{}", prompt(t, &done))?;
        text.flush()?;
        if !enter_pressed(&lines, stop) {
            crate::say::error(&format!(
                "setup interrupted before {}; {}",
                t.dof,
                so_far(config, target, &done)
            ));
            return Ok(exit::Exit::Interrupted.into());
        }
        let mut watch = |_baud: u32| {
            if stop.load(Ordering::Relaxed) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        };
        match setup_one_watched(&mut connection.bus, t, &done, &bauds, &mut watch) {
            Ok(r) => {
                writeln!(
                    text,
                    "{}: found {} → now id {} at {} baud, Return Delay Time {} µs; verified",
                    t.dof, r.found, t.id, t.baud, t.return_delay_us
                )?;
                set_up.push(json_of(t));
                done.push(t.clone());
            }
            Err(SetupError::Stopped { .. }) => {
                crate::say::error(&format!(
                    "setup interrupted while looking for the servo for {} (nothing was written to it); {}",
                    t.dof,
                    so_far(config, target, &done)
                ));
                return Ok(exit::Exit::Interrupted.into());
            }
            Err(e) => {
                crate::say::report(&crate::exit::CliError::Failure(e.into()));
                eprintln!("  {}", so_far(config, target, &done));
                return Ok(exit::Exit::Servo.into());
            }
        }
    }
    if json_out {
        crate::report::json_line(out, &serde_json::json!({ "set_up": set_up }))?;
    } else {
        writeln!(text, "{} servos set up", todo.len())?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A servo set up, as `--json` lists it.
fn json_of(t: &SetupTarget) -> serde_json::Value {
    serde_json::json!({
        "dof": t.dof,
        "model": t.model.name(),
        "id": t.id,
        "baud": t.baud,
        "return_delay_us": t.return_delay_us,
    })
}

/// Waits for Enter; false at the end of input or on a signal.
fn enter_pressed(lines: &Receiver<Option<InputLine>>, stop: &AtomicBool) -> bool {
    loop {
        if stop.load(Ordering::Relaxed) {
            return false;
        }
        match lines.recv_timeout(SIGNAL_POLL) {
            Ok(Some(_)) => return true,
            Ok(None) | Err(RecvTimeoutError::Disconnected) => return false,
            Err(RecvTimeoutError::Timeout) => {}
        }
    }
}

/// The servos set up so far, and the command that goes on from there.
fn so_far(config: &ArmConfig, target: &Target, done: &[SetupTarget]) -> String {
    let mut names: Vec<&str> = done
        .iter()
        .map(|d| d.dof.strip_suffix("'s shadow").unwrap_or(&d.dof))
        .collect();
    names.dedup();
    if names.is_empty() {
        return "set up so far: none".to_string();
    }
    let done_args: Vec<String> = names.iter().map(|n| format!("--done {n}")).collect();
    format!(
        "set up so far: {}; go on with `{}`",
        names.join(", "),
        target.command(config, &format!("setup {}", done_args.join(" ")))
    )
}

/// The prompt before servo `t` is set up, with the ones set up before
/// (`done`), as a sentence.
fn prompt(t: &SetupTarget, done: &[SetupTarget]) -> String {
    let names: Vec<&str> = done.iter().map(|d| d.dof.as_str()).collect();
    let keep = match names.as_slice() {
        [] => " (no other servo on the line)".to_string(),
        [one] => format!(", keeping the servo set up before ({one}) connected"),
        many => format!(
            ", keeping the {} servos set up before ({}) connected",
            many.len(),
            many.join(", ")
        ),
    };
    format!(
        "Connect the servo for {} ({}, to become id {}){keep}, then press Enter.",
        t.dof,
        t.model.name(),
        t.id
    )
}

/// The servos to set up (those named, else every one; a servo set up as a
/// factory-new one answers, last) and those already done (`--done`); `None`
/// when a name is no servo's (said).
fn chosen(all: &[SetupTarget], args: &SetupArgs) -> Option<(Vec<SetupTarget>, Vec<SetupTarget>)> {
    for name in args.dofs.iter().chain(&args.done) {
        if !all.iter().any(|t| is_for(t, name)) {
            crate::say::error(&format!("no servo drives a DOF named `{name}`"));
            return None;
        }
    }
    if let Some(both) = args.dofs.iter().find(|d| args.done.contains(d)) {
        crate::say::error(&format!(
            "`{both}` is given both to set up (--dof) and as set up before (--done); nothing was sent"
        ));
        return None;
    }
    let todo: Vec<SetupTarget> = if args.dofs.is_empty() {
        all.to_vec()
    } else {
        all.iter()
            .filter(|t| args.dofs.iter().any(|n| is_for(t, n)))
            .cloned()
            .collect()
    };
    let todo = factory_last(todo);
    if let Some(last) = todo.iter().rev().find(|t| as_factory(t)) {
        if todo.len() > 1 {
            eprintln!(
                "note: {} becomes id {} at {} baud, as a factory-new servo answers: it is set up last",
                last.dof, last.id, last.baud
            );
        }
    }
    let done: Vec<SetupTarget> = all
        .iter()
        .filter(|t| args.done.iter().any(|n| is_for(t, n)))
        .cloned()
        .collect();
    // What was set up before is not set up again (a second servo would be
    // given its id).
    let todo: Vec<SetupTarget> = todo.into_iter().filter(|t| !done.contains(t)).collect();
    Some((todo, done))
}
