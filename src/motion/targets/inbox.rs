//! Where targets wait for the loop: the newest one (a newer target
//! replaces one not yet taken, so nothing queues up) and what became of
//! every target filed, shared between the threads that receive them and
//! the loop that sends them.

use super::latency::Latencies;
use super::{Rejection, Target};
use crate::motion::wake::Wake;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// What became of the targets, for a status.
#[derive(Debug, Clone, Default)]
pub struct TargetCounts {
    /// Targets received, accepted, and refused (by the checks, or by the
    /// arm: too far, in a zone).
    pub received: u64,
    /// Of those received, the ones that passed the checks.
    pub accepted: u64,
    /// Refused, by the checks or by the arm.
    pub rejected: u64,
    /// Refusals by reason.
    pub by_reason: BTreeMap<&'static str, u64>,
    /// The last refusal, said as the front end said it.
    pub last_rejection: Option<String>,
    /// Targets replaced before the loop took them.
    pub superseded: u64,
    /// Targets sent to the servos.
    pub targets_sent: u64,
    /// Of those, the ones out of reach (the closest pose was sent).
    pub not_reached: u64,
}

/// The newest target waiting, when its sender published it (ns since the
/// Unix epoch, if it said), and the counts.
#[derive(Debug, Default)]
pub struct Inbox {
    newest: Option<(Target, Option<i64>)>,
    /// What became of the targets so far.
    pub counts: TargetCounts,
    /// Publish to Sync Write, over the targets that said when they were
    /// published.
    pub latency: Latencies,
}

impl Inbox {
    /// Files a target checked as `outcome`, published at `sent_ns`. A
    /// refusal is counted, and its text (`what`: the text) given back for
    /// the front end to say.
    pub fn file(
        &mut self,
        what: &str,
        outcome: Result<Target, Rejection>,
        sent_ns: Option<i64>,
    ) -> Option<String> {
        self.counts.received += 1;
        match outcome {
            Ok(t) => {
                self.counts.accepted += 1;
                if self.newest.replace((t, sent_ns)).is_some() {
                    self.counts.superseded += 1;
                }
                None
            }
            Err(r) => Some(self.refuse(what, r)),
        }
    }

    /// Counts a refusal (of a target, or of one the arm could not take);
    /// its text (`what`: the text) comes back to be said.
    pub fn refuse(&mut self, what: &str, r: Rejection) -> String {
        self.counts.rejected += 1;
        *self.counts.by_reason.entry(r.reason).or_default() += 1;
        let text = format!("{what}: {}", r.text);
        self.last_rejection_is(&text);
        text
    }

    fn last_rejection_is(&mut self, text: &str) {
        match self.counts.last_rejection.as_mut() {
            Some(last) => text.clone_into(last),
            None => self.counts.last_rejection = Some(text.to_string()),
        }
    }

    /// The newest target and when it was published, if one came since the
    /// last call.
    pub fn take(&mut self) -> Option<(Target, Option<i64>)> {
        self.newest.take()
    }

    /// Whether a target waits.
    pub fn has_target(&self) -> bool {
        self.newest.is_some()
    }
}

/// An inbox shared between threads, with the wake that ends the loop's
/// wait when a target is filed.
#[derive(Debug, Default)]
pub struct Mailbox {
    inbox: Mutex<Inbox>,
    wake: Arc<Wake>,
}

impl Mailbox {
    /// Empty, shared.
    pub fn new() -> Arc<Mailbox> {
        Arc::new(Mailbox::default())
    }

    /// Files `outcome` (see [`Inbox::file`]) and wakes the loop when it is
    /// a target; a refusal's text comes back to be said.
    pub fn file(
        &self,
        what: &str,
        outcome: Result<Target, Rejection>,
        sent_ns: Option<i64>,
    ) -> Option<String> {
        let refused = self.lock().file(what, outcome, sent_ns);
        if refused.is_none() {
            self.wake.raise();
        }
        refused
    }

    /// The inbox, locked (a panic elsewhere does not lose the counts).
    pub fn lock(&self) -> MutexGuard<'_, Inbox> {
        self.inbox.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The wake a loop that sends these targets waits on (give it to
    /// [`crate::motion::Cycle::woken_by`]).
    pub fn wake(&self) -> Arc<Wake> {
        Arc::clone(&self.wake)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn the_newest_target_wins() {
        let mut inbox = Inbox::default();
        assert_eq!(inbox.file("p", Ok(Target::Point(DVec3::X)), None), None);
        inbox.file("p", Ok(Target::Point(DVec3::Y)), Some(5));
        let said = inbox.file("p", Err(Rejection::new("stale", "old")), None);
        assert_eq!(said.as_deref(), Some("p: old"));
        assert_eq!(inbox.take(), Some((Target::Point(DVec3::Y), Some(5))));
        assert_eq!(inbox.take(), None);
        let c = &inbox.counts;
        assert_eq!(
            (c.received, c.accepted, c.rejected, c.superseded),
            (3, 2, 1, 1)
        );
        assert_eq!(c.by_reason.get("stale"), Some(&1));
        assert_eq!(c.last_rejection.as_deref(), Some("p: old"));
    }
}
