//! `armctl ports`: serial ports, and whether a USB adapter's latency timer
//! will slow the bus down.

use serde_json::json;
use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

/// A port as listed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct PortInfo {
    pub(crate) path: String,
    pub(crate) usb: Option<(u16, u16, Option<String>, Option<String>)>,
    /// The FTDI-style latency timer, ms, if the adapter has one.
    pub(crate) latency_ms: Option<u32>,
}

/// Reads `<sysfs>/bus/usb-serial/devices/<tty>/latency_timer`.
pub(crate) fn latency_timer_ms(sysfs: &Path, tty: &str) -> Option<u32> {
    let path = sysfs
        .join("bus/usb-serial/devices")
        .join(tty)
        .join("latency_timer");
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

/// The warning and fix for a latency timer above 1 ms, if any.
pub(crate) fn latency_advice(tty: &str, ms: u32) -> Option<String> {
    (ms > 1).then(|| {
        format!(
            "{tty}: the USB latency timer is {ms} ms, which caps the bus at about {} round trips/s; \
             set it to 1 ms: `echo 1 | sudo tee /sys/bus/usb-serial/devices/{tty}/latency_timer` \
             (or a udev rule: ACTION==\"add\", SUBSYSTEM==\"usb-serial\", DRIVER==\"ftdi_sio\", ATTR{{latency_timer}}=\"1\")",
            1000 / ms.max(1) / 2
        )
    })
}

/// The serial ports' paths, as `armctl ports` lists them.
pub(crate) fn paths() -> Vec<String> {
    list().into_iter().map(|p| p.path).collect()
}

fn list() -> Vec<PortInfo> {
    // serialport panics if /sys/class/tty is missing (containers), so look first.
    if !Path::new("/sys/class/tty").is_dir() {
        return Vec::new();
    }
    let ports = serialport::available_ports().unwrap_or_default();
    ports
        .into_iter()
        .map(|p| {
            let tty = p.port_name.rsplit('/').next().unwrap_or("").to_string();
            let usb = match p.port_type {
                serialport::SerialPortType::UsbPort(u) => {
                    Some((u.vid, u.pid, u.manufacturer, u.product))
                }
                _ => None,
            };
            PortInfo {
                latency_ms: latency_timer_ms(Path::new("/sys"), &tty),
                path: p.port_name,
                usb,
            }
        })
        .collect()
}

pub(crate) fn run(json_out: bool, out: &mut dyn Write) -> crate::exit::CliResult<ExitCode> {
    let ports = list();
    if json_out {
        let rows: Vec<_> = ports
            .iter()
            .map(|p| {
                json!({
                    "path": p.path,
                    "usb": p.usb.as_ref().map(|(v, pid, m, prod)| json!({"vid": format!("{v:04x}"), "pid": format!("{pid:04x}"), "manufacturer": m, "product": prod})),
                    "latency_timer_ms": p.latency_ms,
                })
            })
            .collect();
        writeln!(out, "{}", json!({ "ports": rows }))?;
    } else if ports.is_empty() {
        writeln!(
            out,
            "no serial ports found (is the USB adapter plugged in?)"
        )?;
    } else {
        for p in &ports {
            match &p.usb {
                Some((v, pid, m, prod)) => writeln!(
                    out,
                    "{}  USB {v:04x}:{pid:04x}  {} {}",
                    p.path,
                    m.as_deref().unwrap_or(""),
                    prod.as_deref().unwrap_or("")
                )?,
                None => writeln!(out, "{}", p.path)?,
            }
        }
    }
    for p in &ports {
        let tty = p.path.rsplit('/').next().unwrap_or("");
        if let Some(advice) = p.latency_ms.and_then(|ms| latency_advice(tty, ms)) {
            eprintln!("warning: {advice}");
        }
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_latency_timer_from_sysfs() {
        let dir = std::env::temp_dir().join(format!("armctl-sysfs-{}", std::process::id()));
        let dev = dir.join("bus/usb-serial/devices/ttyUSB0");
        std::fs::create_dir_all(&dev).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dev.join("latency_timer"), "16\n").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(latency_timer_ms(&dir, "ttyUSB0"), Some(16));
        assert_eq!(latency_timer_ms(&dir, "ttyUSB1"), None);
        let advice = latency_advice("ttyUSB0", 16).unwrap_or_default();
        assert!(
            advice.contains("16 ms") && advice.contains("latency_timer"),
            "{advice}"
        );
        assert_eq!(latency_advice("ttyUSB0", 1), None);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
