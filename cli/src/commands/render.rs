//! `armctl render` and the `--svg FILE` option of the moving commands.

use crate::parse;
use armctl::config::ArmConfig;
use armctl::ik::{admit_any, Goal, Options, SolverKind};
use armctl::render::{render_svg, Scene};
use armctl::skeleton::JointAngles;
use glam::DVec3;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct RenderArgs {
    /// `NAME=DEG` for DOFs to pose (the others at home).
    #[arg(value_name = "NAME=DEG", allow_negative_numbers = true)]
    angles: Vec<String>,

    /// A target `X Y Z` to mark; with no angles given, the pose is solved to reach it.
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_negative_numbers = true)]
    target: Option<Vec<f64>>,

    /// Write the SVG here (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    pub(crate) output: Option<PathBuf>,
}

/// Writes the picture of `start` → `end` to `path`.
pub(crate) fn write_svg(
    config: &ArmConfig,
    path: &Path,
    start: Option<&JointAngles>,
    end: &JointAngles,
    target: Option<DVec3>,
    title: String,
) -> crate::exit::CliResult<()> {
    let chain = config.chain()?;
    let svg = render_svg(&Scene {
        skeleton: &config.skeleton,
        chain: &chain,
        end,
        start,
        target,
        title,
        workspace: (!config.workspace.is_empty()).then_some(&config.workspace),
    });
    armctl::files::write_atomically(path, svg.as_bytes())
        .map_err(|e| anyhow::anyhow!("{}: cannot write the SVG: {e}", path.display()).into())
}

pub(crate) fn run(
    config: &ArmConfig,
    args: &RenderArgs,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let home = config.skeleton.home_angles();
    let target = match &args.target {
        Some(t) if t.iter().all(|v| v.is_finite()) => Some(DVec3::new(t[0], t[1], t[2])),
        Some(t) => {
            crate::say::error(&format!("--target: {t:?} is not three finite numbers"));
            return Ok(crate::exit::Exit::BadInput.into());
        }
        None => None,
    };
    let mut pose = home.clone();
    for a in &args.angles {
        if let Err(e) = parse::assignment(&config.skeleton, &mut pose, a) {
            crate::say::error(&e.to_string());
            return Ok(crate::exit::Exit::BadInput.into());
        }
    }
    let mut title = format!("{}: home (grey) and pose (black)", config.name);
    if let (Some(t), true) = (target, args.angles.is_empty()) {
        let chain = config.chain()?;
        let sol = SolverKind::Improved.build().solve(
            &chain,
            Goal::Reach(t),
            &home,
            &Options::default(),
            &admit_any,
        )?;
        title = format!(
            "{}: reach ({:.3}, {:.3}, {:.3}) m — {} ({:.3} mm), JTmpRoot {}",
            config.name,
            t.x,
            t.y,
            t.z,
            if sol.reached {
                "reached"
            } else {
                "not reached"
            },
            sol.error_m * 1e3,
            config.skeleton.joint(sol.tmp_root).name
        );
        pose = sol.angles;
    }
    match &args.output {
        Some(path) => write_svg(config, path, Some(&home), &pose, target, title)?,
        None => {
            let chain = config.chain()?;
            let svg = render_svg(&Scene {
                skeleton: &config.skeleton,
                chain: &chain,
                end: &pose,
                start: Some(&home),
                target,
                title,
                workspace: (!config.workspace.is_empty()).then_some(&config.workspace),
            });
            out.write_all(svg.as_bytes())?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
