//! `armctl export`: the configured arm for other tools (`urdf`), or
//! recordings as a dataset to learn from (`lerobot`).

use crate::exit::BadInput;
use armctl::config::ArmConfig;
use armctl::record::dataset::{ActionSource, Dataset, Take};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Export formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ExportFormat {
    /// The Unified Robot Description Format (ROS, MoveIt, PyBullet, …).
    Urdf,
    /// Recordings as one LeRobot dataset (format v3.0), an episode each.
    Lerobot,
}

/// The frame rate of a LeRobot dataset unless `--fps` says.
const DEFAULT_FPS: u32 = 30;

/// The task of every episode unless `--task` says.
const DEFAULT_TASK: &str = "armctl recording";

#[derive(Debug, clap::Args)]
pub(crate) struct ExportArgs {
    /// The format.
    pub(crate) format: ExportFormat,

    /// The recordings (lerobot): FILE.mcap (the arm's /joint_states, and a
    /// leader's /leader/joint_states when it was teleoperated) or FILE.csv.
    #[arg(value_name = "REC")]
    recordings: Vec<PathBuf>,

    /// Write to this file (urdf, atomically; else stdout) or folder
    /// (lerobot, which must not exist or be empty).
    #[arg(short, long, value_name = "PATH")]
    pub(crate) output: Option<PathBuf>,

    /// Frames per second of the dataset (lerobot; default 30): the
    /// recordings are resampled to it.
    #[arg(long, value_name = "HZ")]
    fps: Option<u32>,

    /// What the episodes show, LeRobot's task text (lerobot; default
    /// "armctl recording").
    #[arg(long, value_name = "TEXT")]
    task: Option<String>,

    /// The dataset's robot_type (lerobot), e.g. so101_follower.
    #[arg(long, value_name = "NAME")]
    robot_type: Option<String>,
}

impl ExportArgs {
    /// Whether it needs the arm's config (urdf does; a dataset is made of
    /// recordings alone).
    pub(crate) fn needs_config(&self) -> bool {
        self.format == ExportFormat::Urdf
    }
}

/// `armctl export urdf`.
pub(crate) fn urdf(
    config: &ArmConfig,
    args: &ExportArgs,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    if let Some(extra) = args.recordings.first() {
        return Err(BadInput(format!(
            "`armctl export urdf` exports the configured arm and takes no file ({} was given); nothing was written",
            extra.display()
        ))
        .into());
    }
    if args.fps.is_some() || args.task.is_some() || args.robot_type.is_some() {
        return Err(BadInput(
            "--fps, --task and --robot-type are for `armctl export lerobot`; nothing was written"
                .to_string(),
        )
        .into());
    }
    let text = armctl::export::urdf(config);
    match &args.output {
        Some(path) => {
            armctl::files::write_atomically(path, text.as_bytes())
                .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?;
            eprintln!("armctl: wrote {}", path.display());
        }
        None => out.write_all(text.as_bytes())?,
    }
    Ok(ExitCode::SUCCESS)
}

/// `armctl export lerobot`: every recording read and checked, resampled,
/// and written as one dataset, or nothing written.
pub(crate) fn lerobot(
    args: &ExportArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    const NOT_DONE: &str = "nothing was written";
    let Some(dir) = &args.output else {
        return Err(BadInput(format!(
            "`armctl export lerobot` writes a folder: give it with -o DIR; {NOT_DONE}"
        ))
        .into());
    };
    if args.recordings.is_empty() {
        return Err(BadInput(format!(
            "`armctl export lerobot` needs one recording or more (REC.mcap…); {NOT_DONE}"
        ))
        .into());
    }
    let fps = args.fps.unwrap_or(DEFAULT_FPS);
    let task = args.task.as_deref().unwrap_or(DEFAULT_TASK);
    if task.trim().is_empty() {
        return Err(BadInput(format!("--task must say something; {NOT_DONE}")).into());
    }
    let reads = read_all(&args.recordings, NOT_DONE)?;
    let takes: Vec<Take<'_>> = reads
        .iter()
        .map(|(source, read)| Take {
            source,
            state: &read.recording,
            leader: read.leader.as_ref(),
            task,
        })
        .collect();
    let dataset = Dataset::build(&takes, fps).map_err(|e| BadInput(format!("{e}; {NOT_DONE}")))?;
    let written = armctl::record::lerobot::write(&dataset, dir, args.robot_type.as_deref())
        .map_err(|e| match e {
            armctl::record::lerobot::LerobotError::Exists(_)
            | armctl::record::lerobot::LerobotError::Partial(_) => {
                crate::exit::CliError::from(BadInput(e.to_string()))
            }
            other => anyhow::anyhow!("{other}").into(),
        })?;
    let action = match dataset.action_source {
        ActionSource::Leader => "leader",
        ActionSource::NextState => "next_state",
    };
    eprintln!(
        "armctl: wrote {}: {} episode{}, {} frames at {fps} fps; action: {}",
        dir.display(),
        dataset.episodes.len(),
        if dataset.episodes.len() == 1 { "" } else { "s" },
        dataset.frames(),
        match dataset.action_source {
            ActionSource::Leader => "the leader's joints",
            ActionSource::NextState => "the arm's joints a frame later (no leader was recorded)",
        }
    );
    if json_out {
        crate::report::json_line(
            out,
            &crate::report::DatasetOut {
                written: dir.display().to_string(),
                episodes: dataset.episodes.len(),
                frames: dataset.frames(),
                fps,
                action,
                files: written.files.iter().map(|f| path_text(f)).collect(),
            },
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A relative path with `/` between its parts, whatever the platform.
fn path_text(path: &Path) -> String {
    path.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

/// Every recording read whole, with its name; one cut short is said and
/// taken as far as it goes.
fn read_all(
    paths: &[std::path::PathBuf],
    not_done: &str,
) -> crate::exit::CliResult<Vec<(String, crate::recording::Read)>> {
    let mut reads = Vec::with_capacity(paths.len());
    for path in paths {
        let read = crate::recording::read(path, not_done)?;
        if let Some(cut) = &read.cut_short {
            eprintln!(
                "warning: {} ends early ({cut}); its episode ends there",
                path.display()
            );
        }
        reads.push((path.display().to_string(), read));
    }
    Ok(reads)
}
