//! Serving a [`Chain`] on a serial port: a pseudo-terminal pair for tests in
//! the same process, or a pty whose path another program opens like a real
//! port.

use crate::chain::Chain;
use serial2::SerialPort;
use std::io;
use std::os::unix::io::AsRawFd;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How chain time passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clock {
    /// Chain time follows the wall clock: servos move while you wait.
    RealTime,
    /// Chain time moves only when the test calls [`Server::advance`].
    Manual,
}

/// How long the line must be quiet before [`Server::finish`] stops, and the
/// most it waits for that.
const QUIET: Duration = Duration::from_millis(10);
const QUIET_AT_MOST: Duration = Duration::from_millis(200);

/// A chain being served on a port by a thread of its own.
#[derive(Debug)]
pub struct Server {
    chain: Arc<Mutex<Chain>>,
    stop: Arc<AtomicBool>,
    timing: Arc<Timing>,
    started: Instant,
    clock: Clock,
    thread: Option<JoinHandle<io::Result<()>>>,
    /// The pty's other end, kept open so the pty stays usable while no
    /// program has it open.
    _keep_open: Option<SerialPort>,
    device: Option<PathBuf>,
}

fn lock(chain: &Mutex<Chain>) -> MutexGuard<'_, Chain> {
    // A panic in another holder leaves the chain's data usable as it is.
    chain
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Waits until `deadline`: sleeps most of the way, then spins, so replies
/// leave within microseconds of their wire time.
fn wait_until(deadline: Instant) {
    loop {
        let now = Instant::now();
        let Some(left) = deadline.checked_duration_since(now) else {
            return;
        };
        if left > Duration::from_micros(300) {
            std::thread::sleep(left - Duration::from_micros(200));
        } else {
            // Yield rather than spin: the pty's tty work may need this core.
            std::thread::yield_now();
        }
    }
}

/// How punctually replies leave, kept by the serving thread.
#[derive(Debug, Default)]
struct Timing {
    replies: AtomicU64,
    late_ns: AtomicU64,
    /// When the writing of the last reply began, ns after the server
    /// started. Stored before the write, so a client woken by the reply
    /// never sees the one before.
    last_ns: AtomicU64,
    /// Reads that brought bytes.
    reads: AtomicU64,
    /// When the last of them returned, ns after the server started.
    last_read_ns: AtomicU64,
    /// Replies waiting for their time.
    pending: AtomicU64,
}

/// How punctually the served chain's replies left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingStats {
    /// Replies written.
    pub replies: u64,
    /// Lateness of all replies against their wire times, summed.
    pub total_late: Duration,
    /// When the writing of the last reply began.
    pub last_reply: Option<Instant>,
    /// Reads of the port that brought bytes from the host.
    pub reads: u64,
    /// When the last of them returned.
    pub last_read: Option<Instant>,
}

/// `at` in ns after `started`.
fn since(started: Instant, at: Instant) -> u64 {
    at.saturating_duration_since(started).as_nanos() as u64
}

/// How long after traffic reads poll without blocking: the host's next
/// packet is usually microseconds away, and the thread's wake-up latency
/// must not pass for time on the wire.
const BUSY_FOR: Duration = Duration::from_millis(5);
/// How long an idle read blocks.
const IDLE_WAIT: Duration = Duration::from_millis(20);
/// A reply due this soon is waited for here (sleep, then yield) rather
/// than after another read, so it leaves within microseconds of its time.
const WRITE_AHEAD: Duration = Duration::from_micros(300);

/// Writes the replies due within [`WRITE_AHEAD`], each at its time, and
/// counts how late each left.
fn write_due(
    port: &mut SerialPort,
    pending: &mut Vec<(Instant, Vec<u8>)>,
    timing: &Timing,
    started: Instant,
) -> io::Result<()> {
    while pending
        .first()
        .is_some_and(|(due, _)| *due <= Instant::now() + WRITE_AHEAD)
    {
        let (due, bytes) = pending.remove(0);
        wait_until(due);
        let writing = Instant::now();
        let late = writing.saturating_duration_since(due);
        timing
            .last_ns
            .store(since(started, writing), Ordering::Relaxed);
        timing.replies.fetch_add(1, Ordering::Relaxed);
        timing
            .late_ns
            .fetch_add(late.as_nanos() as u64, Ordering::Relaxed);
        port.write_all(&bytes)?;
        std::thread::yield_now();
    }
    Ok(())
}

/// How long the next read may block: not at all right after traffic,
/// else until the next reply is due (at most [`IDLE_WAIT`]).
fn read_wait(last_traffic: Option<Instant>, pending: &[(Instant, Vec<u8>)]) -> Duration {
    let busy = last_traffic.is_some_and(|t| t.elapsed() < BUSY_FOR);
    if busy {
        Duration::ZERO
    } else {
        // Idle, but wake in time for the next reply due.
        pending.first().map_or(IDLE_WAIT, |(due, _)| {
            due.saturating_duration_since(Instant::now() + WRITE_AHEAD)
                .min(IDLE_WAIT)
        })
    }
}

fn run(
    port: SerialPort,
    chain: Arc<Mutex<Chain>>,
    stop: Arc<AtomicBool>,
    timing: Arc<Timing>,
    started: Instant,
    clock: Clock,
) -> io::Result<()> {
    let mut port = port;
    let mut buf = vec![0u8; 4096];
    let mut last_traffic: Option<Instant> = None;
    let mut read_timeout = Duration::ZERO;
    port.set_read_timeout(read_timeout)?;
    // Replies not yet written, by when they are due: each servo's own delay
    // (a `delay` fault) holds back its reply only, as on a real bus, where
    // the other servos go on answering.
    let mut pending: Vec<(Instant, Vec<u8>)> = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        write_due(&mut port, &mut pending, &timing, started)?;
        timing
            .pending
            .store(pending.len() as u64, Ordering::Relaxed);
        let wanted = read_wait(last_traffic, &pending);
        if wanted != read_timeout {
            port.set_read_timeout(wanted)?;
            read_timeout = wanted;
        }
        let n = match port.read(&mut buf) {
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut
                        | io::ErrorKind::WouldBlock
                        | io::ErrorKind::Interrupted
                ) =>
            {
                // Let the kernel's tty work run on this core: a pty hands
                // bytes over through a work queue, which a spinning thread
                // would hold up.
                std::thread::yield_now();
                continue;
            }
            Err(e) => return Err(e),
        };
        if n == 0 {
            continue;
        }
        // Reply times count from when the bytes arrived, not from when they
        // were handled.
        let received_at = Instant::now();
        last_traffic = Some(received_at);
        timing
            .last_read_ns
            .store(since(started, received_at), Ordering::Relaxed);
        timing.reads.fetch_add(1, Ordering::Relaxed);
        let baud = port
            .get_configuration()
            .and_then(|c| c.get_baud_rate())
            .unwrap_or(57_600);
        let mut c = lock(&chain);
        if clock == Clock::RealTime {
            c.advance_to(received_at - started);
        }
        let now = c.now();
        for r in c.receive(&buf[..n], baud) {
            let due = received_at + r.at.saturating_sub(now);
            // Stable: replies due at the same time keep the chain's order.
            let at = pending.partition_point(|(d, _)| *d <= due);
            pending.insert(at, (due, r.bytes));
        }
    }
    Ok(())
}

/// The device path of an open port (`/dev/pts/N`).
fn device_path(port: &SerialPort) -> io::Result<PathBuf> {
    std::fs::read_link(format!("/proc/self/fd/{}", port.as_raw_fd()))
}

impl Server {
    fn start(
        port: SerialPort,
        chain: Chain,
        clock: Clock,
        keep_open: Option<SerialPort>,
    ) -> io::Result<Server> {
        let device = keep_open.as_ref().map(device_path).transpose()?;
        let chain = Arc::new(Mutex::new(chain));
        let stop = Arc::new(AtomicBool::new(false));
        let started = Instant::now();
        let timing = Arc::new(Timing::default());
        let thread = {
            let (chain, stop, timing) = (chain.clone(), stop.clone(), timing.clone());
            std::thread::Builder::new()
                .name("dxl-sim".into())
                .spawn(move || run(port, chain, stop, timing, started, clock))?
        };
        Ok(Server {
            chain,
            stop,
            timing,
            started,
            clock,
            thread: Some(thread),
            _keep_open: keep_open,
            device,
        })
    }

    /// Serves `chain` on a new pseudo-terminal pair and returns the other
    /// end, to be given to a client (e.g. `dynamixel2::Bus::new`).
    pub fn pair(chain: Chain, clock: Clock) -> io::Result<(SerialPort, Server)> {
        let (ours, theirs) = SerialPort::pair()?;
        Ok((theirs, Server::start(ours, chain, clock, None)?))
    }

    /// Serves `chain` on a new pseudo-terminal that other programs open by
    /// [`Server::device`] path.
    pub fn pty(chain: Chain, clock: Clock) -> io::Result<Server> {
        let (ours, theirs) = SerialPort::pair()?;
        Server::start(ours, chain, clock, Some(theirs))
    }

    /// The pty's device path (for [`Server::pty`]).
    pub fn device(&self) -> Option<&PathBuf> {
        self.device.as_ref()
    }

    /// The chain, brought up to the present time first.
    pub fn chain(&self) -> MutexGuard<'_, Chain> {
        let mut c = lock(&self.chain);
        if self.clock == Clock::RealTime {
            c.advance_to(self.started.elapsed());
        }
        c
    }

    /// With a manual clock: lets `dt` of chain time pass.
    pub fn advance(&self, dt: Duration) {
        lock(&self.chain).advance(dt);
    }

    /// Stops serving and returns the chain.
    pub fn stop(mut self) -> io::Result<Chain> {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            match t.join() {
                Ok(r) => r?,
                Err(_) => return Err(io::Error::other("the simulator thread panicked")),
            }
        }
        let chain = lock(&self.chain).clone();
        Ok(chain)
    }

    /// Stops serving and returns the chain, brought up to the present time,
    /// whatever ended the serving, with how the serving ended (an error
    /// such as the client closing its end is no reason to lose the chain).
    pub fn finish(mut self) -> (Chain, io::Result<()>) {
        // A packet the client wrote just before (a Sync Write, which has no
        // reply to wait for) may still be on its way through the pty: wait
        // for the line to go quiet, every reply sent, before stopping.
        let quiet_ns = QUIET.as_nanos() as u64;
        let deadline = Instant::now() + QUIET_AT_MOST;
        while self.is_running() && Instant::now() < deadline {
            let now_ns = since(self.started, Instant::now());
            let last = self.timing.last_read_ns.load(Ordering::Relaxed);
            let idle = now_ns.saturating_sub(last) >= quiet_ns;
            if idle && self.timing.pending.load(Ordering::Relaxed) == 0 {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        self.stop.store(true, Ordering::Relaxed);
        let served = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(io::Error::other("the simulator thread panicked")),
            None => Ok(()),
        };
        let chain = self.chain().clone();
        (chain, served)
    }

    /// How punctually replies have left so far (wire timing makes each due
    /// at a computed time; this measures how late the writes were).
    pub fn timing(&self) -> TimingStats {
        let replies = self.timing.replies.load(Ordering::Relaxed);
        let late = self.timing.late_ns.load(Ordering::Relaxed);
        let last = self.timing.last_ns.load(Ordering::Relaxed);
        let reads = self.timing.reads.load(Ordering::Relaxed);
        let last_read = self.timing.last_read_ns.load(Ordering::Relaxed);
        TimingStats {
            replies,
            total_late: Duration::from_nanos(late),
            last_reply: (replies > 0).then(|| self.started + Duration::from_nanos(last)),
            reads,
            last_read: (reads > 0).then(|| self.started + Duration::from_nanos(last_read)),
        }
    }

    /// Whether the serving thread is still running (it stops on an I/O
    /// error, such as the port going away).
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
