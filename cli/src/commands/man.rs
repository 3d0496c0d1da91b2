//! `armctl man`: the manual pages, generated from the command line's own
//! definitions: `armctl(1)` and one page per subcommand (`armctl-reach(1)`,
//! `armctl-calibrate-zero(1)`, …), the pages the main one refers to.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct ManArgs {
    /// The subcommand whose page to print (`reach`, or `calibrate zero`);
    /// none: the main page.
    #[arg(value_name = "SUBCOMMAND")]
    subcommand: Vec<String>,

    /// Write every page (armctl.1, armctl-reach.1, …) into this folder
    /// instead, each atomically, and list them on stderr.
    #[arg(long, value_name = "DIR", conflicts_with = "subcommand")]
    dir: Option<PathBuf>,
}

/// Every page: (file name without `.1`, the command it documents), the
/// main page first, subcommands depth first, each named for its path
/// (`armctl-calibrate-zero`) as the pages refer to one another.
fn pages(root: clap::Command) -> Vec<(String, clap::Command)> {
    let mut root = root;
    root.build();
    let mut out = Vec::new();
    collect("armctl".to_string(), root, &mut out);
    out
}

fn collect(name: String, cmd: clap::Command, out: &mut Vec<(String, clap::Command)>) {
    // `help` included: the pages list it, so it has one too.
    let subs: Vec<clap::Command> = cmd.get_subcommands().cloned().collect();
    let page = cmd
        .display_name(name.clone())
        .version(env!("CARGO_PKG_VERSION"));
    out.push((name.clone(), page));
    for sub in subs {
        let sub_name = format!("{name}-{}", sub.get_name());
        collect(sub_name, sub, out);
    }
}

fn render(cmd: clap::Command) -> std::io::Result<Vec<u8>> {
    let mut buf = Vec::new();
    clap_mangen::Man::new(cmd).render(&mut buf)?;
    Ok(buf)
}

/// Writes every page into `dir`.
fn write_all(root: clap::Command, dir: &Path) -> crate::exit::CliResult<ExitCode> {
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("{}: cannot make the folder: {e}", dir.display()))?;
    for (name, cmd) in pages(root) {
        let path = dir.join(format!("{name}.1"));
        armctl::files::write_atomically(&path, &render(cmd)?)
            .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?;
        eprintln!("armctl: wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn run(
    root: clap::Command,
    args: &ManArgs,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    if let Some(dir) = &args.dir {
        return write_all(root, dir);
    }
    let wanted = std::iter::once("armctl".to_string())
        .chain(args.subcommand.iter().cloned())
        .collect::<Vec<_>>()
        .join("-");
    match pages(root).into_iter().find(|(name, _)| *name == wanted) {
        Some((_, cmd)) => {
            out.write_all(&render(cmd)?)?;
            Ok(ExitCode::SUCCESS)
        }
        None => {
            crate::say::error(&format!(
                "no subcommand `{}`; `armctl --help` lists them",
                args.subcommand.join(" ")
            ));
            Ok(crate::exit::Exit::BadInput.into())
        }
    }
}
