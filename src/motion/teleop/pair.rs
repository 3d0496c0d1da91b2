//! One pair, or several at once: the leader read on its own thread
//! ([`super::leader`]), the follower driven by the control cycle. The
//! follower first eases to the leader's pose; a jump of the leader is not
//! followed (the follower holds until the readings agree again, then eases
//! to it); a leader that stops answering is held on for
//! [`LEADER_LOST`], then the follower stops; a fault on either arm stops
//! the follower, naming the arm and the servo. Several pairs run on
//! threads of their own, and a failure of any stops them all.

use super::follow::Follow;
use super::leader::{lead, LeaderState, LEADER_LOST};
use super::map::Mapping;
use super::stats::{Second, Totals};
use crate::config::ArmConfig;
use crate::motion::{Cycle, CycleError, MoveError, Mover};
use crate::record::Frame;
use crate::servo::{Arm, ArmError, ServoBus};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Duration;

/// How often the follower's positions are read for the worst joint error
/// when nothing records them every cycle: at the rate the buses allow, a
/// read every cycle would cost the loop a third of its rate; five a second
/// cost it under 1 %.
pub const WORST_ERROR_PERIOD: Duration = Duration::from_millis(200);

/// An error of something the loop hands its figures or frames to (a
/// recording's file).
pub type SinkError = Box<dyn std::error::Error + Send + Sync>;

/// What a front end is told while a pair runs.
pub trait Observer: Send {
    /// A change said once: why the follower holds, that it follows again,
    /// that it eases to a leader whose readings agree again.
    fn said(&mut self, text: &str);
    /// Each second's figures.
    fn second(&mut self, second: &Second) -> Result<(), SinkError>;
    /// Each cycle, while following and recording ([`TeleopOptions::record`]):
    /// the follower's frame as it read it and the leader's, in the order
    /// of each arm's [`Arm::joint_names`].
    fn record(&mut self, follower: &Frame, leader: &Frame) -> Result<(), SinkError>;
}

/// How a teleoperation runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeleopOptions {
    /// Cycles a second (the leader is read as often).
    pub rate_hz: f64,
    /// Stop after this long (`None`: until the stop flag).
    pub duration: Option<Duration>,
    /// Read the follower every cycle and hand each frame to
    /// [`Observer::record`] (else it is read every
    /// [`WORST_ERROR_PERIOD`], for the worst joint error alone).
    pub record: bool,
}

/// A follower and its leader, connected (each borrowed for the run: the
/// front end keeps them, to report on them and use them after).
pub struct Pair<'a, 'c, B: ServoBus> {
    /// The pair's name in messages (empty for a lone pair).
    pub label: String,
    /// The follower, torque on.
    pub follower: &'a mut Mover<'c, B>,
    /// The leader, made ready by [`super::prepare_leader`].
    pub leader: &'a mut Arm<B>,
    /// The leader's config.
    pub leader_config: &'a ArmConfig,
    /// How the leader's pose becomes the follower's.
    pub mapping: Mapping,
}

/// Why a teleoperation ended other than by its stop flag or duration. The
/// follower was brought to a controlled stop.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TeleopError {
    /// The follower failed (a servo's error names the servo; the cycle's,
    /// the pair).
    #[error("{0}")]
    Follower(#[from] CycleError),
    /// A goal was refused while easing to the leader (a keep-out zone).
    #[error("{}{error}", prefix(.label))]
    Refused {
        /// The pair.
        label: String,
        /// The refusal.
        error: MoveError,
    },
    /// A servo of the leader failed.
    #[error("{}the leader: {error}; the follower was stopped", prefix(.label))]
    Leader {
        /// The pair.
        label: String,
        /// The leader's error, naming its servo.
        error: ArmError,
    },
    /// The leader gave no reading at the start.
    #[error("{}the leader does not answer ({why}); nothing was sent", prefix(.label))]
    LeaderSilent {
        /// The pair.
        label: String,
        /// Its last read's failure.
        why: String,
    },
    /// The leader stopped answering for [`LEADER_LOST`].
    #[error("{}the leader has not answered for {} s ({why}); the follower was stopped", prefix(.label), LEADER_LOST.as_secs_f64())]
    LeaderLost {
        /// The pair.
        label: String,
        /// Its last read's failure.
        why: String,
    },
    /// The observer failed (a recording's disk).
    #[error("{}{error}; the follower was stopped", prefix(.label))]
    Observer {
        /// The pair.
        label: String,
        /// Its error.
        error: SinkError,
    },
}

fn prefix(label: &str) -> String {
    if label.is_empty() {
        String::new()
    } else {
        format!("{label}: ")
    }
}

impl TeleopError {
    /// Whether the leader is what failed (its servos, its silence).
    pub fn is_the_leaders(&self) -> bool {
        matches!(
            self,
            TeleopError::Leader { .. }
                | TeleopError::LeaderSilent { .. }
                | TeleopError::LeaderLost { .. }
        )
    }

    /// The servo error behind it, where a servo (of either arm) failed.
    pub fn arm_error(&self) -> Option<&ArmError> {
        match self {
            TeleopError::Follower(CycleError {
                error: MoveError::Arm(e),
                ..
            })
            | TeleopError::Leader { error: e, .. } => Some(e),
            _ => None,
        }
    }
}

/// Runs `pair` until `stop` is raised, its duration passes, or either arm
/// fails; the follower comes to a controlled stop however it ends. Its
/// figures over the run, or why it ended.
pub fn run_pair<B: ServoBus + Send>(
    pair: &mut Pair<'_, '_, B>,
    options: &TeleopOptions,
    stop: &AtomicBool,
    observer: &mut dyn Observer,
) -> Result<Totals, TeleopError> {
    let period = Duration::from_secs_f64(1.0 / options.rate_hz);
    let state = Mutex::new(LeaderState::default());
    let done = AtomicBool::new(false);
    let home = pair.leader_config.skeleton.home_angles();
    let leader_names = pair.leader.joint_names();
    let Pair {
        label,
        follower,
        leader,
        leader_config,
        mapping,
    } = pair;
    let held = leader_config.teleop.hold_current_ma.is_some();
    std::thread::scope(|scope| {
        scope.spawn(|| lead(&mut **leader, &home, held, &state, &done, period));
        let mut cycle =
            Cycle::paced(options.rate_hz)
                .named(label)
                .reading_every(if options.record {
                    Duration::ZERO
                } else {
                    WORST_ERROR_PERIOD
                });
        let mut follow = Follow::new(
            label,
            follower.config(),
            leader_config,
            mapping,
            options,
            &leader_names,
        );
        let ended = cycle.run_until(&mut **follower, stop, |io| {
            follow.cycle(io, &state, observer)
        });
        done.store(true, Ordering::Relaxed);
        let totals = follow.finish(cycle.stats().summary());
        match (follow.take_error(), ended) {
            (Some(e), _) => Err(e),
            (None, Err(e)) => Err(TeleopError::Follower(e)),
            (None, Ok(_)) => Ok(totals),
        }
    })
}

/// Runs every pair at once, each on a thread of its own with its
/// observer; a failure of any raises `stop` for all. Each pair's outcome,
/// in order.
pub fn run_pairs<B: ServoBus + Send>(
    pairs: &mut [Pair<'_, '_, B>],
    options: &TeleopOptions,
    stop: &AtomicBool,
    observers: &mut [&mut dyn Observer],
) -> Vec<Result<Totals, TeleopError>> {
    std::thread::scope(|scope| {
        let runs: Vec<_> = pairs
            .iter_mut()
            .zip(observers.iter_mut())
            .map(|(pair, observer)| {
                scope.spawn(move || {
                    let r = run_pair(pair, options, stop, &mut **observer);
                    if r.is_err() {
                        stop.store(true, Ordering::Relaxed);
                    }
                    r
                })
            })
            .collect();
        runs.into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(TeleopError::Observer {
                        label: String::new(),
                        error: "a pair's thread panicked".into(),
                    })
                })
            })
            .collect()
    })
}
