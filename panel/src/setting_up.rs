//! `armctl panel --setup`: factory-new servos given their ids, baud and
//! Return Delay Time from the page, one at a time, as `armctl setup` does
//! (the arm need not answer: only the bus is opened). Each step says which
//! servo to connect; Set up scans every baud, finds the one new servo and
//! writes it, verified; nothing moves.

use super::hub::{FromPage, Hub, PageId};
use super::protocol::{Order, Said};
use armctl::config::ArmConfig;
use armctl::servo::setup::factory_last;
use armctl::servo::setup::{setup_one, SetupTarget};
use armctl::servo::FamilyBus;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

/// How often the page hears where the set-up stands.
const STATE_PERIOD: Duration = Duration::from_millis(200);

/// One servo to set up, as the page lists it.
#[derive(serde::Serialize)]
struct Step {
    dof: String,
    model: &'static str,
    id: u8,
    baud: u32,
}

/// Where the set-up stands, every page shown it.
#[derive(serde::Serialize)]
struct State<'a> {
    #[serde(rename = "type")]
    kind: &'static str,
    setup: Progress<'a>,
    controlled: bool,
}

#[derive(serde::Serialize)]
struct Progress<'a> {
    steps: &'a [Step],
    /// The step to do next (`steps.len()` when all are done).
    next: usize,
    /// What each step done found and made of it.
    log: &'a [String],
}

/// The `hello` of a set-up panel.
pub(crate) fn hello(config: &ArmConfig) -> serde_json::Value {
    let steps: Vec<Step> = plan(config).iter().map(step).collect();
    serde_json::json!({
        "type": "hello",
        "mode": "setup",
        "arm": config.name,
        "family": config.bus.family.to_string(),
        "steps": steps,
        "control": false,
        "why": null,
    })
}

fn plan(config: &ArmConfig) -> Vec<SetupTarget> {
    factory_last(config.setup_targets())
}

fn step(t: &SetupTarget) -> Step {
    Step {
        dof: t.dof.clone(),
        model: t.model.name(),
        id: t.id,
        baud: t.baud,
    }
}

/// Serves the set-up until `stop`, looking for each new servo at `bauds`.
pub(crate) fn run(
    config: &ArmConfig,
    bus: &mut FamilyBus,
    bauds: &[u32],
    hub: &Hub,
    orders: &Receiver<FromPage>,
    stop: &AtomicBool,
) {
    let todo = plan(config);
    let steps: Vec<Step> = todo.iter().map(step).collect();
    let mut done: Vec<SetupTarget> = Vec::new();
    let mut log: Vec<String> = Vec::new();
    let mut published = Instant::now() - STATE_PERIOD;
    while !stop.load(Ordering::Relaxed) {
        while let Ok(from) = orders.try_recv() {
            let Some(order) = from.order else { continue };
            let said = carry_out(&order, bus, &todo, &mut done, &mut log, bauds);
            tell(hub, from.page, said);
            published = Instant::now() - STATE_PERIOD;
        }
        if published.elapsed() >= STATE_PERIOD {
            published = Instant::now();
            let state = State {
                kind: "state",
                setup: Progress {
                    steps: &steps,
                    next: done.len(),
                    log: &log,
                },
                controlled: hub.controlled(),
            };
            hub.publish(serde_json::to_string(&state).unwrap_or_default());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn tell(hub: &Hub, page: PageId, said: Said) {
    hub.tell(page, serde_json::to_string(&said).unwrap_or_default());
}

fn carry_out(
    order: &Order,
    bus: &mut FamilyBus,
    todo: &[SetupTarget],
    done: &mut Vec<SetupTarget>,
    log: &mut Vec<String>,
    bauds: &[u32],
) -> Said {
    match order {
        Order::Stop => Said::ok("stop: nothing moves while servos are set up"),
        Order::SetupNext => {
            let Some(t) = todo.get(done.len()) else {
                return Said::refused("every servo is set up: restart the panel without --setup to drive the arm");
            };
            match setup_one(bus, t, done, bauds) {
                Ok(r) => {
                    let line = format!(
                        "{}: found {} → now id {} at {} baud, Return Delay Time {} µs; verified",
                        t.dof, r.found, t.id, t.baud, t.return_delay_us
                    );
                    log.push(line.clone());
                    done.push(t.clone());
                    Said::ok(line)
                }
                Err(e) => Said::refused(format!("{e}; nothing was written to it")),
            }
        }
        _ => Said::refused(
            "this panel sets up servos (--setup): restart it without --setup to drive the arm; nothing was sent",
        ),
    }
}
