//! What can go wrong driving the arm: [`ArmError`] (each naming the servo
//! and why), the hardware faults a servo reports, and the hint a program
//! can turn into the command to run.

use super::stop::Halt;
use crate::servo::bus::{BusFailure, ErrorKind};

/// A servo with a hardware error.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HardwareFault {
    /// Its id.
    pub id: u8,
    /// Its DOF.
    pub dof: String,
    /// Hardware Error Status.
    pub flags: u8,
    /// The names of the bits set, as its family's table names them.
    pub names: Vec<&'static str>,
    /// What clears it on this servo's family.
    pub clearing: crate::servo::FaultClearing,
}

impl HardwareFault {
    /// Servo `id`'s (driving `dof`) Hardware Error Status `flags`, named
    /// and cleared as `table`'s family does.
    pub fn new(
        table: &crate::servo::ControlTable,
        id: u8,
        dof: String,
        flags: u8,
    ) -> HardwareFault {
        HardwareFault {
            id,
            dof,
            flags,
            names: table.hardware_error_names(flags),
            clearing: table.fault_clearing,
        }
    }
}

impl std::fmt::Display for HardwareFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "servo {} ({}): {} (0x{:02X})",
            self.id,
            self.dof,
            self.names.join(", "),
            self.flags
        )
    }
}

/// What would fix an [`ArmError`], for a program or a command line to say
/// in its own words (the error's text names no command).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Hint {
    /// Clear the hardware errors the servos report (after looking at why),
    /// the way their family clears them: [`super::Arm::clear_faults`].
    ClearFault(crate::servo::FaultClearing),
    /// Switch torque off so EEPROM can be written: [`super::Arm::set_torque`].
    TorqueOff,
    /// Set up this DOF's servos again (its shadow to follow its primary).
    SetUp {
        /// The DOF.
        dof: String,
    },
}

/// Why the arm could not do what was asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ArmError {
    /// A configured servo does not answer.
    #[error("servo {id} ({dof}, joint {joint}) does not answer")]
    Missing {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// Its joint.
        joint: String,
        /// The bus's error, when one said so.
        #[source]
        source: Option<BusFailure>,
    },
    /// A servo is not the model the config says.
    #[error(
        "servo {id} ({dof}) is {} where the config says {expected} (model {expected_number})",
        crate::servo::ServoModel::describe_number(*.found)
    )]
    ModelMismatch {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// The model configured.
        expected: String,
        /// Its model number.
        expected_number: u16,
        /// The model number reported.
        found: u16,
    },
    /// An operation failed for good (after the retries).
    #[error("{op} {}failed after {attempts} attempt(s): {kind}", .id.map(|i| format!("of servo {i} {}", .dof.as_deref().map(|d| format!("({d}) ")).unwrap_or_default())).unwrap_or_default())]
    Bus {
        /// The operation.
        op: String,
        /// The servo, if one.
        id: Option<u8>,
        /// Its DOF.
        dof: Option<String>,
        /// The kind of failure.
        kind: ErrorKind,
        /// Attempts made.
        attempts: u32,
        /// The bus's error of the last attempt (`None` when armctl found
        /// the failure itself).
        #[source]
        source: Option<BusFailure>,
    },
    /// Servos report hardware errors; nothing moves until they are cleared
    /// (the family's way: [`HardwareFault::clearing`]).
    #[error("hardware error on {}; nothing moves until it is cleared", .0.iter().map(|f| f.to_string()).collect::<Vec<_>>().join("; "))]
    Hardware(Vec<HardwareFault>),
    /// Position limits differ from the config and torque is on, so they
    /// cannot be written (EEPROM).
    #[error("servo {id} ({dof}): its position limits ({found:?}) differ from the config ({wanted:?}) and torque is on; switch torque off so they can be written")]
    LimitsNeedTorqueOff {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// Limits in the servo.
        found: (i64, i64),
        /// Limits the config asks for.
        wanted: (i64, i64),
    },
    /// An EEPROM setting (Drive Mode, Operating Mode, Homing Offset)
    /// differs from the config's and torque is on, so it cannot be written.
    #[error("servo {id} ({dof}): its {setting} is {found}, the config wants {wanted}, and torque is on; switch torque off so it can be written")]
    SettingNeedsTorqueOff {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// The control-table item.
        setting: &'static str,
        /// The value in the servo.
        found: i64,
        /// The value the config (or calibration) asks for.
        wanted: i64,
    },
    /// A servo did not take a setting written to it.
    #[error("servo {id} ({dof}): its {setting} reads {found} after {wanted} was written")]
    SettingNotTaken {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// The control-table item.
        setting: &'static str,
        /// What it reads.
        found: i64,
        /// What was written.
        wanted: i64,
    },
    /// A servo asked for a feature whose item its family does not have
    /// (a doubled joint in a family without Secondary ID, a current goal
    /// without Goal Current).
    #[error("servo {id} ({dof}): the {family} has no {item}, which {what} needs")]
    ItemNotInFamily {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// The family's name.
        family: &'static str,
        /// The item it lacks.
        item: &'static str,
        /// What needs it.
        what: &'static str,
    },
    /// An instruction the bus's family does not have
    /// ([`crate::servo::capability`]: a reboot on Feetech's STS); nothing
    /// was sent.
    #[error("the {family} has no {instruction} instruction (nothing was sent); its servos clear a hardware error by {}", .clearing.describe())]
    InstructionNotInFamily {
        /// The family's name.
        family: &'static str,
        /// The instruction asked for.
        instruction: &'static str,
        /// How this family clears a hardware error instead.
        clearing: crate::servo::FaultClearing,
    },
    /// A servo asked for an operating mode its family does not have.
    #[error("servo {id} ({dof}): the {family} has no {mode} mode")]
    ModeNotInFamily {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// The family's name.
        family: &'static str,
        /// The mode asked for.
        mode: crate::servo::OperatingMode,
    },
    /// A goal that is not a finite angle; never sent.
    #[error("DOF {dof}: goal {angle_rad} rad is not a finite angle; nothing was sent")]
    BadGoal {
        /// The DOF.
        dof: String,
        /// The angle.
        angle_rad: f64,
    },
    /// A servo's torque is off though armctl switched it on: it refused
    /// (Torque Enable reads 0 right after the write) or it went off since
    /// (another program, a power dip that restarted its firmware).
    #[error("servo {id} ({dof}): torque is off, though it was switched on{}", if *.refused { " (it refused)" } else { "" })]
    TorqueOff {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// Whether it refused the write (rather than going off later).
        refused: bool,
    },
    /// A fault stopped the arm: every servo that still answered was
    /// brought to a controlled stop ([`super::Arm::stop`]).
    #[error("{}; {}", chain_text(.cause), .halt)]
    Halted {
        /// What went wrong.
        cause: Box<ArmError>,
        /// What the stop did.
        halt: Box<Halt>,
    },
    /// A doubled joint's shadow is not set up to follow its primary.
    #[error("servo {shadow} ({dof}'s shadow): its {setting} is {found}, but to follow servo {primary} it must be {wanted}; set the shadow up to follow (torque off), or fix the config's `shadow`")]
    ShadowNotSetUp {
        /// The DOF.
        dof: String,
        /// The primary's id.
        primary: u8,
        /// The shadow's id.
        shadow: u8,
        /// The control-table item.
        setting: &'static str,
        /// Its value in the shadow.
        found: i64,
        /// The value it must have.
        wanted: i64,
    },
    /// A grip was asked of an arm with no gripper.
    #[error("the config has no [gripper]")]
    NoGripper,
    /// A reply of the wrong size.
    #[error("servo {id}: {what}: expected {expected} bytes, got {got}")]
    ShortReply {
        /// Its id.
        id: u8,
        /// Which read.
        what: &'static str,
        /// Bytes expected.
        expected: usize,
        /// Bytes received.
        got: usize,
    },
}

/// An error and its sources, joined as `anyhow` prints them (`{:#}`): the
/// cause of a halt is told whole in its one message.
fn chain_text(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

impl ArmError {
    /// The bus error kind behind this error, if one.
    pub fn kind(&self) -> Option<ErrorKind> {
        match self {
            ArmError::Bus { kind, .. } => Some(*kind),
            ArmError::Missing { .. } => Some(ErrorKind::Timeout),
            ArmError::Halted { cause, .. } => cause.kind(),
            _ => None,
        }
    }

    /// The error that started it all (for [`ArmError::Halted`], its cause).
    pub fn root(&self) -> &ArmError {
        match self {
            ArmError::Halted { cause, .. } => cause.root(),
            other => other,
        }
    }

    /// What would fix it, where there is one thing to do.
    pub fn hint(&self) -> Option<Hint> {
        match self.root() {
            ArmError::Hardware(faults) => Some(Hint::ClearFault(
                faults
                    .first()
                    .map_or(crate::servo::FaultClearing::Reboot, |f| f.clearing),
            )),
            ArmError::LimitsNeedTorqueOff { .. } | ArmError::SettingNeedsTorqueOff { .. } => {
                Some(Hint::TorqueOff)
            }
            ArmError::ShadowNotSetUp { dof, .. } => Some(Hint::SetUp { dof: dof.clone() }),
            ArmError::InstructionNotInFamily { clearing, .. } => Some(Hint::ClearFault(*clearing)),
            _ => None,
        }
    }

    /// The servo to blame, where one is (for a hardware error on several,
    /// the first named).
    pub fn servo_id(&self) -> Option<u8> {
        match self.root() {
            ArmError::Missing { id, .. }
            | ArmError::ModelMismatch { id, .. }
            | ArmError::LimitsNeedTorqueOff { id, .. }
            | ArmError::SettingNeedsTorqueOff { id, .. }
            | ArmError::SettingNotTaken { id, .. }
            | ArmError::TorqueOff { id, .. }
            | ArmError::ModeNotInFamily { id, .. }
            | ArmError::ItemNotInFamily { id, .. }
            | ArmError::ShortReply { id, .. } => Some(*id),
            ArmError::ShadowNotSetUp { shadow, .. } => Some(*shadow),
            ArmError::Hardware(faults) => faults.first().map(|f| f.id),
            ArmError::Bus { id, .. } => *id,
            ArmError::BadGoal { .. }
            | ArmError::Halted { .. }
            | ArmError::NoGripper
            | ArmError::InstructionNotInFamily { .. } => None,
        }
    }

    /// Whether a servo is to blame: one missing, silent or garbled after
    /// the retries, the wrong model, a hardware error, torque off, limits
    /// not writable. The rest (a port that failed, a bad goal) is not.
    pub fn is_servo_fault(&self) -> bool {
        match self.root() {
            ArmError::Missing { .. }
            | ArmError::ModelMismatch { .. }
            | ArmError::Hardware(_)
            | ArmError::LimitsNeedTorqueOff { .. }
            | ArmError::SettingNeedsTorqueOff { .. }
            | ArmError::SettingNotTaken { .. }
            | ArmError::TorqueOff { .. }
            | ArmError::ShadowNotSetUp { .. }
            | ArmError::ModeNotInFamily { .. }
            | ArmError::ItemNotInFamily { .. }
            | ArmError::ShortReply { .. } => true,
            ArmError::Bus { id, kind, .. } => id.is_some() && *kind != ErrorKind::Io,
            ArmError::BadGoal { .. }
            | ArmError::Halted { .. }
            | ArmError::NoGripper
            | ArmError::InstructionNotInFamily { .. } => false,
        }
    }
}
