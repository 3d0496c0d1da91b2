//! Recordings as plain CSV: a header `time_s,<name>,…`, then a line a
//! frame, seconds and degrees, written a line at a time and flushed every
//! second, so a recording cut short reads up to its last flushed line.

use super::{Frame, Recording};
use std::io::Write;

/// A CSV recording being written.
pub struct CsvWriter<W: Write> {
    out: W,
    columns: usize,
    line: String,
}

impl<W: Write> CsvWriter<W> {
    /// Starts the file with its header.
    pub fn create(mut out: W, names: &[String]) -> std::io::Result<CsvWriter<W>> {
        writeln!(out, "time_s,{}", names.join(","))?;
        Ok(CsvWriter {
            out,
            columns: names.len(),
            line: String::new(),
        })
    }

    /// Writes one frame's time and positions (degrees, to a thousandth).
    pub fn write(&mut self, time_s: f64, position_rad: &[f64]) -> std::io::Result<()> {
        use std::fmt::Write as _;
        self.line.clear();
        // Formatting into a String cannot fail.
        let _ = write!(self.line, "{time_s:.6}");
        for p in position_rad.iter().take(self.columns) {
            // `+ 0.0` makes −0 read as 0.
            let _ = write!(self.line, ",{:.4}", p.to_degrees() + 0.0);
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }

    /// Writes out what is buffered.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// The output back, flushed.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// A CSV recording that could not be read: the line and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {why}")]
pub struct CsvError {
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub why: String,
}

/// What a CSV file holds, and whether its last line was cut short (a
/// recording interrupted mid-line: that line is left out).
#[derive(Debug, Clone, PartialEq)]
pub struct CsvRead {
    /// The recording (positions only).
    pub recording: Recording,
    /// The last line, cut short, where it was.
    pub cut_short: Option<usize>,
}

/// Reads a CSV recording: the header names the columns (`time_s` first);
/// every other line is a frame of numbers (`nan` and `inf` are read, for
/// [`Recording::check`] to refuse with the frame's index).
pub fn read_csv(text: &str) -> Result<CsvRead, CsvError> {
    let mut lines = text.lines().enumerate();
    let (_, header) = lines.next().ok_or(CsvError {
        line: 1,
        why: "the file is empty".to_string(),
    })?;
    let mut columns = header.split(',').map(str::trim);
    if columns.next() != Some("time_s") {
        return Err(CsvError {
            line: 1,
            why: "the header must begin with `time_s`".to_string(),
        });
    }
    let names: Vec<String> = columns.map(str::to_string).collect();
    if names.is_empty() || names.iter().any(String::is_empty) {
        return Err(CsvError {
            line: 1,
            why: "the header must name a column for every joint after `time_s`".to_string(),
        });
    }
    let mut frames = Vec::new();
    let mut cut_short = None;
    let ends_with_newline = text.ends_with('\n');
    let count = text.lines().count();
    for (i, line) in lines {
        let number = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        // Every line written ends with a newline: a last line without one
        // was cut short mid-line (its last number may look whole).
        if number == count && !ends_with_newline {
            cut_short = Some(number);
            break;
        }
        let values: Result<Vec<f64>, _> =
            line.split(',').map(|v| v.trim().parse::<f64>()).collect();
        let values = match values {
            Ok(v) if v.len() == names.len() + 1 => v,
            Ok(v) => {
                return Err(CsvError {
                    line: number,
                    why: format!("{} values for {} columns", v.len(), names.len() + 1),
                })
            }
            Err(e) => {
                return Err(CsvError {
                    line: number,
                    why: format!("not a number: {e}"),
                })
            }
        };
        frames.push(Frame {
            time_s: values[0],
            position_rad: values[1..].iter().map(|d| d.to_radians()).collect(),
            velocity_rad_s: Vec::new(),
            effort_a: Vec::new(),
        });
    }
    Ok(CsvRead {
        recording: Recording { names, frames },
        cut_short,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_reads_back_and_a_cut_line_is_left_out() {
        let names = vec!["pan".to_string(), "lift".to_string()];
        let mut w = CsvWriter::create(Vec::new(), &names).unwrap_or_else(|e| panic!("{e}"));
        for i in 0..5 {
            let t = i as f64 * 0.01;
            w.write(t, &[t, -t]).unwrap_or_else(|e| panic!("{e}"));
        }
        let bytes = w.finish().unwrap_or_else(|e| panic!("{e}"));
        let text = String::from_utf8(bytes).unwrap_or_default();
        assert!(
            text.starts_with("time_s,pan,lift\n0.000000,0.0000,0.0000\n"),
            "{text}"
        );
        let read = read_csv(&text).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(read.cut_short, None);
        assert_eq!(read.recording.names, names);
        assert_eq!(read.recording.frames.len(), 5);
        let f = &read.recording.frames[4];
        assert!((f.time_s - 0.04).abs() < 1e-9 && (f.position_rad[1] + 0.04).abs() < 1e-6);
        let cut = &text[..text.len() - 6];
        let read = read_csv(cut).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((read.recording.frames.len(), read.cut_short), (4, Some(6)));
        assert!(read_csv("t,a\n").unwrap_err().why.contains("time_s"));
        assert_eq!(read_csv("time_s,a\n0,1,2\n0.1,1\n").unwrap_err().line, 2);
        let nan = read_csv("time_s,a\n0,nan\n").unwrap_or_else(|e| panic!("{e}"));
        assert!(nan.recording.check().is_err());
    }
}
