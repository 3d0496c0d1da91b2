//! The gripper on the arm's bus: set up at [`Arm::attach_gripper`], watched
//! with the other servos (the health check, torque, safe start), moved by
//! [`Arm::grip`] and followed by [`Arm::wait_grip`].

use super::{decoded_in, Arm, ArmError};
use crate::servo::bus::ServoBus;
use crate::servo::gripper::{GripOutcome, GripperServo};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Within this many ticks of its goal the gripper has arrived.
const ARRIVED_TICKS: i64 = 10;
/// Stopped short of its goal with at least this share of the Goal Current
/// (or of full load), the gripper holds an object.
const HOLDING_SHARE: f64 = 0.8;
/// How often [`Arm::wait_grip`] reads the gripper.
const GRIP_POLL: Duration = Duration::from_millis(10);

impl<B: ServoBus> Arm<B> {
    /// Adds the gripper: pings it (the model checked), sets its Drive Mode,
    /// Operating Mode and Homing Offset (torque off, as for the arm's
    /// servos), writes its Min/Max Position Limit (its range), Goal
    /// Current and the arm's motion profile, and watches it from then on
    /// with the arm's servos.
    pub fn attach_gripper(&mut self, gripper: GripperServo) -> Result<(), ArmError> {
        let id = gripper.spec.id;
        let name = gripper.name.clone();
        let ping = self.retry("ping of the gripper", None, |b| b.ping(id))?;
        if ping.data.model != gripper.spec.model.model_number() {
            return Err(ArmError::ModelMismatch {
                id,
                dof: name,
                expected: gripper.spec.model.name().to_string(),
                expected_number: gripper.spec.model.model_number(),
                found: ping.data.model,
            });
        }
        self.watched.push(id);
        self.firmware.push(ping.data.firmware);
        self.gripper = Some(gripper.clone());
        self.fast = self.fast && self.supports_fast_sync_read();
        // Its torque, then its EEPROM settings and range: as connect does
        // for the arm's servos.
        self.health_of(&[id])?;
        let eeprom = self.read_block_of(
            "sync read of Drive Mode … Min Position Limit",
            &[id],
            self.table.eeprom_block(),
        )?;
        let kept = [super::connect::Kept {
            id,
            name: name.clone(),
            spec: gripper.spec.clone(),
        }];
        self.ensure_settings(&kept, &eeprom)?;
        let t = self.table;
        let range = gripper.range_ticks();
        if self.limits_differ(&eeprom, id, &name, range)? {
            for (address, data) in t.limits_writes(range) {
                self.write_eeprom_one(
                    "write of the gripper's position limits",
                    id,
                    address,
                    &data,
                )?;
            }
        }
        if let Some(units) = gripper.current_limit_units {
            self.write_goal_current(id, units)?;
        }
        // The arm's motion profile, so the gripper moves smoothly too (at
        // the factory's Profile Velocity 0 it would jump to its velocity
        // limit) and a stop brings it to rest as fast as the arm.
        for (address, data) in self.profile_writes() {
            self.retry("write of the gripper's motion profile", None, |b| {
                b.write(id, address, &data)
            })?;
        }
        Ok(())
    }

    /// The gripper, if one is attached.
    pub fn gripper(&self) -> Option<&GripperServo> {
        self.gripper.as_ref()
    }

    fn write_goal_current(&mut self, id: u8, units: i64) -> Result<(), ArmError> {
        self.write_goal_current_of(id, "gripper", units)
    }

    /// Writes servo `id`'s Goal Current (the current it presses or holds
    /// with in current-based position control), `dof` naming it.
    pub(super) fn write_goal_current_of(
        &mut self,
        id: u8,
        dof: &str,
        units: i64,
    ) -> Result<(), ArmError> {
        let t = self.table;
        let Some(item) = t.goal_current else {
            return Err(ArmError::ItemNotInFamily {
                id,
                dof: dof.into(),
                family: t.family,
                item: "Goal Current",
                what: "a current limit",
            });
        };
        let data = item.encode(units);
        self.retry("write of Goal Current", None, |b| {
            b.write(id, item.address, &data)
        })?;
        Ok(())
    }

    /// Sends the gripper to `goal_ticks`, clamped into its range, pressing
    /// with `current_units` (the configured Goal Current when `None`).
    /// Returns the ticks sent. Refused while a servo reports a hardware
    /// error, and when no gripper is attached.
    pub fn grip(&mut self, goal_ticks: i64, current_units: Option<i64>) -> Result<i64, ArmError> {
        if !self.faults.is_empty() {
            return Err(ArmError::Hardware(self.faults.clone()));
        }
        let g = self.gripper.clone().ok_or(ArmError::NoGripper)?;
        let (lo, hi) = g.range_ticks();
        let goal = goal_ticks.clamp(lo, hi);
        // Only current-based position control grips with a current.
        let pressing = current_units
            .or(g.current_limit_units)
            .filter(|_| g.current_limit_units.is_some());
        if let Some(units) = pressing {
            self.write_goal_current(g.spec.id, units)?;
        }
        self.gripper_current = pressing;
        self.restore_profiles()?;
        let item = self.table.goal_position;
        let data = item.encode(goal);
        self.retry("write of the gripper's Goal Position", None, |b| {
            b.write(g.spec.id, item.address, &data)
        })?;
        self.gripper_goal = Some(goal);
        Ok(goal)
    }

    /// Follows the gripper until it arrives or holds an object, the
    /// timeout passes or `stop` is raised; reads it every 10 ms and the
    /// health of every servo every 50 ms, and stops everything on a fault.
    pub fn wait_grip(
        &mut self,
        timeout: Duration,
        stop: &AtomicBool,
    ) -> Result<GripOutcome, ArmError> {
        let g = self.gripper.clone().ok_or(ArmError::NoGripper)?;
        let goal = self.gripper_goal.unwrap_or(g.open_ticks);
        let t = self.table;
        // Moving, Present Position and Present Current or Load, one transfer.
        let (address, length) =
            crate::servo::ControlTable::covering(&[t.moving, t.present_position, t.present_load]);
        let start = Instant::now();
        let mut checked = start;
        let id = g.spec.id;
        loop {
            if stop.load(Ordering::Relaxed) {
                self.stop()?;
                return Ok(GripOutcome::Interrupted);
            }
            let block =
                match self.retry("read of the gripper", None, |b| b.read(id, address, length)) {
                    Ok(b) => b,
                    Err(e) => {
                        let e = self.as_missing(e);
                        return Err(self.halt_for(e));
                    }
                };
            if block.alert || checked.elapsed() >= super::HEALTH_CHECK_PERIOD {
                checked = Instant::now();
                if let Err(e) = self.check_health() {
                    return Err(self.halt_for(e));
                }
            }
            let moving = decoded_in(t.moving, id, address, &block.data)? != 0;
            let position = decoded_in(t.present_position, id, address, &block.data)?;
            let current = decoded_in(t.present_load, id, address, &block.data)?;
            if !moving {
                if (position - goal).abs() <= ARRIVED_TICKS {
                    return Ok(if goal == g.open_ticks {
                        GripOutcome::Open
                    } else if goal == g.closed_ticks {
                        GripOutcome::Closed
                    } else {
                        GripOutcome::Arrived
                    });
                }
                // Present Load without current sensing: 1000 is full load.
                let full = self.gripper_current.unwrap_or(1000) as f64;
                if current.abs() as f64 >= HOLDING_SHARE * full {
                    return Ok(GripOutcome::Holding {
                        position_ticks: position,
                        current_units: current,
                    });
                }
            }
            if start.elapsed() > timeout {
                self.stop()?;
                return Ok(GripOutcome::TimedOut);
            }
            std::thread::sleep(GRIP_POLL);
        }
    }
}
