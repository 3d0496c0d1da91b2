//! Finding servos: broadcast pings that survive a garbled reply, and pings
//! by id that try again. A garbled reply ends a broadcast's listening (the
//! replies after it would be read out of place), and its late companions
//! would pass for the next operation's replies; both are handled here once,
//! for `scan` and for first set-up.

use super::bus::{BusError, ErrorKind, PingInfo, ServoBus};
use std::collections::BTreeMap;

/// What a scan at one baud found.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Heard {
    /// Each id that answered, with what it said: one entry per servo, so an
    /// id two servos share (heard twice in one pass) is there twice.
    pub found: BTreeMap<u8, Vec<PingInfo>>,
    /// Replies that stayed garbled after every attempt: the id, when it was
    /// asked by id (a garbled broadcast reply names no one), and why.
    pub unreadable: Vec<(Option<u8>, String)>,
}

/// Broadcast pings until one pass ends cleanly or `attempts` are made; the
/// line is let go quiet after a pass that was cut short, and every pass's
/// answers are kept. A servo heard in two passes is one servo; an id heard
/// twice in one pass is two servos sharing it.
pub fn broadcast<B: ServoBus>(bus: &mut B, attempts: u32) -> Result<Heard, B::Error> {
    let mut out = Heard::default();
    let mut last_error = None;
    for _ in 0..attempts.max(1) {
        let pass = bus.broadcast_ping()?;
        let mut heard: BTreeMap<u8, Vec<PingInfo>> = BTreeMap::new();
        for p in pass.replies {
            heard.entry(p.id).or_default().push(p.data);
        }
        for (id, servos) in heard {
            let known = out.found.entry(id).or_default();
            if servos.len() > known.len() {
                *known = servos;
            }
        }
        match pass.cut_short {
            None => return Ok(out),
            Some(e) => {
                last_error = Some(e.to_string());
                bus.settle()?;
            }
        }
    }
    out.unreadable.extend(last_error.map(|e| (None, e)));
    Ok(out)
}

/// Pings each of `ids`, trying a timeout or a garbled reply again up to
/// `attempts` times in all; `each` is called before each id with the id
/// and how many servos answered so far (progress).
pub fn by_id<B: ServoBus>(
    bus: &mut B,
    ids: &[u8],
    attempts: u32,
    mut each: impl FnMut(u8, usize),
) -> Result<Heard, B::Error> {
    let mut out = Heard::default();
    for &id in ids {
        // Said before the ping: a progress line shows the id being tried.
        each(id, out.found.len());
        let mut garbled = None;
        for _ in 0..attempts.max(1) {
            match bus.ping(id) {
                Ok(p) => {
                    out.found.insert(p.id, vec![p.data]);
                    garbled = None;
                    break;
                }
                Err(e) => {
                    match e.kind() {
                        // Silence: no servo there, or a reply lost.
                        ErrorKind::Timeout => {}
                        ErrorKind::Io => return Err(e),
                        _ => garbled = Some(e.to_string()),
                    }
                    bus.settle()?;
                }
            }
        }
        out.unreadable.extend(garbled.map(|e| (Some(id), e)));
    }
    Ok(out)
}
