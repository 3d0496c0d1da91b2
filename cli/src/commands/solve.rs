//! `armctl solve`: inverse kinematics for one target or a stream of them.

use crate::exit::Outcome;
use crate::parse::{self, fmt_deg};
use crate::report::{self, SolveOut};
use crate::stream::Lines;
use crate::text_table::{Align, TextTable};
use armctl::config::ArmConfig;
use armctl::ik::{Options, Orientation, Solution, SolverKind};
use armctl::motion::Planner;
use armctl::skeleton::JointAngles;
use armctl::units::{m_to_mm, mm_to_m, rad_to_deg};
use clap::ValueEnum;
use glam::DVec3;
use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

/// Where each solve starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum From {
    /// The home pose.
    Home,
    /// The previous answer (streams); the home pose for the first target.
    Previous,
}

#[derive(Debug, clap::Args)]
pub(crate) struct SolveArgs {
    /// The target `X Y Z`, metres in the base frame, or `-` to read `x y z`
    /// lines from stdin.
    #[arg(value_name = "X Y Z|-", num_args = 1..=3, allow_negative_numbers = true, required = true)]
    target: Vec<String>,

    /// The solver.
    #[arg(long, default_value = "improved", value_parser = parse_solver)]
    solver: SolverKind,

    /// Aim the effector's pointing axis through the target instead of reaching it.
    #[arg(long)]
    aim: bool,

    /// Tolerance, millimetres (for --aim: how far the ray may miss the target).
    #[arg(long, value_name = "T")]
    tolerance_mm: Option<f64>,

    /// Most CCD passes per attempt.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    max_passes: Option<u32>,

    /// Start pose: home, or the previous answer (default: home for one target,
    /// previous for a stream).
    #[arg(long, value_enum)]
    from: Option<From>,

    /// The paper's algorithm alone: no least-squares polish, no restarts.
    #[arg(long)]
    pure: bool,

    /// End the chain at this joint instead of the config's effector.
    #[arg(long, value_name = "JOINT")]
    effector: Option<String>,

    /// Also draw the start and the solution (front, side, top) to this SVG file.
    #[arg(long, value_name = "FILE")]
    svg: Option<std::path::PathBuf>,

    /// The orientation of a pose goal.
    #[command(flatten)]
    pose: crate::orientation::OrientationArgs,
}

fn parse_solver(s: &str) -> Result<SolverKind, String> {
    s.parse()
}

/// One solved target, ready to print.
struct Solved {
    target: DVec3,
    solution: Solution,
    micros: f64,
    /// The goal's kind, as the output names it.
    goal_name: &'static str,
}

struct Context<'a> {
    config: &'a ArmConfig,
    /// The library's safe solve: the target checked, the answer kept out
    /// of the zones.
    planner: Planner<'a>,
    goal_aim: bool,
    /// A pose goal's orientation (`--quat`, `--rpy`, `--axis`).
    orientation: Option<Orientation>,
}

impl Context<'_> {
    fn solve(&mut self, target: DVec3, start: &JointAngles) -> crate::exit::CliResult<Solved> {
        self.solve_with(target, self.orientation, start)
    }

    /// As [`Context::solve`], with this line's orientation.
    fn solve_with(
        &mut self,
        target: DVec3,
        orientation: Option<Orientation>,
        start: &JointAngles,
    ) -> crate::exit::CliResult<Solved> {
        let goal = crate::orientation::goal(target, self.goal_aim, orientation);
        let t0 = Instant::now();
        let solution = self
            .planner
            .plan(goal, start)
            .map_err(crate::refusals::move_error)?;
        let micros = t0.elapsed().as_secs_f64() * 1e6;
        Ok(Solved {
            target,
            solution,
            micros,
            goal_name: crate::orientation::goal_name(orientation, self.goal_aim),
        })
    }

    fn solver_name(&self) -> &'static str {
        self.planner.solver().name()
    }

    fn json(&self, s: &Solved, line: Option<usize>) -> SolveOut {
        let mut o = SolveOut::new(
            self.config,
            s.target,
            self.goal_aim,
            self.solver_name(),
            &s.solution,
            s.micros,
            line,
        );
        o.goal = s.goal_name;
        o
    }

    fn print_one(&self, s: &Solved, out: &mut dyn Write) -> std::io::Result<()> {
        let sk = &self.config.skeleton;
        let sol = &s.solution;
        let t = s.target;
        writeln!(
            out,
            "target    x {:.4}  y {:.4}  z {:.4}  m  ({}, {})",
            t.x,
            t.y,
            t.z,
            s.goal_name,
            self.solver_name()
        )?;
        let aim = sol
            .aim_error_rad
            .or(sol.orientation_error_rad)
            .map_or_else(String::new, |a| format!("  ({:.3}°)", rad_to_deg(a)));
        writeln!(out,
            "reached   {}  error {:.4} mm{aim}  passes {}  polish {}  restarts {}  JTmpRoot {}  {:.0} µs",
            match (sol.reached, sol.orientation_error_rad.is_some() && sol.position_met) {
                (true, _) => "yes",
                (false, true) => "no (the point met, not the orientation)",
                (false, false) => "no",
            },
            m_to_mm(sol.error_m),
            sol.passes,
            sol.polish_iterations,
            sol.restarts,
            sk.joint(sol.tmp_root).name,
            s.micros
        )?;
        writeln!(out)?;
        let mut table = TextTable::new(&[
            ("DOF", Align::Left),
            ("angle°", Align::Right),
            ("min°", Align::Right),
            ("max°", Align::Right),
            ("", Align::Left),
        ]);
        for (i, (d, &a)) in sk.dofs().iter().zip(sol.angles.angles_rad()).enumerate() {
            let flag = if sol.at_limit.iter().any(|x| x.0 == i) {
                "at limit"
            } else {
                ""
            };
            table.row(vec![
                d.name.clone(),
                format!("{:.3}", rad_to_deg(a)),
                fmt_deg(rad_to_deg(d.limits.min_rad)),
                fmt_deg(rad_to_deg(d.limits.max_rad)),
                flag.to_string(),
            ]);
        }
        write!(out, "{}", table.render())
    }
}

/// The stream table's columns and fixed widths (streams print row by row).
const STREAM_COLUMNS: [(&str, Align, usize); 9] = [
    ("line", Align::Right, 5),
    ("x", Align::Right, 8),
    ("y", Align::Right, 8),
    ("z", Align::Right, 8),
    ("reached", Align::Left, 7),
    ("error_mm", Align::Right, 10),
    ("passes", Align::Right, 6),
    ("JTmpRoot", Align::Left, 10),
    ("µs", Align::Right, 7),
];

fn stream_table(ctx: &Context<'_>) -> (TextTable, Vec<usize>) {
    let mut cols: Vec<(&str, Align)> = STREAM_COLUMNS.iter().map(|c| (c.0, c.1)).collect();
    let mut widths: Vec<usize> = STREAM_COLUMNS.iter().map(|c| c.2).collect();
    for d in ctx.config.skeleton.dofs() {
        if d.movable {
            cols.push((d.name.as_str(), Align::Right));
            widths.push(d.name.chars().count().max(8));
        }
    }
    (TextTable::new(&cols), widths)
}

fn stream_row(ctx: &Context<'_>, s: &Solved, n: usize) -> Vec<String> {
    let sol = &s.solution;
    let mut cells = vec![
        n.to_string(),
        format!("{:.4}", s.target.x),
        format!("{:.4}", s.target.y),
        format!("{:.4}", s.target.z),
        if sol.reached { "yes" } else { "no" }.to_string(),
        format!("{:.4}", m_to_mm(sol.error_m)),
        sol.passes.to_string(),
        ctx.config.skeleton.joint(sol.tmp_root).name.clone(),
        format!("{:.0}", s.micros),
    ];
    for (d, &a) in ctx
        .config
        .skeleton
        .dofs()
        .iter()
        .zip(sol.angles.angles_rad())
    {
        if d.movable {
            cells.push(format!("{:.3}", rad_to_deg(a)));
        }
    }
    cells
}

pub(crate) fn run(
    config: &ArmConfig,
    args: &SolveArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let mut ctx = match context_of(config, args)? {
        Ok(ctx) => ctx,
        Err(msg) => {
            crate::say::error(&msg);
            return Ok(Outcome {
                bad_input: true,
                ..Outcome::default()
            }
            .code());
        }
    };
    let stream = args.target.len() == 1 && args.target[0] == "-";
    if stream {
        solve_stream(&mut ctx, args, json_out, out)
    } else {
        solve_one(&mut ctx, args, json_out, out)
    }
}

/// The options checked and the planner made, or what is wrong with them
/// (bad input: nothing was solved).
fn context_of<'a>(
    config: &'a ArmConfig,
    args: &SolveArgs,
) -> crate::exit::CliResult<Result<Context<'a>, String>> {
    let effector = match &args.effector {
        None => config.ik.effector,
        Some(name) => match config.skeleton.find_joint(name) {
            Some(j) => j,
            None => return Ok(Err(format!("--effector: no joint is named `{name}`"))),
        },
    };
    let tolerance_m = match args.tolerance_mm {
        None => config.ik.tolerance_m,
        Some(t) if t.is_finite() && t > 0.0 => mm_to_m(t),
        Some(t) => {
            return Ok(Err(format!(
                "--tolerance-mm must be finite and > 0, got {t}"
            )))
        }
    };
    if args.aim && args.pose.given() {
        return Ok(Err(
            "--aim points at a target; --quat, --rpy and --axis are for reaching it".into(),
        ));
    }
    if args.svg.is_some() && args.target.len() == 1 && args.target[0] == "-" {
        return Ok(Err(
            "--svg draws one target; a stream (`-`) has many: give the target on the command line; nothing was solved"
                .into(),
        ));
    }
    let orientation = match args.pose.orientation() {
        Ok(o) => o,
        Err(e) => return Ok(Err(format!("{e}; nothing was solved"))),
    };
    let tolerance_rad = match args.pose.tolerance_rad() {
        Ok(t) => t,
        Err(e) => return Ok(Err(e)),
    };
    let chain = config.chain_to(effector)?;
    let planner = Planner::on_chain(config, chain)
        .with_solver(args.solver)
        .with_options(Options {
            tolerance_m,
            tolerance_rad,
            max_passes: args.max_passes.unwrap_or(config.ik.max_passes),
            extensions: !args.pure,
        });
    Ok(Ok(Context {
        orientation,
        config,
        planner,
        goal_aim: args.aim,
    }))
}

/// One target from the command line, from home; drawn with `--svg`.
fn solve_one(
    ctx: &mut Context<'_>,
    args: &SolveArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let config = ctx.config;
    let home = config.skeleton.home_angles();
    let target = match parse::target(&args.target.join(" ")) {
        Ok(t) => t,
        Err(e) => {
            crate::say::error(&e);
            return Ok(Outcome {
                bad_input: true,
                ..Outcome::default()
            }
            .code());
        }
    };
    let solved = ctx.solve(target, &home)?;
    if let Some(path) = &args.svg {
        let title = format!(
            "{}: {} ({:.3}, {:.3}, {:.3}) m",
            config.name,
            if args.aim { "aim at" } else { "reach" },
            target.x,
            target.y,
            target.z
        );
        super::render::write_svg(
            config,
            path,
            Some(&home),
            &solved.solution.angles,
            Some(target),
            title,
        )?;
    }
    if json_out {
        report::json_line(out, &ctx.json(&solved, None))?;
    } else {
        ctx.print_one(&solved, out)?;
    }
    Ok(Outcome {
        bad_input: false,
        not_reached: !solved.solution.reached,
        ..Outcome::default()
    }
    .code())
}

/// Targets from stdin, a line each, each solved from the last answer (or
/// home, `--from home`).
fn solve_stream(
    ctx: &mut Context<'_>,
    args: &SolveArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let from = args.from.unwrap_or(From::Previous);
    let home = ctx.config.skeleton.home_angles();
    let mut outcome = Outcome::default();
    let mut start = home.clone();
    let (table, widths) = stream_table(ctx);
    if !json_out {
        writeln!(out, "{}", table.header_with(&widths))?;
    }
    let lines = crate::input::stdin_lines();
    let lines_of = Lines {
        aim_refusal: ctx
            .goal_aim
            .then_some("--aim points at a target; an orientation is for reaching it"),
        bad_line_note: "",
        json_out,
    };
    // Buffered: written out when no line waits (see `next_flushing`).
    let mut out = std::io::BufWriter::new(out);
    let out: &mut dyn Write = &mut out;
    while let Some(line) = crate::input::next_flushing(&lines, out)? {
        let n = line.number;
        let solved = lines_of.each(line, &mut outcome, out, |goal| {
            let orientation = goal.orientation.or(ctx.orientation);
            ctx.solve_with(goal.position, orientation, &start)
        })?;
        if let Some(solved) = solved {
            outcome.not_reached |= !solved.solution.reached;
            if json_out {
                report::json_line(out, &ctx.json(&solved, Some(n)))?;
            } else {
                writeln!(
                    out,
                    "{}",
                    table.row_with(&stream_row(ctx, &solved, n), &widths)
                )?;
            }
            if from == From::Previous {
                start = solved.solution.angles;
            }
        }
    }
    Ok(outcome.code())
}
