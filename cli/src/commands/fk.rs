//! `armctl fk`: forward kinematics from the command line or a JSON stream.

use crate::exit::Outcome;
use crate::parse::{self, fixed};
use crate::report::ByName;
use crate::text::quoted;
use armctl::config::ArmConfig;
use armctl::skeleton::JointAngles;
use armctl::units::rad_to_deg;
use serde_json::Value;
use std::io::Write;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct FkArgs {
    /// `NAME=DEG` for each DOF to set (others stay at home), or `-` to read
    /// one JSON object per line from stdin: `{"elbow_flex": 45}`.
    #[arg(value_name = "NAME=DEG|-", allow_negative_numbers = true)]
    angles: Vec<String>,
}

/// A joint's position in `fk --json`.
#[derive(serde::Serialize)]
struct JointAt {
    name: String,
    position_m: [f64; 3],
}

/// One line of `fk --json`.
#[derive(serde::Serialize)]
struct FkOut {
    effector: [f64; 3],
    /// The effector frame's orientation in the base frame, `[x, y, z, w]`.
    effector_quat: [f64; 4],
    angles_deg: ByName<f64>,
    joints: Vec<JointAt>,
    #[serde(skip_serializing_if = "Option::is_none")]
    line: Option<usize>,
}

fn result_out(config: &ArmConfig, angles: &JointAngles, line: Option<usize>) -> FkOut {
    let sk = &config.skeleton;
    let frames = sk.forward(angles);
    let e = config.ik.effector_frame(&frames);
    FkOut {
        effector: e.position_m.to_array(),
        // q and −q are one rotation: the one with w ≥ 0, as most tools print it.
        effector_quat: if e.rotation.w < 0.0 {
            (-e.rotation).to_array()
        } else {
            e.rotation.to_array()
        },
        angles_deg: ByName(
            sk.dofs()
                .iter()
                .zip(angles.angles_rad())
                .map(|(d, &a)| (d.name.clone(), rad_to_deg(a)))
                .collect(),
        ),
        joints: sk
            .joints()
            .iter()
            .zip(frames.all())
            .map(|(j, f)| JointAt {
                name: j.name.clone(),
                position_m: f.position_m.to_array(),
            })
            .collect(),
        line,
    }
}

fn print_human(
    config: &ArmConfig,
    pose: &JointAngles,
    line: Option<usize>,
    out: &mut dyn Write,
) -> std::io::Result<()> {
    let e = config.ik.effector_frame(&config.skeleton.forward(pose));
    let [roll, pitch, yaw] = armctl::units::rotation_rpy(e.rotation).map(rad_to_deg);
    let prefix = line.map_or_else(String::new, |n| format!("line {n}: "));
    writeln!(
        out,
        "{prefix}effector  x {}  y {}  z {}  m  roll {}  pitch {}  yaw {}  deg",
        fixed(e.position_m.x, 4),
        fixed(e.position_m.y, 4),
        fixed(e.position_m.z, 4),
        fixed(roll, 2),
        fixed(pitch, 2),
        fixed(yaw, 2)
    )
}

/// A JSON object's members in order, duplicates kept (serde_json's map
/// would silently keep only the last of two equal keys).
struct Members(Vec<(String, Value)>);

impl<'de> serde::Deserialize<'de> for Members {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Members, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Members;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a JSON object of DOF names to degrees, e.g. {\"elbow_flex\": 45}")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Members, A::Error> {
                let mut members = Vec::new();
                while let Some(entry) = map.next_entry::<String, Value>()? {
                    members.push(entry);
                }
                Ok(Members(members))
            }
        }
        d.deserialize_map(Visit)
    }
}

fn pose_from_json(config: &ArmConfig, text: &str) -> Result<JointAngles, String> {
    let Members(members) = serde_json::from_str(text).map_err(|e| {
        if e.is_syntax() || e.is_eof() {
            format!("not JSON: {e}")
        } else {
            e.to_string()
        }
    })?;
    let mut pose = config.skeleton.home_angles();
    let mut seen: Vec<&str> = Vec::with_capacity(members.len());
    for (name, v) in &members {
        if seen.contains(&name.as_str()) {
            return Err(format!("`{}` is given twice", quoted(name)));
        }
        seen.push(name);
        let deg = v.as_f64().ok_or_else(|| {
            format!(
                "{}: `{}` is not a number of degrees",
                quoted(name),
                quoted(&v.to_string())
            )
        })?;
        parse::set_angle(&config.skeleton, &mut pose, name, deg)?;
    }
    Ok(pose)
}

pub(crate) fn run(
    config: &ArmConfig,
    args: &FkArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    if args.angles.len() == 1 && args.angles[0] == "-" {
        let mut outcome = Outcome::default();
        let lines = crate::input::stdin_lines();
        while let Ok(Some(line)) = lines.recv() {
            let n = line.number;
            if line.is_blank_or_comment() {
                continue;
            }
            match line.text.and_then(|text| pose_from_json(config, &text)) {
                Ok(pose) if json_out => {
                    crate::report::json_line(out, &result_out(config, &pose, Some(n)))?
                }
                Ok(pose) => print_human(config, &pose, Some(n), out)?,
                Err(e) => {
                    outcome.bad_input = true;
                    crate::say::error(&format!("line {n}: {e}"));
                    if json_out {
                        crate::report::json_line(
                            out,
                            &crate::report::LineError { line: n, error: &e },
                        )?;
                    }
                }
            }
            out.flush()?;
        }
        return Ok(outcome.code());
    }
    let mut pose = config.skeleton.home_angles();
    for a in &args.angles {
        if let Err(e) = parse::assignment(&config.skeleton, &mut pose, a) {
            crate::say::error(&e.to_string());
            return Ok(Outcome {
                bad_input: true,
                not_reached: false,
                ..Outcome::default()
            }
            .code());
        }
    }
    if json_out {
        crate::report::json_line(out, &result_out(config, &pose, None))?;
    } else {
        print_human(config, &pose, None, out)?;
    }
    Ok(ExitCode::SUCCESS)
}
