//! Keeping the CPUs quick to wake while the arm is driven.
//!
//! A control cycle hands bytes between the serial driver and armctl twice;
//! each hand-over wakes a thread, and a CPU that has gone idle takes time to
//! wake. On bare metal that is a few µs, but on a virtual machine whose
//! vCPUs halt when idle it is tens of µs: 10 % of a 4 Mbps cycle. Linux's
//! PM QoS interface lets a program ask that CPUs wake within a bound while
//! it holds the request: write the bound in µs to `/dev/cpu_dma_latency`
//! and keep the file open. Real-time controllers (LinuxCNC, EtherCAT
//! masters, `cyclictest`) do the same. The cost is power: CPUs poll instead
//! of sleeping until the request is dropped.

use std::fmt;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The kernel's PM QoS device for CPU wake-up latency.
pub const CPU_DMA_LATENCY: &str = "/dev/cpu_dma_latency";

/// A held request that CPUs wake within a bound; dropped, it ends.
#[derive(Debug)]
pub struct CpuLatencyRequest {
    /// Kept open: closing the file withdraws the request.
    _file: File,
    path: PathBuf,
    max_us: u32,
}

/// A request that could not be made, with what to do about it.
#[derive(Debug)]
pub struct CpuLatencyError {
    /// The device.
    pub path: PathBuf,
    /// What the system said.
    pub source: std::io::Error,
}

impl fmt::Display for CpuLatencyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.path.display();
        match self.source.kind() {
            std::io::ErrorKind::PermissionDenied => write!(
                f,
                "{p}: permission denied: holding CPUs awake needs write access to it\n  \
                 hint: run as root, or let a group write it with a udev rule such as \
                 KERNEL==\"cpu_dma_latency\", GROUP=\"dialout\", MODE=\"0660\""
            ),
            std::io::ErrorKind::NotFound => write!(
                f,
                "{p}: no such device: this kernel has no PM QoS latency device\n  \
                 hint: drop --low-latency; the arm works without it, with slower cycles"
            ),
            _ => write!(f, "{p}: {}", self.source),
        }
    }
}

// No `source()`: the message already says what the system said, and a
// chained cause would repeat it after the hint.
impl std::error::Error for CpuLatencyError {}

impl CpuLatencyRequest {
    /// Asks, through [`CPU_DMA_LATENCY`], that CPUs wake within `max_us` µs
    /// (0: never enter an idle state slower than polling).
    pub fn hold(max_us: u32) -> Result<CpuLatencyRequest, CpuLatencyError> {
        CpuLatencyRequest::hold_at(Path::new(CPU_DMA_LATENCY), max_us)
    }

    /// The same through the device at `path`.
    pub fn hold_at(path: &Path, max_us: u32) -> Result<CpuLatencyRequest, CpuLatencyError> {
        let fail = |source| CpuLatencyError {
            path: path.to_path_buf(),
            source,
        };
        // The device takes a native-endian i32; larger bounds mean "no bound".
        let value = i32::try_from(max_us).unwrap_or(i32::MAX);
        // Write access is all a request needs (a udev rule may grant no more).
        let mut file = OpenOptions::new().write(true).open(path).map_err(fail)?;
        file.write_all(&value.to_ne_bytes()).map_err(fail)?;
        Ok(CpuLatencyRequest {
            _file: file,
            path: path.to_path_buf(),
            max_us,
        })
    }

    /// The bound asked for, µs.
    pub fn max_us(&self) -> u32 {
        self.max_us
    }

    /// The device the request is held on.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The bound in force for the whole system, µs (see [`in_force_us`]).
    pub fn in_force_us(&self) -> Option<i32> {
        in_force_us(&self.path)
    }
}

/// The bound in force for the whole system, µs, as the PM QoS device at
/// `path` reports it (the smallest of all requests held), if it may be read.
pub fn in_force_us(path: &Path) -> Option<i32> {
    let mut bytes = [0u8; 4];
    File::open(path)
        .and_then(|mut f| f.read_exact(&mut bytes))
        .ok()?;
    Some(i32::from_ne_bytes(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_the_bound_as_a_native_i32_and_keeps_the_file() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let path = dir.path().join("cpu_dma_latency");
        std::fs::write(&path, b"").unwrap_or_else(|e| panic!("{e}"));
        let req = CpuLatencyRequest::hold_at(&path, 7).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(req.max_us(), 7);
        assert_eq!(req.path(), path);
        let written = std::fs::read(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(written, 7i32.to_ne_bytes());
    }

    #[test]
    fn a_bound_past_i32_means_no_bound() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let path = dir.path().join("cpu_dma_latency");
        std::fs::write(&path, b"").unwrap_or_else(|e| panic!("{e}"));
        let _req = CpuLatencyRequest::hold_at(&path, u32::MAX).unwrap_or_else(|e| panic!("{e}"));
        let written = std::fs::read(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(written, i32::MAX.to_ne_bytes());
    }

    #[test]
    fn a_missing_device_is_named_with_what_to_do() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let path = dir.path().join("no_such_device");
        let e = CpuLatencyRequest::hold_at(&path, 0).expect_err("there is no device");
        let text = e.to_string();
        assert!(text.contains("no_such_device"), "{text}");
        assert!(text.contains("no such device"), "{text}");
        assert!(text.contains("--low-latency"), "{text}");
    }

    #[test]
    fn permission_denied_says_how_to_grant_it() {
        let e = CpuLatencyError {
            path: PathBuf::from(CPU_DMA_LATENCY),
            source: std::io::Error::from(std::io::ErrorKind::PermissionDenied),
        };
        let text = e.to_string();
        assert!(
            text.contains("/dev/cpu_dma_latency: permission denied"),
            "{text}"
        );
        assert!(text.contains("udev rule"), "{text}");
    }

    /// On a machine where the real device can be opened, the request is in
    /// force while held (the kernel reports the smallest bound held).
    #[test]
    fn the_real_device_reports_the_bound_while_it_is_held() {
        let req = match CpuLatencyRequest::hold(0) {
            Ok(r) => r,
            // Not permitted or not there: the error paths are tested above.
            Err(e) => {
                eprintln!("skipped: {e}");
                return;
            }
        };
        assert_eq!(req.in_force_us(), Some(0));
    }
}
