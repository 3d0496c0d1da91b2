//! One pair, or several at once: the leader read on its own thread
//! ([`super::leader`]), the follower driven by the control cycle. The
//! follower first eases to the leader's pose; a jump of the leader is not
//! followed (the follower holds until the readings agree again, then eases
//! to it); a leader that stops answering is held on for
//! [`super::LEADER_LOST`], then the follower stops; a fault on either arm stops
//! the follower, naming the arm and the servo. Several pairs run on
//! threads of their own, and a failure of any stops them all.

use super::follow::Follow;
use super::leader::{lead, LeaderState};
use super::map::Mapping;
use super::run::{Observer, TeleopError, TeleopOptions, WORST_ERROR_PERIOD};
use super::stats::Totals;
use crate::config::ArmConfig;
use crate::motion::{Cycle, Mover};
use crate::servo::{Arm, ServoBus};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Duration;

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
