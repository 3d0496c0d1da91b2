//! What a new calibration changes from the one before, said a DOF a line,
//! for a person to read before (or as) it is written.

use super::Calibration;

impl Calibration {
    /// Whether writing this calibration would change the file `before`
    /// holds (every entry, whatever its order).
    pub fn differs_from(&self, before: Option<&Calibration>) -> bool {
        let Some(before) = before else {
            return true;
        };
        self.entries.len() != before.entries.len()
            || self.entries.iter().any(|e| before.entry(&e.dof) != Some(e))
    }

    /// A line a DOF this calibration changes from `before` (`changed:
    /// elbow_flex: zero offset 12 → -3, …`); one line when there was no
    /// calibration before, and one when nothing changes.
    pub fn changes_from(&self, before: Option<&Calibration>) -> Vec<String> {
        let Some(before) = before else {
            return vec!["changed: no calibration before".to_string()];
        };
        let range =
            |r: Option<(i64, i64)>| r.map_or_else(|| "—".to_string(), |(a, b)| format!("{a}..{b}"));
        let mut lines = Vec::new();
        for e in &self.entries {
            let Some(old) = before.entry(&e.dof) else {
                lines.push(format!("changed: {}: new", e.dof));
                continue;
            };
            let mut what = Vec::new();
            if old.zero_offset_ticks != e.zero_offset_ticks {
                what.push(format!(
                    "zero offset {} → {}",
                    old.zero_offset_ticks, e.zero_offset_ticks
                ));
            }
            if old.homing_offset_ticks != e.homing_offset_ticks {
                what.push(format!(
                    "Homing Offset {} → {}",
                    old.homing_offset_ticks, e.homing_offset_ticks
                ));
            }
            if old.direction != e.direction {
                what.push(format!(
                    "direction {} → {}",
                    old.direction.name(),
                    e.direction.name()
                ));
            }
            if old.range_ticks != e.range_ticks {
                what.push(format!(
                    "range {} → {}",
                    range(old.range_ticks),
                    range(e.range_ticks)
                ));
            }
            if !what.is_empty() {
                lines.push(format!("changed: {}: {}", e.dof, what.join(", ")));
            }
        }
        if lines.is_empty() {
            lines.push("changed: nothing (the file holds what the calibration held)".to_string());
        }
        lines
    }
}
