//! The panel's calibration steps, as orders of the page: limp, the zero,
//! the range swept by hand, each shown before it is written; the ±5° check
//! and a direction reversed. The steps themselves are the library's
//! (`armctl::calibration::steps`).

use super::super::calibrating::{Calibrating, Shown};
use super::super::hub::PageId;
use super::super::protocol::Order;
use super::{ArmIo, Loop};

impl Loop<'_, '_> {
    /// A calibration step; see [`Calibrating`].
    pub(super) fn calibrate(
        &mut self,
        io: &mut ArmIo<'_, '_>,
        page: PageId,
        order: &Order,
    ) -> Result<String, String> {
        let step = self.calibrating.take();
        let (next, said) = match (order, step) {
            (Order::CalibrateCancel, _) => (
                None,
                Ok("the calibration is as it was (a limp arm stays limp: each servo's torque button holds it)".to_string()),
            ),
            (Order::CalibrateLimp, _) => {
                self.replaying = None;
                match io.mover_mut().release() {
                    Ok(()) => (
                        Some(Calibrating::Limp),
                        Ok("torque is off: the arm is limp. For the zero, put it in its home pose; for the range, sweep each joint through its whole travel".to_string()),
                    ),
                    Err(e) => (None, Err(e.to_string())),
                }
            }
            (_, None) => (
                None,
                Err("calibration starts with the arm limp (Go limp); nothing was done".to_string()),
            ),
            (Order::CalibrateZero | Order::CalibrateRange, Some(Calibrating::Sweeping(t))) => (
                Some(Calibrating::Sweeping(t)),
                Err("a range sweep is under way: Done first".to_string()),
            ),
            (Order::CalibrateZero, Some(_)) => match Calibrating::zero(self.config, self.base(), io.mover_mut()) {
                Ok(m) => {
                    self.show(page, "zero", &m);
                    (
                        Some(Calibrating::Measured(m)),
                        Ok("the zero read: check it, then Write".to_string()),
                    )
                }
                Err(e) => (Some(Calibrating::Limp), Err(e)),
            },
            (Order::CalibrateRange, Some(_)) => match Calibrating::sweep(io.mover_mut()) {
                Ok(c) => (
                    Some(c),
                    Ok("sweeping: move each joint through its whole travel, then Done".to_string()),
                ),
                Err(e) => (Some(Calibrating::Limp), Err(e)),
            },
            (Order::CalibrateRangeDone, Some(Calibrating::Sweeping(mut t))) => {
                match Calibrating::ranges(self.config, self.base(), &mut t, io.mover_mut()) {
                    Ok(m) => {
                        self.show(page, "range", &m);
                        (
                            Some(Calibrating::Measured(m)),
                            Ok("the ranges measured: check them, then Write".to_string()),
                        )
                    }
                    Err(e) => (Some(Calibrating::Sweeping(t)), Err(e)),
                }
            }
            (Order::CalibrateWrite, Some(Calibrating::Measured(m))) => self.write(m),
            (_, Some(other)) => (
                Some(other),
                Err("not at this step of the calibration; nothing was done".to_string()),
            ),
        };
        self.calibrating = next;
        said
    }

    /// Writes the measured calibration (the one before kept beside it):
    /// the next step builds on it, and nothing drives until a restart.
    fn write(
        &mut self,
        m: armctl::calibration::steps::Measured,
    ) -> (Option<Calibrating>, Result<String, String>) {
        let path = m.calibration.path.clone();
        let had = path.exists();
        match m.calibration.save() {
            Ok(()) => {
                self.recalibrated = true;
                self.written = Some(m.calibration.clone());
                let kept = if had {
                    format!(
                        " (the previous one kept as {})",
                        armctl::calibration::backup_path(&path).display()
                    )
                } else {
                    String::new()
                };
                (
                    Some(Calibrating::Limp),
                    Ok(format!(
                        "written to {}{kept}; restart the panel to drive with it",
                        path.display()
                    )),
                )
            }
            Err(e) => (
                Some(Calibrating::Measured(m)),
                Err(format!("{}: {e}", path.display())),
            ),
        }
    }

    /// The check: `dof` turned 5° (away from a limit), and which way the
    /// tool should go, in words.
    pub(super) fn check(&mut self, io: &mut ArmIo<'_, '_>, dof: &str) -> Result<String, String> {
        if self.recalibrated {
            return Err(
                "the calibration was written: restart the panel, then check it".to_string(),
            );
        }
        if self.calibrating.is_some() {
            return Err(
                "the check moves the arm: Cancel the calibration and switch torque on first"
                    .to_string(),
            );
        }
        let s = servo_of(io, dof, "nothing was sent")?;
        let start = io.sent().clone();
        let here = start.get(s.dof);
        let step = 5f64.to_radians();
        let delta = if here + step <= s.joint_limits.max_rad {
            step
        } else {
            -step
        };
        let way = self.config.hand_moves(&start, s.dof, delta);
        let mut pose = start;
        pose.set(s.dof, here + delta);
        self.send_pose(io, &pose)?;
        Ok(format!(
            "{dof}: turned {:+.0}°: {way} on the drawing. If the real arm went the other way, press It went the other way",
            delta.to_degrees()
        ))
    }

    /// `dof` went the other way: its direction reversed, keeping its ticks
    /// at home; shown before it is written.
    pub(super) fn reverse(
        &mut self,
        io: &ArmIo<'_, '_>,
        page: PageId,
        dof: &str,
    ) -> Result<String, String> {
        if self.recalibrated {
            return Err(
                "the calibration was written: restart the panel, then check it".to_string(),
            );
        }
        let s = servo_of(io, dof, "nothing was done")?;
        let mut cal = self.base();
        let home = self.config.skeleton.dof(s.dof).home_rad;
        let e = armctl::calibration::reversed(
            s.spec.table(),
            &armctl::calibration::steps::entry_for(&cal, &s),
            home,
        );
        let row = vec![
            s.dof_name.clone(),
            s.spec.id.to_string(),
            format!("{:?}", e.direction).to_lowercase(),
            e.zero_offset_ticks.to_string(),
        ];
        cal.set(e);
        let m = armctl::calibration::steps::Measured {
            calibration: cal,
            columns: vec!["DOF", "servo", "direction", "zero offset"],
            rows: vec![row],
            notes: Vec::new(),
        };
        self.show(page, "check", &m);
        self.calibrating = Some(Calibrating::Measured(m));
        Ok(format!("{dof}'s direction reversed: check it, then Write"))
    }

    /// The calibration a step builds on: the one written last, else the
    /// config's.
    pub(super) fn base(&self) -> armctl::calibration::Calibration {
        self.written
            .clone()
            .unwrap_or_else(|| self.config.calibration_to_edit())
    }

    /// Shows a step's result to the page before it is written.
    pub(super) fn show(&self, page: PageId, step: &str, m: &armctl::calibration::steps::Measured) {
        let shown = Shown {
            kind: "calibration",
            step,
            file: m.calibration.path.display().to_string(),
            columns: &m.columns,
            rows: &m.rows,
            notes: &m.notes,
        };
        self.hub
            .tell(page, serde_json::to_string(&shown).unwrap_or_default());
    }
}

/// The servo that drives `dof`, or why not (`not_done` said with it).
pub(super) fn servo_of(
    io: &ArmIo<'_, '_>,
    dof: &str,
    not_done: &str,
) -> Result<armctl::servo::ArmServo, String> {
    io.mover()
        .arm()
        .servos()
        .iter()
        .find(|s| s.dof_name == dof)
        .cloned()
        .ok_or_else(|| format!("this arm has no servo-driven DOF `{dof}`; {not_done}"))
}
