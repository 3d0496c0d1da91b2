//! `armctl scan`: find servos at any baud.

use crate::connect::{self, Target};
use crate::text_table::{Align, TextTable};
use armctl::config::ArmConfig;
use armctl::servo::sweep::{self, FoundServo, Sweep, SweepStep};
use armctl::servo::{Protocol, ServoModel};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;
use std::io::{IsTerminal, Write};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct ScanArgs {
    /// Ids to try, e.g. `1-20` or `3` (default: all, by broadcast ping).
    #[arg(long, value_name = "RANGE")]
    ids: Option<String>,
    /// The servo families to look for: `dynamixel`, `feetech` or `all`
    /// (default: the config's `[bus] family`); each is asked in its own
    /// protocol at its own rates.
    #[arg(long, value_name = "FAMILY")]
    family: Option<String>,
}

/// The ids (`None`: all) and families `--ids`, `--family` and `--baud`
/// ask for, or what is wrong with them.
#[allow(clippy::type_complexity)]
fn asked(
    config: &ArmConfig,
    bauds: Option<&crate::baud::Bauds>,
    args: &ScanArgs,
) -> Result<(Option<Vec<u8>>, Vec<Protocol>), String> {
    let families = sweep::families_named(args.family.as_deref(), config.bus.family)
        .map_err(|e| format!("--family: {e}"))?;
    let ids = args.ids.as_deref().map(|t| sweep::ids_named(t, &families));
    let ids = ids.transpose().map_err(|e| match e {
        // The other family may have it: say how to ask that one.
        sweep::AskError::IdTooHigh { .. } if families.len() > 1 => {
            format!("--ids: {e}; --family feetech asks only the Feetech servos")
        }
        e => format!("--ids: {e}"),
    })?;
    bauds.map_or(Ok(()), |b| b.check_for(&families))?;
    Ok((ids, families))
}

/// Scans at the bauds of `--baud LIST|all` (the global option; default the
/// configured baud).
pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    bauds: Option<&crate::baud::Bauds>,
    args: &ScanArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let asked = asked(config, bauds, args);
    let (ids, families) = match asked {
        Ok(asked) => asked,
        Err(e) => {
            crate::say::error(&e);
            return Ok(crate::exit::Exit::BadInput.into());
        }
    };
    // Each family at its own rates: the list given, or all of them, or
    // the config's rate where the family has it.
    let plan: Vec<(Protocol, Vec<u32>)> = families
        .iter()
        .map(|&f| {
            let asked = bauds.map(|b| b.rates(f));
            (f, sweep::rates_for(f, asked.as_deref(), config.bus.baud))
        })
        .collect();
    // Ctrl-C ends the scan before the next rate, with what it found.
    let stop = crate::signals::catch()?;
    let mut connection = connect::open(config, target)?;
    let bauds: Vec<u32> = plan.iter().flat_map(|(_, r)| r.iter().copied()).collect();
    let steps = bauds.len() as u64 * ids.as_ref().map_or(1, |i| i.len() as u64);
    let bar = progress_bar(steps, json_out);
    let attempts = config.bus.retries + 1;
    let several = plan.len() > 1;
    let swept = sweep::sweep(
        &mut connection.bus,
        &plan,
        ids.as_deref(),
        attempts,
        stop,
        |step| {
            bar.set_message(step_text(step, several));
            // A step a rate when every id is asked at once, a step an id else.
            match step {
                SweepStep::Baud { .. } if ids.is_none() => bar.inc(1),
                SweepStep::Id { .. } => bar.inc(1),
                SweepStep::Baud { .. } => {}
            }
        },
    )?;
    bar.finish_and_clear();
    let code = report(
        &swept,
        &plan,
        (&families, &bauds, ids.as_deref()),
        attempts,
        json_out,
        out,
    )?;
    if swept.stopped {
        crate::say::error(
            "scan interrupted before every rate was asked; what it found so far is above",
        );
        return Ok(crate::exit::Exit::Interrupted.into());
    }
    Ok(code)
}

/// What a sweep found, said (a table, JSON, or what was not found), with
/// its warnings and errors on stderr; the exit code: a failure a script
/// must see where nothing was found or a servo could not be read (the
/// table's code for a servo missing).
fn report(
    swept: &Sweep,
    plan: &[(Protocol, Vec<u32>)],
    (families, bauds, ids): (&[Protocol], &[u32], Option<&[u8]>),
    attempts: u32,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    for (family, baud, id, n) in swept.shared_ids() {
        eprintln!(
            "warning: {n} {family} servos answer as id {id} at {baud} baud; give them ids of their own (`armctl setup`)"
        );
    }
    let found = &swept.found;
    if json_out {
        print_json(swept, out)?;
    } else if found.is_empty() {
        let text = none_found(plan, families, bauds, ids);
        writeln!(out, "{}", crate::say::with_options(&text))?;
    } else {
        print_table(found, out)?;
    }
    for u in &swept.unreadable {
        crate::say::error(&format!(
            "{} at {} baud, {} could not be read after {attempts} attempt(s): {}",
            u.family,
            u.baud,
            u.id.map_or_else(|| "a servo".to_string(), |id| format!("servo {id}")),
            u.error
        ));
    }
    Ok(ExitCode::from(
        if swept.unreadable.is_empty() && !found.is_empty() {
            crate::exit::Exit::Ok
        } else {
            crate::exit::Exit::Servo
        },
    ))
}

/// A model number's name, or the number where armctl knows no such model.
fn model_name(m: u16) -> String {
    ServoModel::ALL
        .iter()
        .find(|x| x.model_number() == m)
        .map_or_else(|| format!("model {m}"), |x| x.name().to_string())
}

/// The servos found and the replies that could not be read, one JSON line.
fn print_json(swept: &Sweep, out: &mut dyn Write) -> crate::exit::CliResult<()> {
    let list: Vec<_> = swept
        .found
        .iter()
        .map(|f| json!({"id": f.id, "model_number": f.model_number, "model": model_name(f.model_number), "firmware": f.firmware, "baud": f.baud, "family": f.family.name()}))
        .collect();
    let bad: Vec<_> = swept
        .unreadable
        .iter()
        .map(|u| json!({"family": u.family.name(), "baud": u.baud, "id": u.id, "error": u.error}))
        .collect();
    writeln!(out, "{}", json!({ "servos": list, "unreadable": bad }))?;
    Ok(())
}

/// The servos found, as a table.
fn print_table(found: &[FoundServo], out: &mut dyn Write) -> crate::exit::CliResult<()> {
    let mut t = TextTable::new(&[
        ("id", Align::Right),
        ("model", Align::Left),
        ("firmware", Align::Right),
        ("baud", Align::Right),
        ("family", Align::Left),
    ]);
    for f in found {
        t.row(vec![
            f.id.to_string(),
            model_name(f.model_number),
            f.firmware.to_string(),
            f.baud.to_string(),
            f.family.name().to_string(),
        ]);
    }
    write!(out, "{}", t.render())?;
    Ok(())
}

/// What a scan that found no servo says: where it looked, how, and what to
/// check.
fn none_found(
    plan: &[(Protocol, Vec<u32>)],
    families: &[Protocol],
    bauds: &[u32],
    ids: Option<&[u8]>,
) -> String {
    let which = if plan.len() > 1 {
        let names: Vec<&str> = families.iter().map(|f| f.name()).collect();
        format!("{} ", names.join(" or "))
    } else {
        String::new()
    };
    let rates: Vec<String> = bauds.iter().map(u32::to_string).collect();
    let how = match ids {
        None if families.iter().all(|f| f.has_broadcast_ping()) => {
            "a broadcast ping at each".to_string()
        }
        None => "every id pinged at each".to_string(),
        Some(list) => format!("ids {}", text_ids(list)),
    };
    format!(
        "no {which}servo answered at {} baud ({how}). Check that the servos have power (the \
         adapter's own supply, not only USB) and that the cable runs from the adapter's \
         TTL or RS-485 port, whichever the servos use; `armctl scan --baud all` tries \
         every rate, `--family all` both families.",
        rates.join(", ")
    )
}

/// The progress bar, hidden for JSON and off a terminal.
fn progress_bar(steps: u64, json_out: bool) -> ProgressBar {
    let bar = ProgressBar::new(steps);
    if json_out || !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("scanning {bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// A sweep's step as the progress line says it (the family named where
/// more than one is scanned).
fn step_text(step: SweepStep, several: bool) -> String {
    let whose = |family: Protocol| {
        if several {
            format!("{family}, ")
        } else {
            String::new()
        }
    };
    match step {
        SweepStep::Baud {
            family,
            baud,
            found,
        } => format!(
            "{}{baud} baud: {}, {found} found",
            whose(family),
            if family.has_broadcast_ping() {
                "broadcast ping"
            } else {
                "ping by id"
            }
        ),
        SweepStep::Id {
            family,
            baud,
            id,
            found,
        } => format!("{}{baud} baud: id {id}, {found} found", whose(family)),
    }
}

/// Ids as a short list for a message: `1..=20` for a run, else each.
fn text_ids(ids: &[u8]) -> String {
    match (ids.first(), ids.last()) {
        (Some(&a), Some(&b)) if ids.len() > 2 && usize::from(b - a) + 1 == ids.len() => {
            format!("{a}..={b}")
        }
        _ => ids.iter().map(u8::to_string).collect::<Vec<_>>().join(", "),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_print_short() {
        assert_eq!(text_ids(&[1, 2, 3, 4]), "1..=4");
        assert_eq!(text_ids(&[3, 7]), "3, 7");
        assert_eq!(text_ids(&[1, 2, 5]), "1, 2, 5");
    }
}
