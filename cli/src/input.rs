//! Reading stdin a line at a time on a thread of its own, so a command can
//! wait for a line while it keeps working (a live table, a served pty, the
//! health checks of a stream) and act on a signal at once.
//!
//! Lines are read as bytes: a line that is not UTF-8, or longer than
//! [`MAX_LINE_BYTES`], is one bad line (reported by number, skipped), never
//! the end of the stream.

use std::io::{BufRead, ErrorKind};
use std::sync::mpsc;

/// The longest line taken; a longer one is reported as bad, and the rest of
/// it is skipped without being kept in memory.
pub(crate) const MAX_LINE_BYTES: usize = 64 * 1024;

/// One line of input: its number (from 1) and its text, or why it has none.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct InputLine {
    /// Line number, counting every line (blank and comment lines too).
    pub(crate) number: usize,
    /// The text without its line ending, or why the line was unreadable.
    pub(crate) text: Result<String, String>,
}

impl InputLine {
    /// Blank lines and `#` comments, which streams skip.
    pub(crate) fn is_blank_or_comment(&self) -> bool {
        self.text.as_ref().is_ok_and(|t| {
            let t = t.trim();
            t.is_empty() || t.starts_with('#')
        })
    }
}

/// Reads one line of at most [`MAX_LINE_BYTES`] into `buf` (without the
/// newline). Returns `Ok(None)` at end of input, `Ok(Some(false))` for a line
/// cut short because it was too long (its rest consumed).
fn read_line(reader: &mut impl BufRead, buf: &mut Vec<u8>) -> std::io::Result<Option<bool>> {
    buf.clear();
    let mut any = false;
    let mut too_long = false;
    loop {
        let chunk = match reader.fill_buf() {
            Ok(c) => c,
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if chunk.is_empty() {
            return Ok(any.then_some(!too_long));
        }
        any = true;
        let (take, done) = match chunk.iter().position(|&b| b == b'\n') {
            Some(i) => (i, true),
            None => (chunk.len(), false),
        };
        if !too_long {
            let room = MAX_LINE_BYTES.saturating_sub(buf.len());
            if take > room {
                too_long = true;
                buf.clear();
            } else {
                buf.extend_from_slice(&chunk[..take]);
            }
        }
        reader.consume(if done { take + 1 } else { take });
        if done {
            return Ok(Some(!too_long));
        }
    }
}

/// The text of a raw line, or why it is unreadable.
fn decode(bytes: &[u8], whole: bool) -> Result<String, String> {
    if !whole {
        return Err(format!("longer than {MAX_LINE_BYTES} bytes"));
    }
    let bytes = bytes.strip_suffix(b"\r").unwrap_or(bytes);
    String::from_utf8(bytes.to_vec()).map_err(|e| {
        format!(
            "not UTF-8 text (invalid byte at column {})",
            e.utf8_error().valid_up_to() + 1
        )
    })
}

/// Lines read ahead of the one being handled, at most. A producer faster
/// than the arm (a script piping a file) then waits on the pipe instead of
/// queueing its whole output in memory: a stream at 100 Hz runs for days.
pub(crate) const READ_AHEAD_LINES: usize = 64;

/// The lines of `reader`, numbered; `None` marks the end (or a read error).
/// At most [`READ_AHEAD_LINES`] wait to be taken.
pub(crate) fn lines_of(
    mut reader: impl BufRead + Send + 'static,
) -> mpsc::Receiver<Option<InputLine>> {
    let (tx, rx) = mpsc::sync_channel(READ_AHEAD_LINES);
    std::thread::spawn(move || {
        let mut buf = Vec::new();
        let mut number = 0;
        while let Ok(Some(whole)) = read_line(&mut reader, &mut buf) {
            number += 1;
            let line = InputLine {
                number,
                text: decode(&buf, whole),
            };
            if tx.send(Some(line)).is_err() {
                return;
            }
        }
        let _ = tx.send(None);
    });
    rx
}

/// The next line of `lines`, `out` flushed first whenever none is waiting:
/// a stream answers each line at once when lines come one at a time (a
/// person, a camera), and in one write for a burst (a file piped in),
/// instead of a write a line. `None` at the end.
pub(crate) fn next_flushing(
    lines: &mpsc::Receiver<Option<InputLine>>,
    out: &mut dyn std::io::Write,
) -> std::io::Result<Option<InputLine>> {
    let next = match lines.try_recv() {
        Ok(line) => line,
        Err(mpsc::TryRecvError::Disconnected) => None,
        Err(mpsc::TryRecvError::Empty) => {
            out.flush()?;
            lines.recv().ok().flatten()
        }
    };
    if next.is_none() {
        out.flush()?;
    }
    Ok(next)
}

/// The lines of stdin, numbered; `None` marks its end (or a read error).
pub(crate) fn stdin_lines() -> mpsc::Receiver<Option<InputLine>> {
    lines_of(std::io::BufReader::new(std::io::stdin()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(bytes: &'static [u8]) -> Vec<InputLine> {
        let rx = lines_of(std::io::Cursor::new(bytes));
        let mut out = Vec::new();
        while let Ok(Some(l)) = rx.recv() {
            out.push(l);
        }
        out
    }

    #[test]
    fn bad_bytes_are_one_bad_line_and_the_stream_goes_on() {
        let lines = all(b"0.3 0 0.2\n\xff\xfe 1 2\n0.3 0.1 0.2\r\n# c\n");
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0].text.as_deref(), Ok("0.3 0 0.2"));
        assert_eq!(lines[1].number, 2);
        assert!(lines[1]
            .text
            .as_ref()
            .is_err_and(|e| e.contains("not UTF-8") && e.contains("column 1")));
        assert_eq!(lines[2].text.as_deref(), Ok("0.3 0.1 0.2"));
        assert!(lines[3].is_blank_or_comment());
    }

    #[test]
    fn a_last_line_without_newline_counts() {
        let lines = all(b"a\nb");
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[1].text.as_deref(), Ok("b"));
        assert!(all(b"").is_empty());
    }

    #[test]
    fn an_overlong_line_is_refused_without_keeping_it() {
        let mut text = vec![b'1'; MAX_LINE_BYTES + 10];
        text.extend_from_slice(b"\nnext\n");
        let rx = lines_of(std::io::Cursor::new(text));
        let first = rx.recv().ok().flatten();
        assert!(first.is_some_and(|l| l.text.is_err_and(|e| e.contains("longer than"))));
        let second = rx.recv().ok().flatten();
        assert_eq!(
            second.map(|l| (l.number, l.text)),
            Some((2, Ok("next".into())))
        );
    }
}
