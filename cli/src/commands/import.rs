//! `armctl import urdf`: a URDF's chain as a config file.

use crate::exit::BadInput;
use armctl::config::ArmConfig;
use armctl::import::{config_text, urdf};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// What can be imported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ImportFormat {
    /// A URDF file (ROS's Unified Robot Description Format).
    Urdf,
}

#[derive(Debug, clap::Args)]
pub(crate) struct ImportArgs {
    /// The format.
    format: ImportFormat,

    /// The file.
    #[arg(value_name = "FILE")]
    file: PathBuf,

    /// The chain's last link: its frame is the tool (default: the leaf
    /// below the most movable joints).
    #[arg(long, value_name = "LINK")]
    tip: Option<String>,

    /// The chain's first link: the config's base frame (default: the root).
    #[arg(long, value_name = "LINK")]
    base: Option<String>,

    /// Write the config to this file (atomically) instead of stdout.
    #[arg(short, long, value_name = "OUT.toml")]
    pub(crate) output: Option<PathBuf>,

    /// Overwrite OUT.toml if it exists.
    #[arg(long)]
    force: bool,
}

/// Imports, checks the config it makes as `check` would, and writes it.
pub(crate) fn run(
    args: &ImportArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let ImportFormat::Urdf = args.format;
    if let Some(o) = &args.output {
        if o.exists() && !args.force {
            return Err(BadInput(format!(
                "{} exists; give --force to overwrite it (nothing was written)",
                o.display()
            ))
            .into());
        }
        armctl::files::check_writable(o).map_err(|e| {
            BadInput(format!(
                "{}: cannot write there: {e}; nothing was written",
                o.display()
            ))
        })?;
    }
    let text = std::fs::read_to_string(&args.file)
        .map_err(|e| BadInput(format!("{}: cannot read it: {e}", args.file.display())))?;
    let arm = urdf::import(&text, args.base.as_deref(), args.tip.as_deref())
        .map_err(|e| BadInput(format!("{}: {e}; nothing was written", args.file.display())))?;
    let config = config_text(&arm, &source_name(&args.file));
    // The config must be one `check` accepts: anything else is armctl's
    // fault, and is not written.
    let target = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("imported.toml"));
    ArmConfig::from_toml(&config, &target)
        .map_err(|e| anyhow::anyhow!("the imported config does not check: {e}"))?;
    match &args.output {
        Some(o) => {
            armctl::files::write_atomically(o, config.as_bytes())
                .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", o.display()))?;
            let mut stderr = std::io::stderr();
            let text = crate::report::text_sink(json_out, out, &mut stderr);
            writeln!(
                text,
                "{}: {} joints from `{}` to `{}` ({}), written to {}",
                args.file.display(),
                arm.joints.len(),
                arm.base_link,
                arm.tip_link,
                arm.joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                o.display()
            )?;
        }
        None => write!(out, "{config}")?,
    }
    Ok(ExitCode::SUCCESS)
}

/// The file's name as the config's header gives it.
fn source_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}
