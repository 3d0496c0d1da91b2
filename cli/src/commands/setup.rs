//! `armctl setup`: give factory-new servos their ids, baud and Return Delay
//! Time, one at a time.

use crate::connect::{self, Target};
use crate::exit;
use armctl::config::ArmConfig;
use armctl::servo::setup::{as_factory, factory_last, setup_one, SetupTarget};
use std::io::{BufRead, Write};
use std::process::ExitCode;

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
    let bauds = bauds.map_or_else(|| family.bauds().to_vec(), |b| b.rates(family));
    let all = config.setup_targets();
    let Some((todo, mut done)) = chosen(&all, args) else {
        return Ok(exit::Exit::BadInput.into());
    };
    let mut connection = connect::open(config, target)?;
    let mut lines = std::io::stdin().lock().lines();
    // With --json the prompts go to stderr and stdout gets one line at the end.
    let mut stderr = std::io::stderr();
    let text = crate::report::text_sink(json_out, out, &mut stderr);
    let mut set_up = Vec::new();
    for t in &todo {
        writeln!(text, "{}", prompt(t, &done))?;
        text.flush()?;
        if !matches!(lines.next(), Some(Ok(_))) {
            let names: Vec<&str> = done.iter().map(|d| d.dof.as_str()).collect();
            crate::say::error(&format!(
                "setup interrupted before {}; set up so far: {}",
                t.dof,
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ));
            return Ok(exit::Exit::Interrupted.into());
        }
        match setup_one(&mut connection.bus, t, &done, &bauds) {
            Ok(r) => {
                writeln!(
                    text,
                    "{}: found {} → now id {} at {} baud, Return Delay Time {} µs; verified",
                    t.dof, r.found, t.id, t.baud, t.return_delay_us
                )?;
                set_up.push(serde_json::json!({
                    "dof": t.dof,
                    "model": t.model.name(),
                    "id": t.id,
                    "baud": t.baud,
                    "return_delay_us": t.return_delay_us,
                }));
                done.push(t.clone());
            }
            Err(e) => {
                crate::say::report(&crate::exit::CliError::Failure(e.into()));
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
    Some((todo, done))
}
