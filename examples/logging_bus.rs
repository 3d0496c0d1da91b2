//! A `ServoBus` backend of one's own: this one wraps another bus and logs
//! every operation with its time and result, the way a protocol analyser
//! would, while the arm runs on it unchanged (any `ServoBus` drives an
//! `Arm`).
//!
//! `cargo run --example logging_bus` (the simulated bus).

use armctl::config::ArmConfig;
use armctl::connection::{open, Where};
use armctl::ik::Goal;
use armctl::motion::Mover;
use armctl::servo::capability::{self, FastSyncRead, Reboot};
use armctl::servo::{Arm, Broadcast, BusFailure, PingInfo, ServoBus, Status, SyncReplies};
use armctl::servo::{SyncRead, SyncWrite};
use std::time::Instant;

/// Another bus, each call logged on stderr.
struct Logged<B> {
    inner: B,
    began: Instant,
}

impl<B: ServoBus> Logged<B> {
    /// Logs `what` and how it ended, and passes the result on.
    fn log<T, E: std::fmt::Display>(&self, what: String, result: Result<T, E>) -> Result<T, E> {
        let ms = self.began.elapsed().as_secs_f64() * 1e3;
        match &result {
            Ok(_) => eprintln!("{ms:9.3} ms  {what}"),
            Err(e) => eprintln!("{ms:9.3} ms  {what}: {e}"),
        }
        result
    }
}

impl<B: ServoBus> ServoBus for Logged<B> {
    type Error = B::Error;

    fn ping(&mut self, id: u8) -> Result<Status<PingInfo>, B::Error> {
        let r = self.inner.ping(id);
        self.log(format!("ping {id}"), r)
    }

    fn broadcast_ping(&mut self) -> Result<Broadcast<B::Error>, B::Error> {
        let r = self.inner.broadcast_ping();
        self.log("broadcast ping".into(), r)
    }

    fn read(&mut self, id: u8, address: u16, length: u16) -> Result<Status<Vec<u8>>, Self::Error> {
        let r = self.inner.read(id, address, length);
        self.log(format!("read {length} bytes at {address} of {id}"), r)
    }

    fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<Status<()>, B::Error> {
        let r = self.inner.write(id, address, data);
        self.log(format!("write {data:02X?} at {address} of {id}"), r)
    }

    fn sync_write(&mut self, write: SyncWrite) -> Result<(), Self::Error> {
        let r = self.inner.sync_write(write);
        let SyncWrite { ids, address, .. } = write;
        self.log(
            format!("sync write {} bytes at {address} to {ids:?}", write.length),
            r,
        )
    }

    fn sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), Self::Error> {
        let r = self.inner.sync_read(read, out);
        self.log(format!("sync read {} from {:?}", span(read), read.ids), r)
    }

    // The family's own instructions, where the inner bus has them: logged
    // by this bus's own implementations below.
    fn as_fast_sync_read(&mut self) -> Option<&mut dyn FastSyncRead> {
        self.inner.as_fast_sync_read()?;
        Some(self)
    }

    fn as_reboot(&mut self) -> Option<&mut dyn Reboot> {
        self.inner.as_reboot()?;
        Some(self)
    }

    fn baud(&self) -> u32 {
        self.inner.baud()
    }

    fn set_baud(&mut self, baud: u32) -> Result<(), B::Error> {
        let r = self.inner.set_baud(baud);
        self.log(format!("baud {baud}"), r)
    }

    fn settle(&mut self) -> Result<(), B::Error> {
        let r = self.inner.settle();
        self.log("settle".into(), r)
    }
}

impl<B: ServoBus> FastSyncRead for Logged<B> {
    fn fast_sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), BusFailure> {
        let r = match self.inner.as_fast_sync_read() {
            Some(fast) => fast.fast_sync_read(read, out),
            None => Err(capability::lacking("fast sync read")),
        };
        self.log(
            format!("fast sync read {} from {:?}", span(read), read.ids),
            r,
        )
    }
}

impl<B: ServoBus> Reboot for Logged<B> {
    fn reboot(&mut self, id: u8) -> Result<Status<()>, BusFailure> {
        let r = match self.inner.as_reboot() {
            Some(reboot) => reboot.reboot(id),
            None => Err(capability::lacking("reboot")),
        };
        self.log(format!("reboot {id}"), r)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = ArmConfig::load("config/arm.toml".as_ref())?;
    let connection = open(&config, &Where::Simulated, None)?;
    let bus = Logged {
        inner: connection.bus,
        began: Instant::now(),
    };
    // Connect, torque on where the arm stands, one goal: every transfer
    // they make, logged.
    let arm = Arm::connect(bus, config.arm_servos(), config.arm_options())?;
    let mut mover = Mover::new(&config, arm)?;
    let moved = mover.move_to(Goal::Reach(glam::DVec3::new(0.25, 0.1, 0.2)))?;
    println!("reached: {}", moved.solution.reached);
    Ok(())
}

/// A read's bytes and where, for the log.
fn span(read: SyncRead) -> String {
    format!("{} bytes at {}", read.length, read.address)
}
