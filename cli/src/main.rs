//! The `armctl` command line: parses, calls the library, prints.
//!
//! `main → run() → ExitCode`: clap's options become checked values before
//! any work; each command is a file of `commands/`, the helpers they share
//! lie beside this one; errors are printed once, here, as `error: …`.

mod baud;
mod commands;
mod connect;
mod exit;
mod input;
mod orientation;
mod parse;
mod recording;
mod refusals;
mod report;
mod say;
mod signals;
mod stream;
mod text;
mod text_table;
mod trace;
mod waiting;

use commands::{
    calibrate, check, export, fk, grip, import, man, panel, ports, pose, reach, record, render,
    replay, scan, serve, servo_tools, servos, setup, sim, solve, teleop,
};

use armctl::config::ArmConfig;

/// The config the command line uses without `-c`: the desk arm's, relative
/// to the working directory.
pub(crate) const DEFAULT_CONFIG: &str = "config/arm.toml";
use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Controller for robotic arms built from serial-bus servos: Dynamixel (Protocol 2.0, X series) and Feetech STS (the SO-100/SO-101's STS3215).
///
/// Models the arm as the skeleton of Li, Yang and Li (2003) — joints of one
/// to three rotational DOF joined by rigid bones — and solves inverse
/// kinematics with their improved CCD. Targets are metres in the arm's base
/// frame (x forward, y left, z up).
#[derive(Debug, Parser)]
#[command(name = "armctl", version, after_help = exit::help())]
pub(crate) struct Cli {
    /// The arm's config file.
    #[arg(short, long, global = true, value_name = "PATH", default_value = DEFAULT_CONFIG)]
    config: PathBuf,

    /// Print JSON on stdout (one object per result); messages go to stderr.
    #[arg(long, global = true)]
    json: bool,

    /// The serial port (overrides the config's `[bus] port`).
    #[arg(long, global = true, value_name = "PATH")]
    port: Option<PathBuf>,

    /// The baud rate (overrides the config's `[bus] baud`); for `scan`, a
    /// comma-separated list or `all`.
    #[arg(long, global = true, value_name = "N")]
    baud: Option<String>,

    /// Use the in-process simulated chain built from the config, whatever
    /// the config's `[bus]` says. It remembers its state between commands
    /// (per config, under ~/.local/state/armctl), as a real arm would.
    #[arg(long, global = true)]
    dry_run: bool,

    /// On the simulated bus: start a new chain (every servo at home, as
    /// `armctl setup` leaves it) instead of the remembered one.
    #[arg(long, global = true)]
    fresh: bool,

    /// Say what is being done on the bus.
    #[arg(short, long, global = true)]
    verbose: bool,

    /// Print every packet sent and received (stderr).
    #[arg(long, global = true)]
    trace: bool,

    /// Keep the CPUs quick to wake while the bus is open (or `sim` serves),
    /// for the fastest control cycles: holds a 0 µs wake-up latency request on
    /// /dev/cpu_dma_latency, as real-time controllers do (costs power;
    /// needs write access to that device). `[bus] low_latency = true` in
    /// the config does the same.
    #[arg(long, global = true)]
    low_latency: bool,

    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Validate the config and print the chain: joints, DOFs, bone lengths, reach.
    #[command(
        after_help = "Example:\n  armctl check\n  armctl -c config/humanoid.toml check --json"
    )]
    Check,
    /// Forward kinematics: where the end effector is for given angles.
    #[command(
        after_help = "Examples:\n  armctl fk shoulder_pitch=30 elbow_flex=45\n  \
                            echo '{\"elbow_flex\": 60}' | armctl fk - --json\n\n\
                            A DOF not named stays at its home angle; an angle outside its limits is an error."
    )]
    Fk(fk::FkArgs),
    /// Inverse kinematics: angles that bring the end effector to a target.
    #[command(
        after_help = "Examples:\n  armctl solve 0.25 0.1 0.2\n  armctl solve 0.25 -0.1 0.2 --solver ccd --json\n  \
                            armctl solve 1 1 1 --aim\n  printf '0.3 0 0.2\\n0.3 0.01 0.2\\n' | armctl solve -\n\n\
                            A stream (`-`) reads `x y z` per line and starts each solve from the previous answer\n\
                            unless --from home. A bad line is reported with its line number and skipped."
    )]
    Solve(solve::SolveArgs),
    /// Serve a simulated servo chain on a pseudo-terminal, as the config describes it.
    ///
    /// Prints the pty's path (e.g. /dev/pts/3) on the first line; any program
    /// opens it like a real serial port. Reads commands on stdin to move limp
    /// servos by hand and inject faults; end of input or Ctrl-C stops.
    #[command(after_help = sim::after_help())]
    Sim(sim::SimArgs),
    /// Move the end effector to a target: solve from the present pose, clamp, one sync write.
    #[command(
        after_help = "Examples:\n  armctl reach 0.25 0.1 0.2 --wait\n  armctl --dry-run reach 0.3 0 0.2 --json\n  \
                            some-camera | armctl reach -    # x y z per line, each sent as one sync write"
    )]
    Reach(reach::ReachArgs),
    /// Turn the end effector's pointing axis through a target (a laser, a camera).
    #[command(
        after_help = "Examples:\n  armctl point 2 0.5 1 --wait\n  armctl point - < targets.txt"
    )]
    Point(reach::PointArgs),
    /// Move DOFs to angles (the others stay), or go home.
    #[command(
        after_help = "Examples:\n  armctl pose elbow_flex=60 wrist_flex=-10 --wait\n  armctl pose --home"
    )]
    Pose(pose::PoseArgs),
    /// Each servo's position, temperature, voltage, load, hardware errors, torque.
    #[command(
        after_help = "Examples:\n  armctl status --port /dev/ttyUSB0\n  armctl status --watch --rate 5"
    )]
    Status(servos::StatusArgs),
    /// The servo tools: read and write any control-table item, change an id or the baud, factory reset.
    #[command(
        subcommand,
        after_help = "Examples:\n  armctl servo items\n  armctl servo read 3 present_temperature\n  armctl servo write 3 led 1\n  armctl servo set-id wrist_roll 12\n  armctl servo set-baud 1000000\n  armctl servo factory-reset wrist_roll"
    )]
    Servo(servo_tools::ServoCommand),
    /// Find servos on the bus: id, model, firmware, baud.
    #[command(
        after_help = "Examples:\n  armctl scan --port /dev/ttyUSB0 --baud all\n  armctl scan --baud 57600 --ids 1-10"
    )]
    Scan(scan::ScanArgs),
    /// List serial ports, with USB ids and latency-timer advice.
    #[command(after_help = "Example:\n  armctl ports")]
    Ports,
    /// Turn torque on (hold) or off (limp).
    #[command(
        after_help = "Examples:\n  armctl torque off\n  armctl torque on elbow_flex forearm_twist"
    )]
    Torque(servos::TorqueArgs),
    /// Reboot servos, clearing hardware errors (Dynamixel; a Feetech servo has no reboot: `clear-fault`).
    #[command(after_help = "Examples:\n  armctl reboot\n  armctl reboot shoulder_pitch")]
    Reboot(servos::RebootArgs),
    /// Clear hardware errors the family's way: a reboot on Dynamixel, torque switched on again on Feetech (once the cause is gone).
    #[command(
        name = "clear-fault",
        after_help = "Examples:\n  armctl clear-fault\n  armctl -c config/so101.toml clear-fault elbow_flex --torque-on\n\n\
                      It says first which servo reported which error; an error whose cause is still there\n\
                      (a servo too hot, a supply out of range) stays, is named, and exits 7."
    )]
    ClearFault(servos::RebootArgs),
    /// First set-up: give factory-new servos (id 1, at 57600 baud for Dynamixel, 1000000 for Feetech) their ids, baud and Return Delay Time.
    #[command(
        after_help = "Examples:\n  armctl setup --port /dev/ttyUSB0\n  armctl setup --dof wrist_flex --done shoulder_yaw --baud 57600,1000000\n\n\
                            Connect the servos one at a time as prompted, keeping those set up before on the line;\n\
                            each step waits for a line on stdin (Enter). --baud limits the scan to a list of rates."
    )]
    Setup(setup::SetupArgs),
    /// Calibrate the servos: zero offsets, ranges, directions; write limits; show.
    #[command(
        subcommand,
        after_help = "Examples:\n  armctl calibrate zero\n  armctl calibrate range\n  armctl calibrate check\n  armctl calibrate write-limits\n  armctl calibrate show\n\n\
                                         Each step waits for a line on stdin where a person presses Enter or answers y/n;\n\
                                         end of input before the step completes leaves the calibration file untouched."
    )]
    Calibrate(calibrate::Step),
    /// Draw the arm (front, side and top views) as SVG: a pose, or the solution for a target.
    #[command(
        after_help = "Examples:\n  armctl render --target 0.3 0.1 0.25 -o reach.svg\n  armctl render elbow_flex=30 wrist_flex=20 > pose.svg\n  \
                            armctl -c config/humanoid.toml render --target 0.6 -0.1 0.3 -o figure7.svg"
    )]
    Render(render::RenderArgs),
    /// Export the configured arm for other tools (urdf), or recordings as a dataset to learn from (lerobot).
    #[command(
        after_help = "Examples:\n  armctl export urdf -o arm.urdf\n  armctl -c config/humanoid.toml export urdf > humanoid.urdf\n  \
                            armctl export lerobot take1.mcap take2.mcap -o datasets/pick --task \"pick up the cube\" --robot-type so101_follower\n\n\
                            lerobot: one episode a recording, resampled to --fps (30) from the recorded times; observation.state is the arm's \
                            joints in degrees, action the leader's where the recording was teleoperated (else the arm's a frame later). \
                            Recordings whose joints differ are refused (exit 5); nothing is written unless all of it is."
    )]
    Export(export::ExportArgs),
    /// Open or close the gripper, or send it to a position; with --wait, say whether it is open, closed or holding an object.
    #[command(
        after_help = "Examples:\n  armctl -c config/open_manipulator_x.toml --dry-run grip close --wait\n  \
                            armctl -c config/open_manipulator_x.toml grip 0.01 --current-ma 300 --wait --json\n\n\
                            In current-based position control the gripper presses with its current limit: closing on an object, it \
                            stops there and holds it (`holding`, exit 0). A position outside closed…open is refused (exit 5), nothing sent."
    )]
    Grip(grip::GripArgs),
    /// Record the arm's joint positions, velocities and currents (and the gripper's) to FILE.mcap or FILE.csv.
    #[command(
        after_help = "Examples:\n  armctl record demo.mcap --limp          # move the arm by hand; Ctrl-C ends it\n  \
                            armctl -c config/so101.toml record take1.csv --rate 50 --duration 10\n\n\
                            FILE.mcap is a ROS 2 bag (sensor_msgs/msg/JointState on /joint_states, CDR): `ros2 bag info`, Foxglove and the \
                            mcap tools read it. What was recorded is written out every second: a recording cut short keeps all but the last second. \
                            A signal ends the recording (exit 0)."
    )]
    Record(record::RecordArgs),
    /// Play a recording back: eased in from where the arm stands, at the recorded timing, through the safe path.
    #[command(
        after_help = "Examples:\n  armctl replay demo.mcap\n  armctl replay take1.csv --speed 0.5 --from 2 --to 8 --release\n\n\
                            The whole file is checked first: a frame with a value that is not finite or a time going backwards is refused \
                            with its index, a recording of joints this arm does not have is refused naming them, a frame inside a keep-out \
                            zone is refused naming it (exit 5 for each); nothing moves. Every goal is clamped to this arm's limits."
    )]
    Replay(replay::ReplayArgs),
    /// Teleoperate: a leader arm moved by hand drives this config's arm, joint by joint, through the safe path.
    #[command(
        after_help = "Examples:\n  armctl -c config/so101.toml --port /dev/ttyACM0 teleop --leader config/so101_leader.toml --leader-port /dev/ttyACM1\n  \
                            armctl -c config/so101.toml --dry-run teleop --leader config/so101_leader.toml --duration 2 --record take.mcap\n  \
                            armctl -c config/wx250s.toml --dry-run teleop --leader config/so101_leader.toml --cartesian --duration 2\n  \
                            armctl --dry-run teleop --pair config/so101.toml:config/so101_leader.toml --pair config/so100.toml:config/so101_leader.toml --duration 2\n\n\
                            The leader's servos go limp; each cycle it is read in one sync read on its own bus and thread, and the follower's \
                            goals go out clamped in one Sync Write on its bus. The follower first eases to the leader's pose; a leader that \
                            jumps (more than 14.3° in a step) or stops answering is not followed: the follower holds, says why, and follows \
                            again when the leader comes back. A fault on either arm stops the follower, naming the arm and the servo. \
                            Ctrl-C or SIGTERM ends it (the follower decelerates to rest; exit 0)."
    )]
    Teleop(teleop::TeleopArgs),
    /// The arm in a browser: live view, servo health, jog, targets and a STOP button, from the process that holds the bus.
    #[command(
        after_help = "Examples:\n  armctl --dry-run panel\n  armctl -c config/so101.toml --port /dev/ttyACM0 panel --open\n\n\
                            Prints the page's address with a token in it: that page controls the arm (one page at a time; others watch). \
                            It listens on 127.0.0.1 unless --listen says otherwise. Closing the controlling page stops a move; \
                            Ctrl-C stops the arm and the panel (exit 0)."
    )]
    Panel(panel::PanelArgs),
    /// Serve the arm as a ROS 2 node over zenoh: joint_states out, targets in (rmw_zenoh's wire; no ROS install).
    #[command(
        after_help = "Examples:\n  armctl -c config/wx250s.toml --port /dev/ttyUSB0 serve\n  \
                            armctl --dry-run serve --listen tcp/0.0.0.0:7448 --namespace arm1 --rate 100\n\n\
                            Publishes joint_states (sensor_msgs/msg/JointState) and armctl/status (std_msgs/msg/String, JSON, once a second); \
                            takes armctl/target_point (geometry_msgs/msg/PointStamped), armctl/target_pose (geometry_msgs/msg/PoseStamped) and \
                            armctl/joint_command (sensor_msgs/msg/JointState, positions by name). Targets go through the same IK, clamping and \
                            keep-out as `reach`; the newest wins. A bad sample (not valid CDR, NaN, another frame than the config's base frame, \
                            stamped over 2 s ago, an unknown joint) is refused, counted and said on stderr. Ctrl-C or SIGTERM brings the arm to \
                            a controlled stop (decelerated to rest) and leaves the network: serve's normal end, exit 0 (not 6)."
    )]
    Serve(serve::ServeArgs),
    /// Make a config from another description of the arm (a URDF's chain).
    #[command(
        after_help = "Examples:\n  armctl import urdf robot.urdf --tip ee_gripper_link -o config/my_arm.toml\n  \
                            armctl import urdf open_manipulator_x.urdf --tip end_effector_link > omx.toml\n\n\
                            One DOF per revolute or continuous joint from --base to --tip, named as the URDF joint; fixed joints \
                            become offsets; the tip link's frame is the tool. A prismatic or mimic joint on the chain, a missing link, \
                            a loop or bad XML is refused (exit 5) and nothing is written."
    )]
    Import(import::ImportArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    #[command(
        after_help = "Examples:\n  armctl completions bash > ~/.local/share/bash-completion/completions/armctl\n  armctl completions zsh > ~/.zfunc/_armctl"
    )]
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print a manual page (roff), generated from these definitions: the main one, or a subcommand's.
    #[command(
        after_help = "Examples:\n  armctl man > armctl.1 && man ./armctl.1\n  armctl man reach | man -l -\n  armctl man --dir ~/.local/share/man/man1    # every page"
    )]
    Man(man::ManArgs),
}

/// The subcommand's name, as typed.
fn command_name(command: &Command) -> &'static str {
    match command {
        Command::Check => "check",
        Command::Fk(_) => "fk",
        Command::Solve(_) => "solve",
        Command::Sim(_) => "sim",
        Command::Reach(_) => "reach",
        Command::Point(_) => "point",
        Command::Pose(_) => "pose",
        Command::Status(_) => "status",
        Command::Servo(_) => "servo",
        Command::Scan(_) => "scan",
        Command::Ports => "ports",
        Command::Torque(_) => "torque",
        Command::Reboot(_) => "reboot",
        Command::ClearFault(_) => "clear-fault",
        Command::Setup(_) => "setup",
        Command::Calibrate(_) => "calibrate",
        Command::Render(_) => "render",
        Command::Export(_) => "export",
        Command::Completions { .. } => "completions",
        Command::Man(_) => "man",
        Command::Import(_) => "import",
        Command::Grip(_) => "grip",
        Command::Record(_) => "record",
        Command::Replay(_) => "replay",
        Command::Teleop(_) => "teleop",
        Command::Panel(_) => "panel",
        Command::Serve(_) => "serve",
    }
}

fn is_broken_pipe(err: &exit::CliError) -> bool {
    let exit::CliError::Failure(err) = err else {
        return false;
    };
    err.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Parses the command line, runs the command, and returns its exit code.
fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.trace {
        trace::enable();
    }
    if let Some(why) = cli.json.then(|| json_refusal(&cli.command)).flatten() {
        say::error(&format!("--json: {why}"));
        return exit::Exit::BadInput.into();
    }
    match &cli.command {
        Command::Completions { shell } => {
            let mut cmd = <Cli as clap::CommandFactory>::command();
            clap_complete::generate(*shell, &mut cmd, "armctl", &mut std::io::stdout());
            return ExitCode::SUCCESS;
        }
        Command::Man(args) => {
            let cmd = <Cli as clap::CommandFactory>::command();
            let mut out = std::io::stdout().lock();
            return finish(
                man::run(cmd, args, &mut out)
                    .and_then(|c| out.flush().map(|()| c).map_err(Into::into)),
            );
        }
        _ => {}
    }
    if let Command::Import(args) = &cli.command {
        let mut out = std::io::stdout().lock();
        return finish(
            import::run(args, cli.json, &mut out)
                .and_then(|code| written_json(cli.json, code, args.output.as_deref(), &mut out))
                .and_then(|c| out.flush().map(|()| c).map_err(Into::into)),
        );
    }
    if let Command::Export(args) = &cli.command {
        if !args.needs_config() {
            let mut out = std::io::stdout().lock();
            return finish(
                export::lerobot(args, cli.json, &mut out)
                    .and_then(|c| out.flush().map(|()| c).map_err(Into::into)),
            );
        }
    }
    if let Command::Teleop(args) = &cli.command {
        if !args.pairs.is_empty() {
            // Each pair's configs are its own: -c is not read.
            if cli.baud.is_some() {
                say::error("with --pair, each arm's baud rate is its config's; drop --baud");
                return exit::Exit::BadInput.into();
            }
            let target = connect::Target {
                port: cli.port.clone(),
                baud: None,
                dry_run: cli.dry_run,
                fresh: cli.fresh,
                verbose: cli.verbose,
                low_latency: cli.low_latency,
            };
            let mut out = std::io::stdout().lock();
            return finish(
                teleop::run_pairs(&target, args, cli.json, &mut out)
                    .and_then(|c| out.flush().map(|()| c).map_err(Into::into)),
            );
        }
    }
    if matches!(cli.command, Command::Ports) {
        let mut out = std::io::stdout().lock();
        return finish(
            ports::run(cli.json, &mut out)
                .and_then(|c| out.flush().map(|()| c).map_err(Into::into)),
        );
    }
    let config = match load_config(&cli) {
        Ok(c) => c,
        Err(code) => return code,
    };
    // `--baud` is read once, then given to each command as the type it takes.
    let bauds = match cli
        .baud
        .as_deref()
        .map(str::parse::<baud::Bauds>)
        .transpose()
    {
        Ok(b) => b,
        Err(e) => {
            say::error(&e.to_string());
            return exit::Exit::BadInput.into();
        }
    };
    let scanning = match &cli.command {
        Command::Scan(_) | Command::Setup(_) => true,
        Command::Panel(args) => args.setup,
        _ => false,
    };
    let baud = match (&bauds, scanning) {
        (Some(b), false) => match b.one(command_name(&cli.command)) {
            Ok(v) if config.bus.family.bauds().contains(&v) => Some(v),
            Ok(v) => {
                say::error(&format!(
                    "--baud: {v} is not a rate of the {} servos ({})",
                    config.bus.family,
                    baud::rates_text(config.bus.family)
                ));
                return exit::Exit::BadInput.into();
            }
            Err(e) => {
                say::error(&e.to_string());
                return exit::Exit::BadInput.into();
            }
        },
        _ => None,
    };
    let target = connect::Target {
        port: cli.port.clone(),
        baud,
        dry_run: cli.dry_run,
        fresh: cli.fresh,
        verbose: cli.verbose,
        low_latency: cli.low_latency || config.bus.low_latency,
    };
    if let Some(refusal) = leader_refusal(&config, &cli.command) {
        say::error(&refusal);
        return exit::Exit::BadInput.into();
    }
    let mut out = std::io::stdout().lock();
    let result = match &cli.command {
        Command::Check => check::run(&config, cli.json, &mut out),
        Command::Fk(args) => fk::run(&config, args, cli.json, &mut out),
        Command::Solve(args) => solve::run(&config, args, cli.json, &mut out),
        Command::Sim(args) => sim::run(&config, args, &target, &mut out),
        Command::Reach(args) => reach::run_reach(&config, &target, args, false, cli.json, &mut out),
        Command::Point(args) => {
            let args = reach::ReachArgs::aiming(args);
            reach::run_reach(&config, &target, &args, true, cli.json, &mut out)
        }
        Command::Pose(args) => pose::run(&config, &target, args, cli.json, &mut out),
        Command::Grip(args) => grip::run(&config, &target, args, cli.json, &mut out),
        Command::Record(args) => record::run(&config, &target, args, cli.json, &mut out),
        Command::Replay(args) => replay::run(&config, &target, args, cli.json, &mut out),
        Command::Teleop(args) => teleop::run(&config, &target, args, cli.json, &mut out),
        Command::Serve(args) => serve::run(&config, &target, args),
        Command::Panel(args) => {
            panel::run(&config, &target, bauds.as_ref(), args, cli.json, &mut out)
        }
        Command::Status(args) => servos::status(&config, &target, args, cli.json, &mut out),
        Command::Servo(command) => servo_tools::run(&config, &target, command, cli.json, &mut out),
        Command::Scan(args) => {
            scan::run(&config, &target, bauds.as_ref(), args, cli.json, &mut out)
        }
        Command::Torque(args) => servos::torque(&config, &target, args, cli.json, &mut out),
        Command::Reboot(args) => servos::reboot(&config, &target, args, cli.json, &mut out),
        Command::ClearFault(args) => {
            servos::clear_fault(&config, &target, args, cli.json, &mut out)
        }
        Command::Render(args) => render::run(&config, args, &mut out)
            .and_then(|code| written_json(cli.json, code, args.output.as_deref(), &mut out)),
        Command::Calibrate(step) => calibrate::run(&config, &target, step, cli.json, &mut out),
        Command::Setup(args) => {
            setup::run(&config, &target, bauds.as_ref(), args, cli.json, &mut out)
        }
        Command::Export(args) => export::urdf(&config, args, &mut out)
            .and_then(|code| written_json(cli.json, code, args.output.as_deref(), &mut out)),
        Command::Ports | Command::Completions { .. } | Command::Man(_) | Command::Import(_) => {
            handled_before_the_config()
        }
    };
    finish(result.and_then(|code| out.flush().map(|()| code).map_err(Into::into)))
}

/// Why a command that drives the arm refuses a leader arm (moved by hand,
/// its servos kept limp): nothing is sent.
fn leader_refusal(config: &armctl::config::ArmConfig, command: &Command) -> Option<String> {
    if config.role != armctl::config::Role::Leader {
        return None;
    }
    let drives = matches!(
        command,
        Command::Reach(_)
            | Command::Point(_)
            | Command::Pose(_)
            | Command::Grip(_)
            | Command::Replay(_)
            | Command::Teleop(_)
            | Command::Panel(_)
            | Command::Serve(_)
            | Command::Calibrate(calibrate::Step::Check)
    );
    drives.then(|| {
        format!(
            "{} is a leader arm (role = \"leader\"): it is moved by hand and its servos stay limp, so `armctl {}` does not drive it (nothing was sent). Read it with `armctl status`; `armctl torque on` makes it hold where it stands.",
            config.path.display(),
            command_name(command)
        )
    })
}

/// Why a command cannot keep `--json`'s promise (stdout carries only JSON):
/// it prints a document or a console there.
fn json_refusal(command: &Command) -> Option<String> {
    let to_stdout = |name: &str, what: &str| {
        format!("`armctl {name}` without -o prints {what} on stdout; give -o FILE, and --json prints where it went")
    };
    match command {
        Command::Completions { .. } => Some(
            "`armctl completions` prints a shell script, not JSON; drop --json".to_string(),
        ),
        Command::Man(_) => Some("`armctl man` prints a manual page, not JSON; drop --json".to_string()),
        Command::Sim(_) => Some(
            "`armctl sim`'s stdout is its console (the port on the first line, then the console's text); drop --json"
                .to_string(),
        ),
        Command::Render(args) if args.output.is_none() => Some(to_stdout("render", "the SVG")),
        Command::Export(args) if args.output.is_none() && args.needs_config() => {
            Some(to_stdout("export", "the file"))
        }
        Command::Import(args) if args.output.is_none() => {
            Some(to_stdout("import", "the config"))
        }
        _ => None,
    }
}

/// With `--json`, after a command that wrote a file: the line saying where.
fn written_json(
    json: bool,
    code: ExitCode,
    output: Option<&std::path::Path>,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    if let (true, true, Some(path)) = (json, code == ExitCode::SUCCESS, output) {
        let line = report::WrittenOut {
            written: path.display().to_string(),
        };
        report::json_line(out, &line)?;
    }
    Ok(code)
}

/// For a config file that is not there: where armctl looked (a relative
/// path is taken from the working directory, so the default works only in
/// a checkout's top folder) and how to point it at one.
fn missing_config_hint(
    path: &std::path::Path,
    err: &armctl::config::ConfigError,
) -> Option<String> {
    let armctl::config::ConfigError::Read { source, .. } = err else {
        return None;
    };
    if source.kind() != std::io::ErrorKind::NotFound {
        return None;
    }
    let here =
        std::env::current_dir().map_or_else(|_| ".".to_string(), |d| d.display().to_string());
    let which = if path == std::path::Path::new(DEFAULT_CONFIG) {
        "the default config"
    } else {
        "the config"
    };
    Some(if path.is_relative() {
        format!(
            "{which} `{}` is looked for from the working directory, {here}; run armctl from the folder that holds `config/`, or give the file with -c (`armctl -c /path/to/arm.toml check`)",
            path.display()
        )
    } else {
        "give an existing config with -c (the shipped ones are in the checkout's `config/`; `armctl import urdf` makes one from a URDF)".to_string()
    })
}

/// Loads the config. A bad calibration file is no dead end: a calibration
/// step that measures afresh (`zero`, `range`, `check`) keeps it as `.bad`
/// and starts over; `calibrate show` shows it; every other command says how
/// to get out.
fn load_config(cli: &Cli) -> Result<ArmConfig, ExitCode> {
    let err = match ArmConfig::load(&cli.config) {
        Ok(c) => return Ok(c),
        Err(e) => e,
    };
    let (armctl::config::ConfigError::Calibration(bad), Command::Calibrate(step)) =
        (&err, &cli.command)
    else {
        say::error(&err.to_string());
        if let Some(hint) = missing_config_hint(&cli.config, &err) {
            eprintln!("  hint: {hint}");
        }
        if let armctl::config::ConfigError::Calibration(bad) = &err {
            eprintln!(
                "  hint: `armctl calibrate zero` (or `range`, `check`) starts over, keeping {} as {}",
                bad.file.display(),
                calibrate::bad_path(&bad.file).display()
            );
        }
        return Err(exit::Exit::Config.into());
    };
    if !step.measures_afresh() {
        say::error(&err.to_string());
        // The file as it is, for a person (not with --json: stdout is JSON).
        if matches!(step, calibrate::Step::Show) && !cli.json {
            let text = std::fs::read_to_string(&bad.file).unwrap_or_default();
            println!("{}: (not usable)\n{text}", bad.file.display());
        }
        eprintln!(
            "  hint: `armctl calibrate zero` (or `range`, `check`) starts over, keeping {} as {}",
            bad.file.display(),
            calibrate::bad_path(&bad.file).display()
        );
        return Err(exit::Exit::Config.into());
    }
    let kept = calibrate::bad_path(&bad.file);
    if let Err(e) = std::fs::rename(&bad.file, &kept) {
        say::error(&format!(
            "{err}\n  and it cannot be moved aside to {}: {e}",
            kept.display()
        ));
        return Err(exit::Exit::Config.into());
    }
    eprintln!(
        "warning: {err}\n  the calibration file was kept as {} and calibration starts over",
        kept.display()
    );
    ArmConfig::load(&cli.config).map_err(|e| {
        say::error(&e.to_string());
        exit::Exit::Config.into()
    })
}

/// `ports`, `completions` and `man` need no config and are handled first.
fn handled_before_the_config() -> crate::exit::CliResult<ExitCode> {
    exit::fail!("internal: this command is handled before the config is loaded")
}

/// Prints an error once and picks the exit code.
fn finish(result: crate::exit::CliResult<ExitCode>) -> ExitCode {
    match result {
        Ok(code) => code,
        // A reader that went away (`armctl ... | head`) is not an error.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            say::report(&e);
            e.exit().into()
        }
    }
}
