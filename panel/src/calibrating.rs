//! Calibration from the page, as `armctl calibrate zero` and `range` do it:
//! the arm limp first (the page asks), then the zero read in the home pose
//! or the range swept by hand with each joint's live min and max, and what
//! will be written shown before anything is. Once a calibration is
//! written the loop drives no more (its limits and zeros are the old
//! ones): the panel is restarted to use it.

use armctl::calibration::steps::{self, Measured, StepReads};
use armctl::calibration::{Calibration, RangeTracker};
use armctl::config::ArmConfig;
use armctl::servo::{Arm, FamilyBus};

/// Where the calibration stands.
pub(crate) enum Calibrating {
    /// The arm is limp, for a step to measure it.
    Limp,
    /// The range is being swept: each servo's tracker.
    Sweeping(Vec<RangeTracker>),
    /// A step's result, shown, not yet written.
    Measured(Measured),
}

/// A step's result as the page shows it before it is written.
#[derive(serde::Serialize)]
pub(crate) struct Shown<'a> {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub step: &'a str,
    pub file: String,
    pub columns: &'a [&'static str],
    pub rows: &'a [Vec<String>],
    pub notes: &'a [String],
}

impl Calibrating {
    /// Reads the zero (the library's step): every servo's Present
    /// Position and Homing Offset, the arm in its home pose. `base` is the
    /// calibration to build on: the one written last (the loaded config's
    /// is stale once a step has written).
    pub(crate) fn zero(
        config: &ArmConfig,
        base: Calibration,
        arm: &mut impl StepReads,
    ) -> Result<Measured, String> {
        steps::read_zero(&config.skeleton, base, arm).map_err(|e| e.to_string())
    }

    /// Starts a sweep where the arm stands.
    pub(crate) fn sweep(arm: &mut impl StepReads) -> Result<Calibrating, String> {
        steps::start_sweep(arm)
            .map(Calibrating::Sweeping)
            .map_err(|e| e.to_string())
    }

    /// A sweep's cycle: one read of Present Position (only while it runs).
    pub(crate) fn track(
        trackers: &mut [RangeTracker],
        arm: &mut impl StepReads,
    ) -> Result<(), String> {
        steps::track(trackers, arm).map_err(|e| e.to_string())
    }

    /// The sweep's rows for the page: DOF, now, min and max, ticks.
    pub(crate) fn sweep_rows(trackers: &[RangeTracker], arm: &Arm<FamilyBus>) -> Vec<Vec<String>> {
        arm.servos()
            .iter()
            .zip(trackers)
            .map(|(s, t)| {
                let (lo, hi) = t.range();
                vec![
                    s.dof_name.clone(),
                    t.current().to_string(),
                    lo.to_string(),
                    hi.to_string(),
                ]
            })
            .collect()
    }

    /// The sweep's ranges, as they would be stored.
    pub(crate) fn ranges(
        config: &ArmConfig,
        base: Calibration,
        trackers: &mut [RangeTracker],
        arm: &mut impl StepReads,
    ) -> Result<Measured, String> {
        steps::finish_sweep(&config.skeleton, base, trackers, arm).map_err(|e| e.to_string())
    }
}
