//! The calibration file as a command reads and writes it: a LeRobot
//! calibration imported (what changes said first), the file shown, the
//! measured limits written into the config.

use super::{probe, save};
use crate::connect::Target;
use crate::exit;
use crate::parse::fmt_deg;
use crate::text_table::{Align, TextTable};
use armctl::config::ArmConfig;
use armctl::units::rad_to_deg;
use std::io::Write;
use std::process::ExitCode;

pub(super) fn write_limits(
    config: &ArmConfig,
    target: &Target,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let (_sim, mut arm) = probe(config, target)?;
    let written = arm.write_position_limits()?;
    if json_out {
        let limits: Vec<_> = written
            .iter()
            .map(|(s, (lo, hi))| crate::report::LimitsOut {
                dof: s.dof_name.clone(),
                id: s.spec.id,
                min_ticks: *lo,
                max_ticks: *hi,
            })
            .collect();
        crate::report::json_line(out, &serde_json::json!({ "limits": limits }))?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut t = TextTable::new(&[
        ("DOF", Align::Left),
        ("servo", Align::Right),
        ("min ticks", Align::Right),
        ("max ticks", Align::Right),
    ]);
    for (s, (lo, hi)) in &written {
        t.row(vec![
            s.dof_name.clone(),
            s.spec.id.to_string(),
            lo.to_string(),
            hi.to_string(),
        ]);
    }
    write!(out, "{}", t.render())?;
    writeln!(
        out,
        "Min/Max Position Limit written (torque is off) and read back"
    )?;
    Ok(ExitCode::SUCCESS)
}

/// `calibrate import FILE`: LeRobot's calibration, checked against the
/// config (every motor by its name, its id, its range a position range of
/// the servo) and the limits it gives, before anything is written.
pub(super) fn import(
    config: &ArmConfig,
    file: &std::path::Path,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let got = match config.import_lerobot_calibration(file) {
        Ok(got) => got,
        Err(e) => {
            crate::say::error(&e.to_string());
            return Ok(exit::Exit::BadInput.into());
        }
    };
    let t = imported_table(&got.entries);
    write!(out, "{}", t.render())?;
    for (motor, why) in &got.left_out {
        writeln!(out, "{motor}: not imported ({why})")?;
    }
    for dof in &got.missing {
        writeln!(
            out,
            "{dof}: not in the file; the config's own zero and direction (uncalibrated)"
        )?;
    }
    for line in &got.changes {
        writeln!(out, "{line}")?;
    }
    if !got.changes_the_file {
        writeln!(out, "{} is left as it was", got.calibration.path.display())?;
        return Ok(ExitCode::SUCCESS);
    }
    save(&got.calibration, out)?;
    writeln!(
        out,
        "The Homing Offsets are written at the next connect (torque off); `armctl calibrate write-limits` writes the ranges as Min/Max Position Limit."
    )?;
    Ok(ExitCode::SUCCESS)
}

/// The imported entries as a table.
fn imported_table(entries: &[armctl::calibration::Entry]) -> TextTable {
    let mut t = TextTable::new(&[
        ("DOF", Align::Left),
        ("servo", Align::Right),
        ("Homing Offset", Align::Right),
        ("range (ticks)", Align::Right),
        ("zero offset", Align::Right),
        ("direction", Align::Left),
    ]);
    for e in entries {
        let (lo, hi) = e.range_ticks.unwrap_or((0, 0));
        t.row(vec![
            e.dof.clone(),
            e.id.to_string(),
            e.homing_offset_ticks.to_string(),
            format!("{lo}..{hi}"),
            e.zero_offset_ticks.to_string(),
            e.direction.name().to_string(),
        ]);
    }
    t
}

pub(super) fn show(config: &ArmConfig, out: &mut dyn Write) -> crate::exit::CliResult<ExitCode> {
    let Some(cal) = &config.calibration else {
        writeln!(
            out,
            "no calibration yet (it would be {}); run `armctl calibrate zero`",
            config.calibration_path.display()
        )?;
        return Ok(ExitCode::SUCCESS);
    };
    writeln!(out, "{}", cal.path.display())?;
    let mut t = TextTable::new(&[
        ("DOF", Align::Left),
        ("servo", Align::Right),
        ("model", Align::Left),
        ("zero offset", Align::Right),
        ("direction", Align::Left),
        ("range ticks", Align::Right),
        ("limits°", Align::Right),
    ]);
    for e in &cal.entries {
        let limits = config
            .skeleton
            .find_dof(&e.dof)
            .map(|d| config.skeleton.dof(d).limits);
        t.row(vec![
            e.dof.clone(),
            e.id.to_string(),
            e.model.clone(),
            e.zero_offset_ticks.to_string(),
            e.direction.name().to_string(),
            e.range_ticks
                .map_or_else(|| "—".to_string(), |(a, b)| format!("{a}..{b}")),
            limits.map_or_else(String::new, |l| {
                format!(
                    "{}..{}",
                    fmt_deg(rad_to_deg(l.min_rad)),
                    fmt_deg(rad_to_deg(l.max_rad))
                )
            }),
        ]);
    }
    write!(out, "{}", t.render())?;
    Ok(ExitCode::SUCCESS)
}
