//! Recording as a loop runs: a reading of the arm as a recording's frame.
//! What the frames are written to (MCAP, CSV) is the front end's.

use crate::record::Frame;
use crate::servo::Motion;

/// `frame` from the servos' `motion` at `time_s` from the recording's
/// start: positions, velocities and currents (NaN where the model reports
/// load), the gripper's last; its buffers reused.
pub fn fill_frame(frame: &mut Frame, motion: &Motion, time_s: f64) {
    frame.time_s = time_s;
    frame.position_rad.clear();
    frame.velocity_rad_s.clear();
    frame.effort_a.clear();
    frame.position_rad.extend(&motion.position_rad);
    frame.velocity_rad_s.extend(&motion.velocity_rad_s);
    frame
        .effort_a
        .extend(motion.current_a.iter().map(|c| c.unwrap_or(f64::NAN)));
    if let Some(g) = &motion.gripper {
        frame.position_rad.push(g.position_rad);
        frame.velocity_rad_s.push(g.velocity_rad_s);
        frame.effort_a.push(g.current_a.unwrap_or(f64::NAN));
    }
}
