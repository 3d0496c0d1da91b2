//! A teleoperation's figures: each second's (goals sent a second, the lag
//! from the leader's reading to the follower's goal, clamps, readings
//! held, the worst joint error the follower read, where its speed cap
//! bound) and the run's. Their field names are the JSON keys of `armctl
//! teleop --json`.

/// One second's figures of a pair.
#[derive(serde::Serialize, Debug, Default, Clone, PartialEq)]
pub struct Second {
    /// Goals sent to the follower a second (one a new reading of the
    /// leader).
    pub rate_hz: f64,
    /// The mean time from a reading of the leader to the follower's goal
    /// for it, ms.
    pub lag_ms: f64,
    /// The lag in cycles of the loop.
    pub lag_cycles: f64,
    /// Goals clamped to a limit.
    pub clamps: usize,
    /// Readings of the leader not followed (held).
    pub held: usize,
    /// The largest difference between a joint's goal and where the
    /// follower read it, degrees.
    pub worst_error_deg: f64,
    /// Where the follower's speed cap (`[motion] max_velocity_dps`) bound
    /// this second: the DOF whose goals moved fastest beyond it.
    pub speed_capped: Option<SpeedCapped>,
    /// Why the follower holds, while it does.
    pub holding: Option<String>,
}

/// The follower's speed cap binding: the leader moved a DOF faster than
/// the follower's servos are let move, so the follower trails.
#[derive(serde::Serialize, Debug, Default, Clone, PartialEq)]
pub struct SpeedCapped {
    /// The DOF.
    pub dof: String,
    /// How fast the leader's goals moved it, °/s.
    pub wanted_dps: f64,
    /// The cap, °/s.
    pub cap_dps: f64,
}

/// A pair's figures over the whole run.
#[derive(serde::Serialize, Debug, Default, Clone, PartialEq)]
pub struct Totals {
    /// Marks the run's summary among the objects a second.
    pub summary: bool,
    /// The run's length, s.
    pub duration_s: f64,
    /// Goals sent over the run.
    pub goals_sent: u64,
    /// Goals sent a second, over the run.
    pub rate_hz: f64,
    /// The mean lag over the run, ms.
    pub lag_ms: f64,
    /// Goals clamped.
    pub clamps: u64,
    /// Readings held.
    pub held: u64,
    /// The worst joint error of the run, degrees.
    pub worst_error_deg: f64,
    /// Seconds in which the follower's speed cap bound.
    pub speed_capped_s: u64,
    /// The control cycle's timing.
    pub cycle: crate::motion::CycleSummary,
    #[serde(skip)]
    lag_sum_ms: f64,
    #[serde(skip)]
    lag_n: u64,
}

impl Totals {
    /// Takes in one second's figures: `goals` sent, the sum of their lags
    /// and how many were summed.
    pub fn add(&mut self, second: &Second, goals: u64, lag_sum_ms: f64, lag_n: u32) {
        self.goals_sent += goals;
        self.clamps += second.clamps as u64;
        self.held += second.held as u64;
        self.worst_error_deg = self.worst_error_deg.max(second.worst_error_deg);
        self.speed_capped_s += u64::from(second.speed_capped.is_some());
        self.lag_sum_ms += lag_sum_ms;
        self.lag_n += u64::from(lag_n);
    }

    /// Closes the run after `duration_s`.
    pub fn close(&mut self, duration_s: f64) {
        self.summary = true;
        self.duration_s = duration_s;
        self.rate_hz = if duration_s > 0.0 {
            self.goals_sent as f64 / duration_s
        } else {
            0.0
        };
        self.lag_ms = if self.lag_n > 0 {
            self.lag_sum_ms / self.lag_n as f64
        } else {
            0.0
        };
    }
}
