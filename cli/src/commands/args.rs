//! The command line's options and commands, as clap reads them: what a
//! user types, documented for `--help`, the completions and the man pages.

use super::{
    calibrate, export, fk, grip, import, man, panel, pose, reach, record, render, replay, scan,
    serve, servo_tools, servos, setup, sim, solve, teleop,
};
use crate::exit;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// The config the command line uses without `-c`: the desk arm's, relative
/// to the working directory.
pub(crate) const DEFAULT_CONFIG: &str = "config/arm.toml";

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
    pub(crate) config: PathBuf,

    /// Print JSON on stdout (one object per result); messages go to stderr.
    #[arg(long, global = true)]
    pub(crate) json: bool,

    /// The serial port (overrides the config's `[bus] port`).
    #[arg(long, global = true, value_name = "PATH")]
    pub(crate) port: Option<PathBuf>,

    /// The baud rate (overrides the config's `[bus] baud`); for `scan`, a
    /// comma-separated list or `all`.
    #[arg(long, global = true, value_name = "N")]
    pub(crate) baud: Option<String>,

    /// Use the in-process simulated chain built from the config, whatever
    /// the config's `[bus]` says. It remembers its state between commands
    /// (per config, under ~/.local/state/armctl), as a real arm would.
    #[arg(long, global = true)]
    pub(crate) dry_run: bool,

    /// On the simulated bus: start a new chain (every servo at home, as
    /// `armctl setup` leaves it) instead of the remembered one.
    #[arg(long, global = true)]
    pub(crate) fresh: bool,

    /// Say what is being done on the bus.
    #[arg(short, long, global = true)]
    pub(crate) verbose: bool,

    /// Print every packet sent and received (stderr).
    #[arg(long, global = true)]
    pub(crate) trace: bool,

    /// Keep the CPUs quick to wake while the bus is open (or `sim` serves),
    /// for the fastest control cycles: holds a 0 µs wake-up latency request on
    /// /dev/cpu_dma_latency, as real-time controllers do (costs power;
    /// needs write access to that device). `[bus] low_latency = true` in
    /// the config does the same.
    #[arg(long, global = true)]
    pub(crate) low_latency: bool,

    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Debug, Subcommand)]
pub(crate) enum Command {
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
pub(crate) fn command_name(command: &Command) -> &'static str {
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
