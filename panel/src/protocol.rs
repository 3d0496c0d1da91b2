//! What the page and the panel say to each other over the WebSocket, as
//! JSON: the arm once (`hello`), its state every cycle (`state`), a
//! target's preview, what became of an order (`said`), who controls
//! (`control`); and the page's orders (`cmd`).

use serde::{Deserialize, Serialize};

/// A DOF as the page jogs it.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct DofInfo {
    pub name: String,
    pub min_deg: f64,
    pub max_deg: f64,
    pub home_deg: f64,
}

/// A servo as the table lists it.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct ServoInfo {
    pub id: u8,
    pub dof: String,
    pub model: String,
    pub family: String,
}

/// A keep-out box, metres.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct BoxInfo {
    pub name: String,
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// The keep-out zones.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Zones {
    pub floor_z_m: Option<f64>,
    pub boxes: Vec<BoxInfo>,
}

/// The arm, said once to each page.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Hello {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub arm: String,
    pub family: String,
    pub dofs: Vec<DofInfo>,
    pub servos: Vec<ServoInfo>,
    pub gripper: Option<ServoInfo>,
    /// Pairs of indices into a state's `points`: the bones to draw (the
    /// last point is the tool's).
    pub bones: Vec<[usize; 2]>,
    pub zones: Zones,
    pub reach_m: f64,
    /// What of the tool's orientation a nudge keeps: `full`, `axis`
    /// (the pointing axis) or `none`.
    pub orientation: &'static str,
    pub rate_hz: f64,
    /// Whether this page controls the arm, and if not, why.
    pub control: bool,
    pub why: Option<String>,
}

/// One servo's live state.
#[derive(Debug, Clone, Serialize, Default)]
pub(crate) struct ServoState {
    pub id: u8,
    pub position_deg: f64,
    pub velocity_deg_s: f64,
    pub current_ma: Option<f64>,
    pub temperature_c: Option<f64>,
    pub voltage_v: Option<f64>,
    pub torque: bool,
    /// Its hardware error, in words, if it reports one.
    pub error: Option<String>,
    /// At (within half a degree of) a limit.
    pub at_limit: bool,
    /// Its supply below the model's least.
    pub voltage_low: bool,
}

/// The tool frame: E, and its axes as unit vectors in the base frame.
#[derive(Debug, Clone, Serialize, Default)]
pub(crate) struct Tool {
    pub position: [f64; 3],
    pub axes: [[f64; 3]; 3],
}

/// The arm's state, every cycle, to every page.
#[derive(Debug, Clone, Serialize, Default)]
pub(crate) struct State {
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// Seconds since the panel started.
    pub t_s: f64,
    pub servos: Vec<ServoState>,
    /// Each DOF's present angle, degrees, by name.
    pub angles_deg: serde_json::Map<String, serde_json::Value>,
    /// Every joint's position, then the tool's, metres.
    pub points: Vec<[f64; 3]>,
    pub tool: Tool,
    /// The last target sent, metres.
    pub target: Option<[f64; 3]>,
    /// Goals clamped to a limit in the last command.
    pub clamps: usize,
    pub moving: bool,
    /// The fault that stopped the arm, with the servo named.
    pub fault: Option<String>,
    /// Whether a page controls the arm.
    pub controlled: bool,
    /// The recording under way: its file, frames and seconds.
    pub recording: Option<Taking>,
    /// The file being replayed.
    pub replaying: Option<String>,
    /// What the loop has to say to every page (a recording ended).
    pub notice: Option<String>,
    /// The calibration under way: its step (`limp`, `sweeping`,
    /// `measured`) and, sweeping, each joint's DOF, now, min and max.
    pub calibration: Option<CalibrationState>,
    /// A calibration was written: the panel drives no more until it is
    /// restarted.
    pub recalibrated: bool,
}

/// The calibration under way, as every page shows it.
#[derive(Debug, Clone, Serialize, Default)]
pub(crate) struct CalibrationState {
    pub step: &'static str,
    pub rows: Vec<Vec<String>>,
}

/// A recording under way, as the page shows it.
#[derive(Debug, Clone, Serialize, Default)]
pub(crate) struct Taking {
    pub file: String,
    pub frames: u64,
    pub seconds: f64,
}

/// Who answered a scan: id, model, firmware, and what the config makes of
/// it.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Scanned {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub rows: Vec<[String; 4]>,
}

/// The recordings in the panel's folder.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Files {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub folder: String,
    pub files: Vec<String>,
}

/// A target's preview: where the arm would go, before it goes.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Preview {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub target: [f64; 3],
    pub reached: bool,
    pub error_mm: f64,
    pub points: Vec<[f64; 3]>,
}

/// What became of an order.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Said {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub ok: bool,
    pub text: String,
}

impl Said {
    pub(crate) fn ok(text: impl Into<String>) -> Said {
        Said {
            kind: "said",
            ok: true,
            text: text.into(),
        }
    }

    pub(crate) fn refused(text: impl Into<String>) -> Said {
        Said {
            kind: "said",
            ok: false,
            text: text.into(),
        }
    }
}

/// Who controls, said to a page when it changes.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Control {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub control: bool,
    pub why: Option<String>,
}

/// An order from the page.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "cmd", rename_all = "snake_case", deny_unknown_fields)]
pub(crate) enum Order {
    /// A controlled stop of the whole arm.
    Stop,
    /// One DOF to an angle, degrees.
    Jog { dof: String, deg: f64 },
    /// Where the arm would go for a target, without moving.
    Preview { target: [f64; 3] },
    /// To a target, metres.
    Reach { target: [f64; 3] },
    /// The tool moved by `delta_m` from where it is and turned by
    /// `turn_deg` about the base's x, y and z, keeping the rest of its
    /// orientation where the arm has the DOFs for it.
    Nudge {
        delta_m: [f64; 3],
        #[serde(default)]
        turn_deg: [f64; 3],
    },
    /// One servo's torque on or off.
    Torque { id: u8, on: bool },
    /// A faulted servo's error cleared, the family's way (a reboot on
    /// Dynamixel, torque on again on Feetech).
    ClearFault { id: u8 },
    /// The gripper's opening, 0 closed to 1 open.
    Grip { fraction: f64 },
    /// Start recording to a file of the panel's folder.
    Record { file: String },
    /// End the recording.
    RecordStop,
    /// Play a recording of the panel's folder (at `speed` times its pace).
    Replay {
        file: String,
        #[serde(default)]
        speed: Option<f64>,
    },
    /// The recordings there are.
    Files,
    /// Who answers on the bus (a broadcast ping at its baud), the arm at
    /// rest.
    Scan,
    /// Calibration: torque off on every servo, for a step to measure.
    CalibrateLimp,
    /// Calibration: read the zero (the arm in its home pose); shown, not
    /// written.
    CalibrateZero,
    /// Calibration: start sweeping each joint through its range by hand.
    CalibrateRange,
    /// Calibration: the sweep is done; its ranges shown, not written.
    CalibrateRangeDone,
    /// Calibration: write what was shown.
    CalibrateWrite,
    /// Calibration: leave it as it was.
    CalibrateCancel,
    /// Set-up (`--setup`): find the one new servo on the line and give it
    /// the next step's id, baud and Return Delay Time.
    SetupNext,
    /// Calibration's check: turn one DOF 5° (the page says which way the
    /// tool should go).
    CalibrateCheck { dof: String },
    /// Calibration's check: that DOF went the other way: its direction
    /// reversed (shown, not written).
    CalibrateReverse { dof: String },
}

impl Order {
    /// Whether it moves (or may move) the arm: refused to a page that
    /// watches. A stop is everyone's.
    pub(crate) fn needs_control(&self) -> bool {
        !matches!(self, Order::Stop | Order::Preview { .. } | Order::Files)
    }

    /// Whether it sends the arm a goal: the cycle's one write (a second
    /// such order in one cycle waits for the next).
    pub(crate) fn sends_a_goal(&self) -> bool {
        matches!(
            self,
            Order::Jog { .. }
                | Order::Reach { .. }
                | Order::Nudge { .. }
                | Order::CalibrateCheck { .. }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_read_as_the_page_sends_them() {
        let read = |s: &str| serde_json::from_str::<Order>(s).map_err(|e| e.to_string());
        assert_eq!(read(r#"{"cmd":"stop"}"#), Ok(Order::Stop));
        assert_eq!(
            read(r#"{"cmd":"jog","dof":"elbow","deg":12.5}"#),
            Ok(Order::Jog {
                dof: "elbow".into(),
                deg: 12.5
            })
        );
        assert_eq!(
            read(r#"{"cmd":"reach","target":[0.2,0,0.1]}"#),
            Ok(Order::Reach {
                target: [0.2, 0.0, 0.1]
            })
        );
        assert!(read(r#"{"cmd":"jog","dof":"elbow"}"#).is_err());
        assert!(read(r#"{"cmd":"explode"}"#).is_err());
        assert!(!Order::Stop.needs_control());
        assert!(Order::Torque { id: 1, on: true }.needs_control());
    }
}
