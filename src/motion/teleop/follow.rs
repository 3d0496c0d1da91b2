//! The follower's side of one pair, a cycle at a time: wait for the
//! leader's first reading, ease to it, then follow each new reading
//! through the jump guard, the mapping and the safe path; hold (said once)
//! on a jump, a refusal or a silent leader; keep the second's figures.
//! Allocates nothing in a cycle once following (its poses are buffers).

use super::leader::{LeaderState, LEADER_LOST};
use super::map::{gripper_angle_rad, step_from, Mapping};
use super::run::{Observer, TeleopError, TeleopOptions};
use super::stats::{Second, SpeedCapped, Totals};
use crate::config::{ArmConfig, GripperConfig};
use crate::motion::jump_guard::{JumpGuard, Verdict};
use crate::motion::replay::{ease_over, EASE_RATE_HZ};
use crate::motion::{CycleSummary, Flow, Io, NotSent};
use crate::record::Frame;
use crate::servo::{MotionReading, ServoBus};
use crate::skeleton::JointAngles;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Rounds of easing after the leader at the start (or after a jump)
/// before following it whatever it does.
const EASE_ROUNDS: u8 = 3;

/// Where the follower is in its run.
enum Phase {
    /// No reading of the leader yet, since then.
    First(Instant),
    /// Easing to the leader: the path, when it began, the next step, and
    /// the round (the leader may move on while the follower eases).
    Easing {
        path: Vec<JointAngles>,
        began: Instant,
        next: usize,
        round: u8,
    },
    /// Following each new reading.
    Following,
}

/// The follower's loop state; see the module.
pub(super) struct Follow<'a> {
    label: &'a str,
    leader_config: &'a ArmConfig,
    mapping: &'a Mapping,
    options: TeleopOptions,
    period_s: f64,
    leader_names: &'a [String],
    max_leader_speed_rad_s: f64,
    cap_rad_s: f64,
    cap_dps: f64,
    ease_s: f64,
    gripper: Option<(GripperConfig, GripperConfig)>,
    phase: Phase,
    guard: JumpGuard,
    /// The guard's clock starts at the leader's first reading.
    epoch: Option<Instant>,
    /// The leader's latest reading, its reads counted, its failure.
    leader: JointAngles,
    leader_gripper: Option<f64>,
    leader_at: Instant,
    reads: u64,
    last_reads: u64,
    lost_since: Option<Instant>,
    /// Why the leader's last read failed, while it fails.
    failing: Option<String>,
    /// The leader's pose followed last, and the follower's goal for it.
    followed: JointAngles,
    goal: JointAngles,
    last_goal: Option<(JointAngles, Instant)>,
    second: Second,
    second_began: Instant,
    sent_this_second: u64,
    lag_sum_ms: f64,
    lag_n: u32,
    totals: Totals,
    /// When the run began (its summary's duration).
    began: Instant,
    /// When the follower first followed (after the ease-in): the duration
    /// and the recording's time count from here.
    started: Option<Instant>,
    frame: Frame,
    leader_frame: Frame,
    error: Option<TeleopError>,
}

impl<'a> Follow<'a> {
    pub(super) fn new(
        label: &'a str,
        follower: &ArmConfig,
        leader_config: &'a ArmConfig,
        mapping: &'a Mapping,
        options: &TeleopOptions,
        leader_names: &'a [String],
    ) -> Follow<'a> {
        let now = Instant::now();
        let home = follower.skeleton.home_angles();
        Follow {
            label,
            leader_config,
            mapping,
            options: *options,
            period_s: 1.0 / options.rate_hz,
            leader_names,
            max_leader_speed_rad_s: follower.teleop.max_leader_speed_rad_s,
            cap_rad_s: follower.motion.max_velocity_dps.to_radians(),
            cap_dps: follower.motion.max_velocity_dps,
            ease_s: follower.teleop.ease_s.unwrap_or(0.0),
            gripper: follower.gripper.clone().zip(leader_config.gripper.clone()),
            phase: Phase::First(now),
            guard: JumpGuard::new(follower.teleop.max_leader_speed_rad_s),
            epoch: None,
            leader: leader_config.skeleton.home_angles(),
            leader_gripper: None,
            leader_at: now,
            reads: 0,
            last_reads: 0,
            lost_since: None,
            failing: None,
            followed: leader_config.skeleton.home_angles(),
            goal: home.clone(),
            last_goal: None,
            second: Second::default(),
            second_began: now,
            sent_this_second: 0,
            lag_sum_ms: 0.0,
            lag_n: 0,
            totals: Totals::default(),
            began: now,
            started: None,
            frame: Frame::default(),
            leader_frame: Frame::default(),
            error: None,
        }
    }

    /// The error that ended the run, if one did.
    pub(super) fn take_error(&mut self) -> Option<TeleopError> {
        self.error.take()
    }

    /// The run's figures, closed.
    pub(super) fn finish(&mut self, cycle: CycleSummary) -> Totals {
        // The last second, cut short, counts too.
        self.totals.add(
            &self.second,
            self.sent_this_second,
            self.lag_sum_ms,
            self.lag_n,
        );
        let mut totals = std::mem::take(&mut self.totals);
        totals.cycle = cycle;
        totals.close(self.began.elapsed().as_secs_f64());
        totals
    }

    /// One cycle; see the module.
    pub(super) fn cycle<B: ServoBus>(
        &mut self,
        io: &mut Io<'_, '_, B>,
        state: &Mutex<LeaderState>,
        observer: &mut dyn Observer,
    ) -> Flow {
        if self
            .started
            .zip(self.options.duration)
            .is_some_and(|(s, d)| s.elapsed() >= d)
        {
            return Flow::Stop;
        }
        if let Err(e) = self.take_reading(state) {
            return self.fail(e);
        }
        if let (Some(why), Phase::Following) = (self.failing.take(), &self.phase) {
            self.hold_for(why, Some(observer));
            return Flow::Continue;
        }
        let flow = match self.phase {
            Phase::First(since) => self.first(io, since),
            Phase::Easing { .. } => self.ease(io, observer),
            Phase::Following => self.follow(io, observer),
        };
        if flow != Flow::Continue {
            return flow;
        }
        if self.second_began.elapsed() >= Duration::from_secs(1) {
            self.close_second(observer)
        } else {
            Flow::Continue
        }
    }

    /// The leader's latest reading into the follower's buffers.
    fn take_reading(&mut self, state: &Mutex<LeaderState>) -> Result<(), TeleopError> {
        let mut s = state.lock().map_err(|_| TeleopError::Observer {
            label: self.label.to_string(),
            error: "the leader's thread failed".into(),
        })?;
        if let Some(error) = s.fault.take() {
            return Err(TeleopError::Leader {
                label: self.label.to_string(),
                error,
            });
        }
        if let Some(sample) = &s.sample {
            self.leader.clone_from(&sample.pose);
            self.leader_gripper = sample.gripper_rad;
            self.leader_at = sample.at;
        }
        self.reads = s.reads;
        match (&s.failing, self.lost_since) {
            (None, _) => self.lost_since = None,
            (Some(why), Some(since)) if since.elapsed() > LEADER_LOST => {
                return Err(TeleopError::LeaderLost {
                    label: self.label.to_string(),
                    why: why.clone(),
                });
            }
            (Some(why), since) => {
                if since.is_none() {
                    self.lost_since = Some(Instant::now());
                }
                self.failing = Some(format!("the leader does not answer ({why})"));
                return Ok(());
            }
        }
        self.failing = None;
        Ok(())
    }

    fn fail(&mut self, e: TeleopError) -> Flow {
        self.error = Some(e);
        Flow::Stop
    }

    /// Waiting for the leader's first reading.
    fn first<B: ServoBus>(&mut self, io: &mut Io<'_, '_, B>, since: Instant) -> Flow {
        if self.reads == 0 {
            if since.elapsed() > LEADER_LOST {
                let why = "no reading".to_string();
                return self.fail(TeleopError::LeaderSilent {
                    label: self.label.to_string(),
                    why,
                });
            }
            return Flow::Continue;
        }
        self.epoch = Some(self.leader_at);
        self.start_ease(io, 0)
    }

    /// Begins round `round` of easing from where the follower was sent to
    /// its goal for the leader's latest reading.
    fn start_ease<B: ServoBus>(&mut self, io: &mut Io<'_, '_, B>, round: u8) -> Flow {
        self.followed.clone_from(&self.leader);
        let goal = match self.goal_for_followed(io) {
            Ok(()) => self.goal.clone(),
            Err(e) => return self.fail(e),
        };
        self.phase = Phase::Easing {
            path: ease_over(io.sent(), &goal, self.ease_s),
            began: Instant::now(),
            next: 0,
            round,
        };
        Flow::Continue
    }

    /// The follower's goal for the pose followed, into `self.goal`: mapped
    /// by name, or solved by the follower's IK from where it was sent.
    fn goal_for_followed<B: ServoBus>(
        &mut self,
        io: &mut Io<'_, '_, B>,
    ) -> Result<(), TeleopError> {
        match self.mapping {
            Mapping::Joints(map) => {
                self.goal.clone_from(io.sent());
                map.follower_pose_into(&self.followed, &mut self.goal);
                Ok(())
            }
            Mapping::Tool(map) => {
                let goal = map.goal(self.leader_config, &self.followed);
                match io.solve(goal) {
                    Ok(solution) => {
                        self.goal.clone_from(&solution.angles);
                        Ok(())
                    }
                    Err(error) => Err(TeleopError::Refused {
                        label: self.label.to_string(),
                        error,
                    }),
                }
            }
        }
    }

    /// A step of the ease that is due, sent; at its end, another round if
    /// the leader moved on by more than a step, else following.
    fn ease<B: ServoBus>(&mut self, io: &mut Io<'_, '_, B>, observer: &mut dyn Observer) -> Flow {
        let Phase::Easing {
            path,
            began,
            next,
            round,
        } = &mut self.phase
        else {
            return Flow::Continue;
        };
        let due = (began.elapsed().as_secs_f64() * EASE_RATE_HZ) as usize;
        if *next <= due && *next < path.len() {
            let i = due.min(path.len() - 1);
            *next = i + 1;
            match io.send(&path[i]) {
                Ok(_) => {}
                Err(NotSent::Goal(error)) => {
                    let label = self.label.to_string();
                    return self.fail(TeleopError::Refused { label, error });
                }
                Err(_) => return Flow::Continue,
            }
        }
        if *next < path.len() {
            return Flow::Continue;
        }
        // Caught up if the leader has not moved on by more than a hand
        // takes it in one reading at the ease's rate.
        let caught_up_rad = self.max_leader_speed_rad_s / EASE_RATE_HZ;
        let round = *round + 1;
        if step_from(&self.followed, &self.leader).0 > caught_up_rad && round < EASE_ROUNDS {
            return self.start_ease(io, round);
        }
        self.followed.clone_from(&self.leader);
        let at = self.since_epoch(self.leader_at);
        self.guard.restart(&self.followed, at);
        self.last_reads = self.reads;
        self.last_goal = None;
        self.phase = Phase::Following;
        self.started.get_or_insert_with(Instant::now);
        if self.second.holding.take().is_some() {
            observer.said("following again");
        }
        Flow::Continue
    }

    fn since_epoch(&self, at: Instant) -> Duration {
        self.epoch
            .map_or(Duration::ZERO, |e| at.saturating_duration_since(e))
    }

    /// Following: the worst joint error from this cycle's reading, a new
    /// reading of the leader judged and sent, the frames recorded.
    fn follow<B: ServoBus>(&mut self, io: &mut Io<'_, '_, B>, observer: &mut dyn Observer) -> Flow {
        if io.read_this_cycle() {
            if let Some(reading) = io.reading() {
                self.note_error(io, reading);
                if self.options.record {
                    if let Err(e) = self.record(reading, observer) {
                        return self.fail(e);
                    }
                }
            }
        }
        if self.lost_since.is_some() || self.reads == self.last_reads {
            return Flow::Continue;
        }
        self.last_reads = self.reads;
        let at = self.since_epoch(self.leader_at);
        match self.guard.judge(&self.leader, at) {
            Verdict::Follow => self.send(io, observer),
            Verdict::Hold {
                dof, speed_rad_s, ..
            } => {
                self.hold_jump(dof, speed_rad_s, observer);
                Flow::Continue
            }
            Verdict::Rejoin => {
                observer
                    .said("the leader's readings agree again; easing to it (at most 0.5 rad/s)");
                self.start_ease(io, 0)
            }
        }
    }

    /// The largest difference between a joint's goal and its reading.
    fn note_error<B: ServoBus>(&mut self, io: &Io<'_, '_, B>, reading: &MotionReading) {
        let sent = io.sent();
        for (servo, p) in io.mover().arm().servos().iter().zip(&reading.position_rad) {
            let error = (p - sent.get(servo.dof)).abs().to_degrees();
            self.second.worst_error_deg = self.second.worst_error_deg.max(error);
        }
    }

    /// The follower's frame as read and the leader's, to the observer.
    fn record(
        &mut self,
        reading: &MotionReading,
        observer: &mut dyn Observer,
    ) -> Result<(), TeleopError> {
        let time_s = self.started.map_or(0.0, |s| s.elapsed().as_secs_f64());
        crate::motion::record::fill_frame(&mut self.frame, reading, time_s);
        let f = &mut self.leader_frame;
        f.time_s = time_s;
        f.position_rad.clear();
        f.velocity_rad_s.clear();
        f.effort_a.clear();
        // The leader's joints by name, as its servos are listed (the
        // gripper last).
        for name in self.leader_names {
            f.position_rad
                .push(match self.leader_config.skeleton.find_dof(name) {
                    Some(d) => self.leader.get(d),
                    None => self.leader_gripper.unwrap_or(f64::NAN),
                });
        }
        observer
            .record(&self.frame, &self.leader_frame)
            .map_err(|error| TeleopError::Observer {
                label: self.label.to_string(),
                error,
            })
    }

    /// The leader's new reading followed: mapped, the speed cap noted,
    /// sent through the safe path, the gripper after it.
    fn send<B: ServoBus>(&mut self, io: &mut Io<'_, '_, B>, observer: &mut dyn Observer) -> Flow {
        self.followed.clone_from(&self.leader);
        if let Err(e) = self.goal_for_followed(io) {
            if let TeleopError::Refused { error, .. } = e {
                self.hold_for(error.to_string(), Some(observer));
            }
            return Flow::Continue;
        }
        let now = Instant::now();
        self.note_speed(io.config(), now);
        match io.send(&self.goal) {
            Ok(clamped) => {
                self.sent_this_second += 1;
                self.second.clamps += clamped;
                if self.second.holding.take().is_some() {
                    observer.said("following again");
                }
                match &mut self.last_goal {
                    Some((g, t)) => {
                        g.clone_from(&self.goal);
                        *t = now;
                    }
                    None => self.last_goal = Some((self.goal.clone(), now)),
                }
            }
            Err(NotSent::Goal(e)) => {
                self.hold_for(e.to_string(), Some(observer));
                return Flow::Continue;
            }
            Err(_) => return Flow::Continue,
        }
        if let (Some((f, l)), Some(g)) = (&self.gripper, self.leader_gripper) {
            let ticks = f.servo.spec.ticks_for(gripper_angle_rad(l, f, g));
            if io.grip(ticks).is_err() {
                return Flow::Continue;
            }
        }
        self.lag_sum_ms += self.leader_at.elapsed().as_secs_f64() * 1e3;
        self.lag_n += 1;
        Flow::Continue
    }

    /// Where the follower's speed cap binds: the goal's fastest DOF from
    /// the goal before, beyond the cap.
    fn note_speed(&mut self, config: &ArmConfig, now: Instant) {
        let Some((last, when)) = &self.last_goal else {
            return;
        };
        let dt = now.duration_since(*when).as_secs_f64().max(self.period_s);
        let (step, dof) = step_from(last, &self.goal);
        let wanted = step / dt;
        if wanted > self.cap_rad_s
            && self
                .second
                .speed_capped
                .as_ref()
                .is_none_or(|c| wanted.to_degrees() > c.wanted_dps)
        {
            self.second.speed_capped = Some(SpeedCapped {
                dof: config
                    .skeleton
                    .dofs()
                    .get(dof)
                    .map_or_else(String::new, |d| d.name.clone()),
                wanted_dps: wanted.to_degrees(),
                cap_dps: self.cap_dps,
            });
        }
    }

    /// A jump of the leader held: said once for the jump, the readings
    /// until they agree counted as held.
    fn hold_jump(&mut self, dof: usize, speed_rad_s: f64, observer: &mut dyn Observer) {
        if self
            .second
            .holding
            .as_deref()
            .is_some_and(|h| h.contains("jumped"))
        {
            self.second.held += 1;
            return;
        }
        let name = self
            .leader_config
            .skeleton
            .dofs()
            .get(dof)
            .map_or("?", |d| d.name.as_str());
        let why = format!(
            "the leader's {name} jumped ({:.0} °/s, faster than a hand: above {:.0} °/s); holding until its readings agree again",
            speed_rad_s.to_degrees(),
            self.max_leader_speed_rad_s.to_degrees()
        );
        self.hold_for(why, Some(observer));
    }

    /// Holds the follower for `why`, said once.
    fn hold_for(&mut self, why: String, observer: Option<&mut dyn Observer>) {
        self.second.held += 1;
        if self.second.holding.as_deref() != Some(why.as_str()) {
            if let Some(o) = observer {
                o.said(&format!("holding: {why}"));
            }
            self.second.holding = Some(why);
        }
    }

    /// The second's figures to the observer and into the run's.
    fn close_second(&mut self, observer: &mut dyn Observer) -> Flow {
        let s = self.second_began.elapsed().as_secs_f64();
        let second = &mut self.second;
        second.rate_hz = self.sent_this_second as f64 / s;
        second.lag_ms = if self.lag_n > 0 {
            self.lag_sum_ms / f64::from(self.lag_n)
        } else {
            0.0
        };
        second.lag_cycles = second.lag_ms / (self.period_s * 1e3);
        if let Err(error) = observer.second(second) {
            let label = self.label.to_string();
            return self.fail(TeleopError::Observer { label, error });
        }
        self.totals
            .add(second, self.sent_this_second, self.lag_sum_ms, self.lag_n);
        self.second_began = Instant::now();
        self.sent_this_second = 0;
        self.lag_sum_ms = 0.0;
        self.lag_n = 0;
        second.clamps = 0;
        second.held = 0;
        second.worst_error_deg = 0.0;
        second.speed_capped = None;
        Flow::Continue
    }
}
