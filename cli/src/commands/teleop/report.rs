//! What `armctl teleop` shows while the pairs run: each pair's observer
//! (the library's loop tells it) posts its second's figures to a board and
//! writes its frames to the recording; this thread reads the board and
//! prints the live line on stderr, or each pair's JSON object a second,
//! and the run's summary at the end.

use super::PairConfig;
use crate::recording::{Writer, LEADER_TOPIC, TOPIC};
use armctl::motion::teleop::{Observer, Pair, Second, SinkError, Totals};
use armctl::record::Frame;
use armctl::servo::FamilyBus;
use std::io::Write;
use std::sync::Mutex;
use std::time::Duration;

/// Each pair's latest second, and whether it is new.
pub(super) struct Board(Mutex<Vec<(Second, bool)>>);

impl Board {
    pub(super) fn new(pairs: usize) -> Board {
        Board(Mutex::new(vec![(Second::default(), false); pairs]))
    }

    fn post(&self, slot: usize, second: &Second) {
        if let Ok(mut board) = self.0.lock() {
            if let Some(entry) = board.get_mut(slot) {
                *entry = (second.clone(), true);
            }
        }
    }

    /// The seconds to show: the new ones (JSON), or all once any is new
    /// (the live line).
    fn fresh(&self, json_out: bool) -> Vec<(usize, Second)> {
        match self.0.lock() {
            Ok(mut board) if board.iter().any(|(_, f)| *f) => board
                .iter_mut()
                .enumerate()
                .map(|(i, (s, f))| (i, std::mem::replace(f, false), s.clone()))
                .filter(|(_, was, _)| !json_out || *was)
                .map(|(i, _, s)| (i, s))
                .collect(),
            _ => Vec::new(),
        }
    }
}

/// Where a pair records: the file, its topics and the joints' names.
struct Recorder<'a> {
    writer: &'a Mutex<Writer>,
    topic: String,
    leader_topic: String,
    names: Vec<String>,
    leader_names: Vec<String>,
}

/// One pair's observer.
pub(super) struct Reporter<'a> {
    slot: usize,
    label: String,
    board: &'a Board,
    recorder: Option<Recorder<'a>>,
}

impl<'a> Reporter<'a> {
    pub(super) fn new(
        slot: usize,
        pair: &Pair<'_, '_, FamilyBus>,
        board: &'a Board,
        writer: Option<&'a Mutex<Writer>>,
    ) -> Reporter<'a> {
        let (topic, leader_topic) = if pair.label.is_empty() {
            (TOPIC.to_string(), LEADER_TOPIC.to_string())
        } else {
            (
                format!("/{}{TOPIC}", pair.label),
                format!("/{}{LEADER_TOPIC}", pair.label),
            )
        };
        Reporter {
            slot,
            label: pair.label.clone(),
            board,
            recorder: writer.map(|writer| Recorder {
                writer,
                topic,
                leader_topic,
                names: pair.follower.arm().joint_names(),
                leader_names: pair.leader.joint_names(),
            }),
        }
    }

    fn writer(&self) -> Result<Option<std::sync::MutexGuard<'_, Writer>>, SinkError> {
        match &self.recorder {
            None => Ok(None),
            Some(r) => r
                .writer
                .lock()
                .map(Some)
                .map_err(|_| "the recording's writer failed".into()),
        }
    }
}

impl Observer for Reporter<'_> {
    fn said(&mut self, text: &str) {
        let of = if self.label.is_empty() {
            String::new()
        } else {
            format!("{}: ", self.label)
        };
        eprintln!("\narmctl teleop: {of}{text}");
    }

    fn second(&mut self, second: &Second) -> Result<(), SinkError> {
        self.board.post(self.slot, second);
        if let Some(mut w) = self.writer()? {
            w.flush().map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    fn record(&mut self, follower: &Frame, leader: &Frame) -> Result<(), SinkError> {
        let ns = crate::recording::unix_ns();
        let (Some(r), Some(mut w)) = (&self.recorder, self.writer()?) else {
            return Ok(());
        };
        w.write_on(&r.topic, &r.names, follower, ns)
            .map_err(|e| e.to_string())?;
        w.write_on(&r.leader_topic, &r.leader_names, leader, ns)
            .map_err(|e| e.to_string())?;
        Ok(())
    }
}

/// A pair's figures, named, where there are several.
#[derive(serde::Serialize)]
struct Named<'a, T: serde::Serialize> {
    pair: &'a str,
    #[serde(flatten)]
    figures: &'a T,
}

/// `figures` as a JSON line, with the pair's name where there are several.
fn json_of<T: serde::Serialize>(
    out: &mut dyn Write,
    pair: &str,
    figures: &T,
) -> crate::exit::CliResult<()> {
    if pair.is_empty() {
        crate::report::json_line(out, figures)
    } else {
        crate::report::json_line(out, &Named { pair, figures })
    }
}

/// Reports the pairs' figures until `run` has ended: the live line on
/// stderr (rewritten in place), or each pair's JSON object a second.
pub(super) fn report_while<T>(
    run: &std::thread::ScopedJoinHandle<'_, T>,
    board: &Board,
    pairs: &[PairConfig<'_>],
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    let label = |i: usize| pairs.get(i).map_or("", |p| p.label.as_str());
    while !run.is_finished() {
        std::thread::sleep(Duration::from_millis(20));
        let fresh = board.fresh(json_out);
        if fresh.is_empty() {
            continue;
        }
        if json_out {
            for (i, second) in &fresh {
                json_of(out, label(*i), second)?;
            }
            out.flush()?;
        } else {
            let parts: Vec<String> = fresh.iter().map(|(i, s)| live(label(*i), s)).collect();
            eprint!("\rarmctl teleop: {}   ", parts.join("; "));
        }
    }
    Ok(())
}

/// A pair's part of the live line.
fn live(label: &str, s: &Second) -> String {
    format!(
        "{}{:.1} Hz, lag {:.1} ms ({:.1} cycles), {} clamped, worst joint error {:.2}°{}",
        if label.is_empty() {
            String::new()
        } else {
            format!("{label} ")
        },
        s.rate_hz,
        s.lag_ms,
        s.lag_cycles,
        s.clamps,
        s.worst_error_deg,
        s.speed_capped
            .as_ref()
            .map_or_else(String::new, |c| format!(
                ", capped at {:.0} °/s ([motion] max_velocity_dps; {} wanted {:.0} °/s)",
                c.cap_dps, c.dof, c.wanted_dps
            ))
    )
}

/// Each pair's figures over its run, as `--json`'s last objects.
pub(super) fn totals(
    pairs: &[PairConfig<'_>],
    totals: &[Totals],
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    for (p, t) in pairs.iter().zip(totals) {
        json_of(out, &p.label, t)?;
    }
    Ok(())
}
