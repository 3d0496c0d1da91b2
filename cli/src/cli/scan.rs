//! `armctl scan`: find servos at any baud.

use super::connect::{self, Target};
use super::table::{Align, Table};
use armctl::config::ArmConfig;
use armctl::servo::{scan, PingInfo, ServoBus, ServoModel};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;
use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct ScanArgs {
    /// Ids to try, e.g. `1-20` or `3` (default: all, by broadcast ping).
    #[arg(long, value_name = "RANGE")]
    ids: Option<String>,
}

fn parse_ids(text: Option<&str>) -> Result<Option<Vec<u8>>, String> {
    let Some(t) = text else { return Ok(None) };
    let (a, b) = t.split_once('-').unwrap_or((t, t));
    let lo: u8 = a
        .trim()
        .parse()
        .map_err(|_| format!("--ids: `{a}` is not an id"))?;
    let hi: u8 = b
        .trim()
        .parse()
        .map_err(|_| format!("--ids: `{b}` is not an id"))?;
    if lo > hi || hi > 252 {
        return Err(format!("--ids: `{t}` is not a range within 0-252"));
    }
    Ok(Some((lo..=hi).collect()))
}

/// Scans at the bauds of `--baud LIST|all` (the global option; default the
/// configured baud).
pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    bauds: Option<&super::baud::Bauds>,
    args: &ScanArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> anyhow::Result<ExitCode> {
    let bauds = bauds.map_or_else(|| vec![config.bus.baud], super::baud::Bauds::rates);
    let ids = match parse_ids(args.ids.as_deref()) {
        Ok(i) => i,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(super::exit::Exit::BadInput.into());
        }
    };
    let mut link = connect::open(config, target)?;
    let steps = bauds.len() as u64 * ids.as_ref().map_or(1, |i| i.len() as u64);
    let bar = ProgressBar::new(steps);
    if json_out || !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("scanning {bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let attempts = config.bus.retries + 1;
    let mut found: BTreeMap<(u32, u8), Vec<PingInfo>> = BTreeMap::new();
    let mut unreadable = Vec::new();
    for &baud in &bauds {
        let before = found.len();
        bar.set_message(format!("{baud} baud: broadcast ping, {before} found"));
        link.bus.set_baud(baud)?;
        // Replies still on their way from the last baud are not this one's.
        link.bus.settle()?;
        let result = match &ids {
            None => {
                let heard = scan::broadcast(&mut link.bus, attempts)?;
                bar.inc(1);
                heard
            }
            Some(list) => scan::by_id(&mut link.bus, list, attempts, |id, here| {
                bar.set_message(format!("{baud} baud: id {id}, {} found", before + here));
                bar.inc(1);
            })?,
        };
        for (id, info) in result.found {
            found.insert((baud, id), info);
        }
        unreadable.extend(result.unreadable.into_iter().map(|(id, error)| Unreadable {
            baud,
            id,
            error,
        }));
    }
    bar.finish_and_clear();
    for ((baud, id), servos) in &found {
        if servos.len() > 1 {
            eprintln!(
                "warning: {} servos answer as id {id} at {baud} baud; give them ids of their own (`armctl setup`)",
                servos.len()
            );
        }
    }
    let found: Vec<(u8, u16, u8, u32)> = found
        .into_iter()
        .flat_map(|((baud, id), servos)| {
            servos
                .into_iter()
                .map(move |p| (id, p.model, p.firmware, baud))
        })
        .collect();
    let name = |m: u16| {
        ServoModel::ALL
            .iter()
            .find(|x| x.model_number() == m)
            .map_or_else(|| format!("model {m}"), |x| x.name().to_string())
    };
    if json_out {
        let list: Vec<_> = found
            .iter()
            .map(|(id, m, fw, b)| json!({"id": id, "model_number": m, "model": name(*m), "firmware": fw, "baud": b}))
            .collect();
        let bad: Vec<_> = unreadable
            .iter()
            .map(|u| json!({"baud": u.baud, "id": u.id, "error": u.error}))
            .collect();
        writeln!(out, "{}", json!({ "servos": list, "unreadable": bad }))?;
    } else if found.is_empty() {
        writeln!(
            out,
            "no servo answered at {} baud ({}). Check that the servos have power (the \
             adapter's own supply, not only USB) and that the cable runs from the adapter's \
             TTL or RS-485 port, whichever the servos use; `armctl scan --baud all` tries \
             every rate.",
            bauds
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(", "),
            match &ids {
                None => "a broadcast ping at each".to_string(),
                Some(list) => format!("ids {}", text_ids(list)),
            }
        )?;
    } else {
        let mut t = Table::new(&[
            ("id", Align::Right),
            ("model", Align::Left),
            ("firmware", Align::Right),
            ("baud", Align::Right),
        ]);
        for (id, m, fw, b) in &found {
            t.row(vec![
                id.to_string(),
                name(*m),
                fw.to_string(),
                b.to_string(),
            ]);
        }
        write!(out, "{}", t.render())?;
    }
    for u in &unreadable {
        eprintln!(
            "error: at {} baud, {} could not be read after {attempts} attempt(s): {}",
            u.baud,
            u.id.map_or_else(|| "a servo".to_string(), |id| format!("servo {id}")),
            u.error
        );
    }
    Ok(ExitCode::from(if unreadable.is_empty() {
        super::exit::Exit::Ok
    } else {
        super::exit::Exit::Servo
    }))
}

/// A servo that answered but whose reply stayed garbled.
struct Unreadable {
    baud: u32,
    /// Its id, when it was asked by id (a broadcast reply that is garbled
    /// names no one).
    id: Option<u8>,
    error: String,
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
    fn ids_parse() {
        assert_eq!(parse_ids(Some("3-5")), Ok(Some(vec![3, 4, 5])));
        assert_eq!(parse_ids(Some("7")), Ok(Some(vec![7])));
        assert!(parse_ids(Some("9-2")).is_err());
        assert!(parse_ids(Some("1-300")).is_err());
    }

    #[test]
    fn ids_print_short() {
        assert_eq!(text_ids(&[1, 2, 3, 4]), "1..=4");
        assert_eq!(text_ids(&[3, 7]), "3, 7");
        assert_eq!(text_ids(&[1, 2, 5]), "1, 2, 5");
    }
}
