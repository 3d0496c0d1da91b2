//! A chain's lasting state as text, so that one program can hand the
//! simulated servos to the next as a real arm stays powered between two
//! commands: each servo's model, its whole control table, and where its
//! shaft rests.
//!
//! ```text
//! # armctl-sim chain state 1
//! servo 1020 2048.000000 e403…
//! ```
//!
//! One line per servo, in the chain's order: `servo`, the Model Number,
//! the shaft's actual position (ticks), and the control table in hex.

use crate::servo::{Servo, ServoSnapshot};
use crate::Chain;

/// The first line of a state file: its format and version.
const HEADER: &str = "# armctl-sim chain state 1";

/// The text of `chain`'s lasting state.
pub fn encode(chain: &Chain) -> String {
    use std::fmt::Write;
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut out = format!("{HEADER}\n");
    for servo in chain.servos() {
        let s = servo.snapshot();
        // Writing to a String cannot fail.
        let _ = write!(out, "servo {} {:.6} ", s.model_number, s.position_ticks);
        out.reserve(2 * s.memory.len() + 1);
        for b in &s.memory {
            out.push(char::from(DIGITS[usize::from(b >> 4)]));
            out.push(char::from(DIGITS[usize::from(b & 0xf)]));
        }
        out.push('\n');
    }
    out
}

/// The servos of a state's text, in order; the line and what is wrong with
/// it when the text is not such a state.
pub fn decode(text: &str) -> Result<Vec<Servo>, String> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, first)) if first.trim() == HEADER => {}
        _ => return Err(format!("line 1: not `{HEADER}`")),
    }
    let mut servos = Vec::new();
    for (i, line) in lines {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let bad = |what: &str| format!("line {}: {what}", i + 1);
        let mut words = line.split_whitespace();
        if words.next() != Some("servo") {
            return Err(bad("not a `servo` line"));
        }
        let model_number: u16 = words
            .next()
            .and_then(|w| w.parse().ok())
            .ok_or_else(|| bad("no model number"))?;
        let position_ticks: f64 = words
            .next()
            .and_then(|w| w.parse().ok())
            .ok_or_else(|| bad("no position"))?;
        let hex = words.next().ok_or_else(|| bad("no control table"))?;
        if words.next().is_some() || hex.len() % 2 != 0 {
            return Err(bad("the control table is not whole bytes of hex"));
        }
        // Byte pairs, not string slices: a stray non-ASCII character is an
        // error, never a cut through a character.
        let memory = hex
            .as_bytes()
            .chunks(2)
            .map(|pair| {
                std::str::from_utf8(pair)
                    .ok()
                    .and_then(|p| u8::from_str_radix(p, 16).ok())
            })
            .collect::<Option<Vec<u8>>>()
            .ok_or_else(|| bad("the control table is not hex"))?;
        let snapshot = ServoSnapshot {
            model_number,
            position_ticks,
            memory,
        };
        servos.push(Servo::from_snapshot(&snapshot).ok_or_else(|| {
            bad("a model the simulator does not know, or a table of the wrong size")
        })?);
    }
    Ok(servos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::addr;
    use crate::table::{XL430_W250, XM430_W350};
    use std::time::Duration;

    #[test]
    fn a_chain_comes_back_as_it_was_left() {
        let mut chain = Chain::new();
        let mut a = Servo::new(XM430_W350, 1, 1_000_000, 1000);
        a.poke(addr::HOMING_OFFSET, -300);
        a.poke(addr::TORQUE_ENABLE, 1);
        chain.attach(a);
        chain.attach(Servo::new(XL430_W250, 2, 1_000_000, 3000));
        let text = encode(&chain);
        let back = decode(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back.len(), 2);
        assert_eq!((back[0].id(), back[0].model().number), (1, 1020));
        assert_eq!(back[0].peek(addr::HOMING_OFFSET), -300);
        assert!(back[0].torque_on() && !back[1].torque_on());
        assert_eq!(back[1].actual_position(), 3000);
        assert_eq!(back[1].baud(), 1_000_000);
        // Text of the text is the same text.
        let mut again = Chain::new();
        for s in back {
            again.attach(s);
        }
        assert_eq!(encode(&again), text);
    }

    #[test]
    fn a_move_under_way_is_kept_at_its_goal() {
        let mut s = Servo::new(XM430_W350, 1, 1_000_000, 1000);
        assert!(s.write(addr::TORQUE_ENABLE, &[1]).is_ok());
        assert!(s.write(addr::GOAL_POSITION, &3000i32.to_le_bytes()).is_ok());
        s.advance(Duration::from_millis(10));
        assert!(s.moving());
        let kept = Servo::from_snapshot(&s.snapshot()).unwrap_or_else(|| panic!("snapshot"));
        assert_eq!(kept.actual_position(), 3000);
        assert!(!kept.moving());
    }

    #[test]
    fn what_is_not_a_state_is_refused_with_its_line() {
        assert!(decode("servo 1020 0 00").is_err());
        let text = format!("{HEADER}\nservo 1020 0 zz\n");
        assert_eq!(
            decode(&text).err().as_deref(),
            Some("line 2: the control table is not hex")
        );
        // Not ASCII where the hex is: refused, not a panic.
        let text = format!("{HEADER}\nservo 1020 0 0é0\n");
        assert_eq!(
            decode(&text).err().as_deref(),
            Some("line 2: the control table is not hex")
        );
        let text = format!("{HEADER}\nservo 9999 0 00\n");
        assert!(decode(&text).is_err_and(|e| e.starts_with("line 2: a model")));
        let text = format!("{HEADER}\nservo 1020 0 0000\n");
        assert!(decode(&text).is_err(), "a table of the wrong size");
    }
}
