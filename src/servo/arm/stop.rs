//! The controlled stop (IEC 60204-1 category 2): every moving servo
//! decelerates to rest along its way and holds there, never turning back.
//!
//! One Sync Read of Present Velocity and Present Position, one Sync Write of
//! Profile Acceleration, Profile Velocity and Goal Position per servo (the
//! point where it comes to rest braking at the stop deceleration, from
//! [`stopping_point`]), then reads until every servo is seen at rest, and the
//! motion profile put back. Writing Goal Position := Present Position
//! instead would make a servo moving at its profile velocity brake at its
//! (gentler) Profile Acceleration, overshoot by v²/2a and come back.

use super::{Arm, ArmError};
use crate::servo::bus::{ErrorKind, ServoBus};
use crate::servo::bus::{SyncReplies, SyncWrite};
use crate::servo::stopping::{stopping_point, StopProfile};
use crate::servo::ControlTable;
use std::time::{Duration, Instant};

/// How often a stop reads the servos while it waits for rest.
const REST_POLL: Duration = Duration::from_millis(5);
/// How long past the longest braking time a stop waits to see rest
/// before it names the servos still moving.
const REST_MARGIN: Duration = Duration::from_millis(250);
/// Reads in a row with Present Velocity 0 that count as rest for a servo
/// whose Moving flag stays up (held against an obstacle, say).
const STILL_READS: u8 = 3;

/// What stopping the arm did.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Halt {
    /// The servos given the point where they come to rest as their goal.
    pub held: Vec<u8>,
    /// The servos that could not be read (silent, or garbled after the
    /// retries), so not stopped: they keep their last goal.
    pub not_held: Vec<u8>,
    /// Of `held`, those that were moving when the stop began.
    pub moving: Vec<u8>,
    /// Of `held`, those not seen at rest by the deadline (still moving, or
    /// no longer answering).
    pub not_at_rest: Vec<u8>,
    /// The stop's deceleration, degrees per second² of the servo shaft
    /// (servos near a limit brake harder, to stop at it).
    pub deceleration_dps2: f64,
    /// From the stop's Sync Write until every held servo was seen at rest,
    /// milliseconds; `None` when some were not.
    pub rest_after_ms: Option<f64>,
}

impl Halt {
    /// Whether every servo that was read came to rest.
    pub fn at_rest(&self) -> bool {
        self.not_at_rest.is_empty()
    }
}

impl std::fmt::Display for Halt {
    /// "the arm decelerated to rest in 96 ms at 923 °/s² (servos 1, 2
    /// held)", with the servos that could not be read or stopped.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ids = |ids: &[u8]| ids.iter().map(u8::to_string).collect::<Vec<_>>().join(", ");
        let servos = |ids: &[u8]| if ids.len() == 1 { "servo" } else { "servos" };
        if self.held.is_empty() {
            f.write_str("no servo could be stopped")?;
        } else if self.moving.is_empty() {
            write!(
                f,
                "the arm was at rest and holds there ({} {} held)",
                servos(&self.held),
                ids(&self.held)
            )?;
        } else {
            match self.rest_after_ms {
                Some(ms) => write!(f, "the arm decelerated to rest in {ms:.0} ms")?,
                None => f.write_str("the arm was decelerated")?,
            }
            write!(
                f,
                " at {:.0} °/s² ({} {} held)",
                self.deceleration_dps2,
                servos(&self.held),
                ids(&self.held)
            )?;
        }
        if !self.not_at_rest.is_empty() {
            write!(
                f,
                "; {} {} not seen at rest",
                servos(&self.not_at_rest),
                ids(&self.not_at_rest)
            )?;
        }
        if !self.not_held.is_empty() {
            let (verb, goal) = if self.not_held.len() == 1 {
                ("keeps its", "goal")
            } else {
                ("keep their", "goals")
            };
            write!(
                f,
                "; {} {} could not be read and {verb} last {goal}",
                servos(&self.not_held),
                ids(&self.not_held)
            )?;
        }
        Ok(())
    }
}

impl<B: ServoBus> Arm<B> {
    /// The controlled stop: every servo driven (the arm's and the
    /// gripper) decelerates to rest along its way at the stop deceleration
    /// ([`super::ArmOptions::stop_deceleration`]; harder where a limit is
    /// nearer than its stopping distance, so no goal is ever outside a
    /// limit) and holds there; a servo at rest keeps its position. Reads
    /// until each is seen at rest (or names those that were not), then puts
    /// the motion profile back. Servos that cannot be read are left out
    /// (and listed), so one dead servo does not keep the others moving.
    /// Fails only if the goals cannot be sent.
    pub fn stop(&mut self) -> Result<Halt, ArmError> {
        let ids = self.driven_ids();
        let halt = self.stop_servos(&ids)?;
        self.last_stop = Some(halt.clone());
        Ok(halt)
    }

    /// What the last [`Arm::stop`] did (also when [`Arm::wait`] or
    /// [`Arm::halt_for`] stopped the arm), if the arm was stopped.
    pub fn last_stop(&self) -> Option<&Halt> {
        self.last_stop.as_ref()
    }

    /// Stops the arm because of `cause` (see [`Arm::stop`]) and returns the
    /// error to report: the cause, with what the stop did.
    pub fn halt_for(&mut self, cause: ArmError) -> ArmError {
        let halt = match self.stop() {
            Ok(h) => h,
            Err(_) => Halt {
                not_held: self.driven_ids(),
                ..Halt::default()
            },
        };
        ArmError::Halted {
            cause: Box::new(cause),
            halt: Box::new(halt),
        }
    }

    /// [`Arm::stop`] for the servos `ids`.
    fn stop_servos(&mut self, ids: &[u8]) -> Result<Halt, ArmError> {
        let t = self.table;
        let profile = StopProfile::new(t, self.options.stop_deceleration);
        let mut halt = Halt {
            deceleration_dps2: f64::from(profile.deceleration_units)
                * t.dps2_per_acceleration_unit(),
            ..Halt::default()
        };
        // Goal Position too: a servo never goes past the goal it is heading
        // for, so neither does its stop.
        let (address, length) =
            ControlTable::covering(&[t.goal_position, t.present_velocity, t.present_position]);
        let began = Instant::now();
        halt.not_held = self.read_answering(
            "sync read of Goal Position, Present Velocity and Present Position",
            ids,
            address,
            length,
        )?;
        // The goal reaches a servo about one read's time after it was
        // sampled: that far it goes on at its speed.
        let lead_s = began.elapsed().as_secs_f64();
        let present = std::mem::take(&mut self.replies);
        let (writes, braking_s) = self.plan_stop(&present, address, lead_s, &profile, &mut halt);
        self.replies = present;
        if halt.held.is_empty() {
            return Ok(halt);
        }
        let held = halt.held.clone();
        for (address, length, wire) in &writes {
            self.retry(
                "sync write of the stop (Profile Acceleration, Velocity, Goal Position)",
                None,
                |b| {
                    b.sync_write(SyncWrite {
                        ids: &held,
                        address: *address,
                        length: *length,
                        data: wire,
                    })
                },
            )?;
        }
        let sent = Instant::now();
        let deadline = sent + Duration::from_secs_f64(braking_s) + REST_MARGIN;
        halt.not_at_rest = self.wait_for_rest(&halt.moving, deadline);
        if halt.not_at_rest.is_empty() {
            halt.rest_after_ms = Some(sent.elapsed().as_secs_f64() * 1000.0);
        }
        self.restore_acceleration_after(&halt)?;
        self.profile_pending = !halt.not_at_rest.is_empty();
        Ok(halt)
    }

    /// The stop's writes for the servos read (`present`, the block at
    /// `address` read `lead_s` ago): per write of the family's stop, every
    /// held servo's bytes in turn, and the longest braking time. Each
    /// servo read goes to `halt` as held (and moving, where it brakes), or
    /// as not held where its reply lacked an item.
    fn plan_stop(
        &self,
        present: &SyncReplies,
        address: u16,
        lead_s: f64,
        profile: &StopProfile,
        halt: &mut Halt,
    ) -> (Vec<(u16, u16, Vec<u8>)>, f64) {
        let t = self.table;
        // Per write of the stop (one in the X series and Feetech's), every
        // held servo's bytes for it, in turn.
        let mut writes: Vec<(u16, u16, Vec<u8>)> = Vec::new();
        let mut braking_s: f64 = 0.0;
        for r in present.iter() {
            let Some(limits) = self.limits_of(r.id) else {
                continue;
            };
            let velocity = ControlTable::value_in(t.present_velocity, address, r.data);
            let position = ControlTable::value_in(t.present_position, address, r.data);
            let (Some(velocity), Some(position)) = (velocity, position) else {
                halt.not_held.push(r.id);
                continue;
            };
            let heading = ControlTable::value_in(t.goal_position, address, r.data);
            let s = stopping_point(position, velocity, lead_s, limits, heading, profile);
            let (acceleration, profile_velocity) = self.profile();
            let servo_writes = t.stop_writes(
                s.acceleration_units.map_or(acceleration, i64::from),
                profile_velocity,
                s.goal_ticks,
            );
            for (k, (address, bytes)) in servo_writes.into_iter().enumerate() {
                if writes.len() <= k {
                    let length = u16::try_from(bytes.len()).unwrap_or(u16::MAX);
                    writes.push((address, length, Vec::new()));
                }
                writes[k].2.extend_from_slice(&bytes);
            }
            if s.acceleration_units.is_some() {
                halt.moving.push(r.id);
            }
            braking_s = braking_s.max(s.braking_s);
            halt.held.push(r.id);
        }
        (writes, braking_s)
    }

    /// Puts the configured Profile Acceleration back on the servos the
    /// stop braked that were seen at rest (at rest it changes no motion;
    /// the next move has the configured profile).
    fn restore_acceleration_after(&mut self, halt: &Halt) -> Result<(), ArmError> {
        let rested: Vec<u8> = halt
            .moving
            .iter()
            .copied()
            .filter(|id| !halt.not_at_rest.contains(id))
            .collect();
        if !rested.is_empty() {
            let item = self.table.profile_acceleration;
            self.wire.clear();
            let (acceleration, _) = self.profile();
            for _ in &rested {
                item.encode_into(acceleration, &mut self.wire);
            }
            self.sync_write_all(
                "sync write of Profile Acceleration after the stop",
                item.address,
                item.size,
                &rested,
            )?;
        }
        Ok(())
    }

    /// Reads `ids` (Moving and Present Velocity) every 5 ms until each has
    /// been seen at rest or `deadline` passes; returns those never seen at
    /// rest. At rest: Moving 0 with Present Velocity 0, or Present Velocity
    /// 0 for three reads in a row (a servo stalled on an obstacle keeps its
    /// Moving flag).
    fn wait_for_rest(&mut self, ids: &[u8], deadline: Instant) -> Vec<u8> {
        let t = self.table;
        let (address, length) = ControlTable::span(t.moving, t.present_velocity);
        let mut still = vec![0u8; ids.len()];
        let mut resting = vec![false; ids.len()];
        loop {
            let mut answering = ids.to_vec();
            answering.retain(|id| {
                ids.iter()
                    .position(|i| i == id)
                    .is_some_and(|k| !resting[k])
            });
            if answering.is_empty() {
                return Vec::new();
            }
            if Instant::now() >= deadline {
                return answering;
            }
            std::thread::sleep(REST_POLL);
            if self
                .read_answering("sync read of Moving", &answering, address, length)
                .is_err()
            {
                continue;
            }
            for r in self.replies.iter() {
                let Some(k) = ids.iter().position(|&i| i == r.id) else {
                    continue;
                };
                let moving = ControlTable::value_in(t.moving, address, r.data);
                let velocity = ControlTable::value_in(t.present_velocity, address, r.data);
                if velocity == Some(0) {
                    still[k] = still[k].saturating_add(1);
                } else {
                    still[k] = 0;
                }
                resting[k] |= (moving == Some(0) && velocity == Some(0)) || still[k] >= STILL_READS;
            }
        }
    }

    /// One multi-servo read of `ids` into `self.replies`, leaving out the
    /// servos that cannot be read (silent, garbled after the retries), which
    /// it returns. Fails only on a port error.
    pub(super) fn read_answering(
        &mut self,
        op: &str,
        ids: &[u8],
        address: u16,
        length: u16,
    ) -> Result<Vec<u8>, ArmError> {
        let mut readable = ids.to_vec();
        let mut unread = Vec::new();
        loop {
            if readable.is_empty() {
                self.replies.clear();
                return Ok(unread);
            }
            match self.sync_read_of(op, &readable, address, length) {
                Ok(()) => return Ok(unread),
                // That one cannot be read: read the others without it.
                Err(ArmError::Bus {
                    id: Some(id), kind, ..
                }) if kind != ErrorKind::Io && readable.contains(&id) => {
                    readable.retain(|&r| r != id);
                    unread.push(id);
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// The motion profile every driven servo is given, units: Profile
    /// Acceleration and Profile Velocity.
    fn profile(&self) -> (i64, i64) {
        (
            i64::from(self.options.profile_acceleration),
            i64::from(self.options.profile_velocity),
        )
    }
}
