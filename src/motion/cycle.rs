//! The control cycle: the one loop every front end moves an arm with
//! (teleop, streams of targets, lines, replay, `serve`, the panel).
//!
//! Each cycle, in this order: wait for its due time (paced at a rate, or
//! at once: as fast as the bus allows); read the arm (one multi-servo read
//! of position, velocity and current, every cycle or on a schedule the
//! caller sets); hand the reading to the caller's update, which may send
//! one goal through the safe path (keep-out zones, clamps, limits: the
//! [`Mover`]'s); the health check on its schedule. A stop flag any thread
//! can raise ends it with a controlled stop, as does the update asking for
//! one and any error of the arm, which also names the arm and the servo.
//! The cycle keeps its timing ([`CycleStats`]: cycle time and lateness,
//! median, p99, p99.9, late cycles) and allocates nothing once running.
//!
//! A front end that shows faults and lets a person clear them (the panel)
//! keeps its loop through a servo's fault ([`Cycle::riding_out_servo_faults`]):
//! the arm is stopped as always, the fault handed to the next update, and
//! the loop goes on; any other failure still ends it.
//!
//! A paced loop may also be woken between cycles ([`Cycle::woken_by`]):
//! a target that arrives from the network is then sent the moment it
//! arrives, not up to a period later. The update runs on the last reading
//! ([`Io::is_due`] is false), under the same one-goal rule; the cycle that
//! is due still runs on time.
//!
//! What the cycle must never know: where goals come from (a leader, a
//! file, a socket), or how a front end shows its figures.

use super::cycle_stats::CycleStats;
use super::error::MoveError;
use super::mover::Mover;
use super::pace::Pace;
use super::wake::Wake;
use crate::config::ArmConfig;
use crate::ik::{Goal, Solution};
use crate::servo::{ArmError, MotionReading, ServoBus, Vitals, HEALTH_CHECK_PERIOD};
use crate::skeleton::JointAngles;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the update wants after its cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Run the next cycle.
    Continue,
    /// The loop's work is done: end it, the arm left as it is (moving to
    /// its last goal; the caller waits for it or stops it).
    Finish,
    /// End it with a controlled stop (the update met an error of its own:
    /// a leader lost, a source that failed).
    Stop,
}

/// How a loop ended, when no error of the arm ended it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// The update said [`Flow::Finish`].
    Finished,
    /// The stop flag was raised, or the update said [`Flow::Stop`]: the
    /// arm came to a controlled stop.
    Stopped,
}

/// Why a goal of one cycle was not sent.
#[derive(Debug)]
pub enum NotSent {
    /// Refused before anything was sent (a keep-out zone, a target the
    /// solver cannot work on); the arm is as it was, the loop goes on.
    Goal(MoveError),
    /// A goal was sent this cycle already: one write a cycle.
    AlreadySent,
    /// The servos failed: the arm was stopped, and the loop ends with the
    /// error when the update returns.
    Failed,
}

/// An error of the arm that ended a loop (the arm was brought to a
/// controlled stop), with the arm's name.
#[derive(Debug, thiserror::Error)]
#[error("{}{error}", if .arm.is_empty() { String::new() } else { format!("{}: ", .arm) })]
pub struct CycleError {
    /// The arm's name as the loop was given it (empty for a lone arm).
    pub arm: String,
    /// What failed; a servo's error names the servo.
    #[source]
    pub error: MoveError,
}

/// A goal solved and sent by [`Io::send_goal`].
#[derive(Debug, Clone)]
pub struct GoalSent {
    /// The answer sent.
    pub solution: Solution,
    /// The solve's time, µs.
    pub solve_us: f64,
    /// The goals clamped.
    pub clamped: usize,
}

/// The loop: its pace, its schedules, its stop flag and its figures.
#[derive(Debug)]
pub struct Cycle {
    period: Option<Duration>,
    read_every: Duration,
    health_every: Duration,
    stop: Arc<AtomicBool>,
    arm: String,
    stats: CycleStats,
    reading: MotionReading,
    /// The temperatures and supply, when the loop reads them too.
    vitals: Option<Vitals>,
    wake: Option<Arc<Wake>>,
    ride_out: bool,
    /// A servo's fault the loop rode out, for the next update.
    fault: Option<ArmError>,
}

impl Cycle {
    /// A loop paced at `rate_hz` cycles a second (a rate that is not above
    /// 0 and finite runs unpaced).
    pub fn paced(rate_hz: f64) -> Cycle {
        let period =
            (rate_hz.is_finite() && rate_hz > 0.0).then(|| Duration::from_secs_f64(1.0 / rate_hz));
        Cycle {
            period,
            read_every: Duration::ZERO,
            health_every: HEALTH_CHECK_PERIOD,
            stop: Arc::new(AtomicBool::new(false)),
            arm: String::new(),
            stats: CycleStats::default(),
            reading: MotionReading::default(),
            vitals: None,
            wake: None,
            ride_out: false,
            fault: None,
        }
    }

    /// A loop that runs each cycle as soon as the last has ended: as fast
    /// as the bus allows.
    pub fn unpaced() -> Cycle {
        Cycle::paced(f64::INFINITY)
    }

    /// Reads the arm at most this often (every cycle: zero, the default).
    /// A loop at the bus's own ceiling that needs the arm's positions only
    /// now and then gives the bus back the read's time.
    pub fn reading_every(mut self, every: Duration) -> Cycle {
        self.read_every = every;
        self
    }

    /// Obeys `stop` (raised by any thread: a signal, another arm's loop
    /// that failed, a binding's `stop()`).
    pub fn with_stop(mut self, stop: Arc<AtomicBool>) -> Cycle {
        self.stop = stop;
        self
    }

    /// Lets `wake` run the update between cycles (paced loops only): each
    /// time another thread raises it, the update runs at once on the last
    /// reading, with [`Io::is_due`] false, and may send a goal.
    pub fn woken_by(mut self, wake: Arc<Wake>) -> Cycle {
        self.wake = Some(wake);
        self
    }

    /// Reads the servos' temperatures and supply with their motion
    /// ([`Io::vitals`]), as a front end that shows them needs.
    pub fn reading_vitals(mut self) -> Cycle {
        self.vitals = Some(Vitals::default());
        self
    }

    /// Keeps the loop through a servo's fault: the arm stopped (as the
    /// mover stops it on any fault), the fault handed to the next update
    /// ([`Io::fault`]), the loop going on so a person can see it and clear
    /// it. Failures that are not a servo's (the bus gone) still end it.
    pub fn riding_out_servo_faults(mut self) -> Cycle {
        self.ride_out = true;
        self
    }

    /// Names the arm in its errors (a pair's label, a fleet's arm).
    pub fn named(mut self, arm: &str) -> Cycle {
        self.arm = arm.to_string();
        self
    }

    /// The stop flag: raise it to end the loop with a controlled stop.
    pub fn stop_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.stop)
    }

    /// The period, when paced.
    pub fn period(&self) -> Option<Duration> {
        self.period
    }

    /// The timing so far (over every [`Cycle::run`] of this loop).
    pub fn stats(&self) -> &CycleStats {
        &self.stats
    }

    /// The last reading of the arm.
    pub fn reading(&self) -> &MotionReading {
        &self.reading
    }

    /// Runs cycles on `mover`'s arm until the update says otherwise, the
    /// stop flag is raised or the arm fails; see the module's text for one
    /// cycle's order. A failure of the arm has stopped it.
    pub fn run<B: ServoBus>(
        &mut self,
        mover: &mut Mover<'_, B>,
        update: impl FnMut(&mut Io<'_, '_, B>) -> Flow,
    ) -> Result<Ended, CycleError> {
        self.run_until(mover, &AtomicBool::new(false), update)
    }

    /// [`Cycle::run`], obeying `stop` as well as its own flag (a flag the
    /// caller holds: a signal's, a binding's).
    pub fn run_until<B: ServoBus>(
        &mut self,
        mover: &mut Mover<'_, B>,
        stop: &AtomicBool,
        mut update: impl FnMut(&mut Io<'_, '_, B>) -> Flow,
    ) -> Result<Ended, CycleError> {
        let started = Instant::now();
        let mut pace = Pace::new(self.period);
        let mut last_health = started;
        let mut last_read: Option<Instant> = None;
        let mut index = 0u64;
        loop {
            if self.stop.load(Ordering::Relaxed) || stop.load(Ordering::Relaxed) {
                return self.stop_arm(mover);
            }
            if pace.wait(self.wake.as_deref(), &mut self.stats) {
                // Woken between cycles: the update on the last reading.
                let mut io = Io {
                    mover: &mut *mover,
                    reading: last_read.map(|_| &self.reading),
                    vitals: self.vitals.as_ref(),
                    fault: None,
                    fresh: false,
                    due: false,
                    index,
                    elapsed: started.elapsed(),
                    sent: false,
                    failure: None,
                };
                let flow = update(&mut io);
                if let Some(e) = io.failure.take() {
                    self.ride_out_or(e)?;
                }
                match flow {
                    Flow::Continue => continue,
                    Flow::Finish => return Ok(Ended::Finished),
                    Flow::Stop => return self.stop_arm(mover),
                }
            }
            let began = Instant::now();
            let fresh = self.read_if_due(mover, began, &mut last_read)?;
            let fault = self.fault.take();
            let mut io = Io {
                mover: &mut *mover,
                reading: last_read.map(|_| &self.reading),
                vitals: self.vitals.as_ref(),
                fault: fault.as_ref(),
                fresh,
                due: true,
                index,
                elapsed: began.duration_since(started),
                sent: false,
                failure: None,
            };
            let flow = update(&mut io);
            if let Some(e) = io.failure.take() {
                self.ride_out_or(e)?;
            }
            if last_health.elapsed() >= self.health_every {
                last_health = Instant::now();
                if let Err(e) = mover.check_health() {
                    self.ride_out_or(MoveError::Arm(e))?;
                }
            }
            self.stats.cycle.add(began.elapsed());
            index += 1;
            match flow {
                Flow::Continue => {}
                Flow::Finish => return Ok(Ended::Finished),
                Flow::Stop => return self.stop_arm(mover),
            }
            pace.advance();
        }
    }

    /// Reads the arm (its vitals too, when asked) if a read is due by the
    /// schedule; whether it read. A failed read the loop rides out leaves
    /// the last reading.
    fn read_if_due<B: ServoBus>(
        &mut self,
        mover: &mut Mover<'_, B>,
        began: Instant,
        last_read: &mut Option<Instant>,
    ) -> Result<bool, CycleError> {
        if last_read.is_some_and(|t| began.duration_since(t) < self.read_every) {
            return Ok(false);
        }
        let read = match self.vitals.as_mut() {
            Some(vitals) => mover.read_live_into(&mut self.reading, vitals),
            None => mover.read_motion_into(&mut self.reading),
        };
        match read {
            Ok(()) => {
                *last_read = Some(began);
                Ok(true)
            }
            Err(e) => self.ride_out_or(MoveError::Arm(e)).map(|()| false),
        }
    }

    fn stop_arm<B: ServoBus>(&self, mover: &mut Mover<'_, B>) -> Result<Ended, CycleError> {
        match mover.stop() {
            Ok(_) => Ok(Ended::Stopped),
            Err(e) => Err(self.failed(MoveError::Arm(e))),
        }
    }

    /// A failure of the arm: kept for the next update when the loop rides
    /// out servo faults and it is one, else the loop's end.
    fn ride_out_or(&mut self, error: MoveError) -> Result<(), CycleError> {
        match error {
            MoveError::Arm(e) if self.ride_out && e.is_servo_fault() => {
                self.fault = Some(e);
                Ok(())
            }
            other => Err(self.failed(other)),
        }
    }

    fn failed(&self, error: MoveError) -> CycleError {
        CycleError {
            arm: self.arm.clone(),
            error,
        }
    }
}

/// One cycle's view of the arm, for the update: this cycle's reading, where
/// the arm was sent last, and one goal to send through the safe path.
pub struct Io<'a, 'c, B: ServoBus> {
    mover: &'a mut Mover<'c, B>,
    reading: Option<&'a MotionReading>,
    vitals: Option<&'a Vitals>,
    fault: Option<&'a ArmError>,
    fresh: bool,
    due: bool,
    index: u64,
    elapsed: Duration,
    sent: bool,
    failure: Option<MoveError>,
}

impl<'c, B: ServoBus> Io<'_, 'c, B> {
    /// Sends `angles` joint by joint: refused if it enters a keep-out zone,
    /// clamped to every limit, one Sync Write. The goals clamped.
    pub fn send(&mut self, angles: &JointAngles) -> Result<usize, NotSent> {
        self.claim()?;
        let sent = self
            .mover
            .move_joints(angles)
            .map(|sent| sent.goals().iter().filter(|g| g.clamped).count());
        sent.map_err(|e| self.judge(e, true))
    }

    /// Solves `goal` from where the arm was sent last (keeping out of the
    /// zones) and sends the answer, as [`Mover::move_to`].
    pub fn send_goal(&mut self, goal: Goal) -> Result<GoalSent, NotSent> {
        self.claim()?;
        let sent = self.mover.move_to(goal).map(|m| GoalSent {
            clamped: m.sent.goals().iter().filter(|g| g.clamped).count(),
            solution: m.solution,
            solve_us: m.solve_us,
        });
        sent.map_err(|e| self.judge(e, true))
    }

    /// What [`Io::send_goal`] would send for `goal`, solved from where the
    /// arm was sent last (keeping out of the zones), without sending it.
    pub fn solve(&mut self, goal: Goal) -> Result<Solution, MoveError> {
        self.mover.solve(goal).map(|(solution, _)| solution)
    }

    /// Sends the gripper to `ticks` (clamped into its range; torque on it
    /// first, the first time). Not counted as the cycle's goal: the
    /// gripper is a servo of its own.
    pub fn grip(&mut self, ticks: i64) -> Result<(), NotSent> {
        self.mover.grip(ticks).map_err(|e| self.judge(e, false))
    }

    /// This cycle's reading of the arm, or the last one when it is not
    /// read every cycle (`None` before the first).
    pub fn reading(&self) -> Option<&MotionReading> {
        self.reading
    }

    /// The temperatures and supply of the last read, when the loop reads
    /// them ([`Cycle::reading_vitals`]).
    pub fn vitals(&self) -> Option<&Vitals> {
        self.vitals
    }

    /// A servo's fault the loop rode out since the last update (its read
    /// this cycle, or the last cycle's goal or health check): the arm was
    /// stopped. Only with [`Cycle::riding_out_servo_faults`].
    pub fn fault(&self) -> Option<&ArmError> {
        self.fault
    }

    /// The failure a goal of this cycle met (the arm stopped), if one did.
    pub fn failure(&self) -> Option<&MoveError> {
        self.failure.as_ref()
    }

    /// The mover, for what is not a goal: a stop, torque, clearing a fault,
    /// a front end's own reads. A goal goes through [`Io::send`],
    /// [`Io::send_goal`] or [`Io::grip`], the cycle's one write.
    pub fn mover_mut(&mut self) -> &mut Mover<'c, B> {
        self.mover
    }

    /// Whether the arm was read this cycle.
    pub fn read_this_cycle(&self) -> bool {
        self.fresh
    }

    /// Whether this is a cycle at its due time; false when the loop's
    /// wake ran the update between cycles ([`Cycle::woken_by`]).
    pub fn is_due(&self) -> bool {
        self.due
    }

    /// Where the arm was sent last: the next solve starts here.
    pub fn sent(&self) -> &JointAngles {
        self.mover.current()
    }

    /// Whether a goal was sent this cycle.
    pub fn has_sent(&self) -> bool {
        self.sent
    }

    /// The cycle's number, from 0.
    pub fn index(&self) -> u64 {
        self.index
    }

    /// From the loop's start to this cycle's.
    pub fn elapsed(&self) -> Duration {
        self.elapsed
    }

    /// The arm's config.
    pub fn config(&self) -> &ArmConfig {
        self.mover.config()
    }

    /// The mover, to read what it knows (its chain, its options).
    pub fn mover(&self) -> &Mover<'c, B> {
        self.mover
    }

    fn claim(&mut self) -> Result<(), NotSent> {
        if self.sent {
            return Err(NotSent::AlreadySent);
        }
        self.sent = true;
        Ok(())
    }

    /// A goal refused leaves the cycle's write unused (`unclaim`: it was
    /// the cycle's goal); a failure of the servos ends the loop.
    fn judge(&mut self, e: MoveError, unclaim: bool) -> NotSent {
        match e {
            MoveError::Arm(_) => {
                self.failure = Some(e);
                NotSent::Failed
            }
            other => {
                if unclaim {
                    self.sent = false;
                }
                NotSent::Goal(other)
            }
        }
    }
}
