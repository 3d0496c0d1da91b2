//! `armctl panel --setup`: factory-new servos given their ids, baud and
//! Return Delay Time from the page, one at a time, as `armctl setup` does
//! (the arm need not answer: only the bus is opened). Each step says which
//! servo to connect; Set up scans every baud, finds the one new servo and
//! writes it, verified; nothing moves.

use super::hub::{FromPage, Hub, PageId};
use super::protocol::{Order, Said};
use armctl::config::ArmConfig;
use armctl::servo::setup::factory_last;
use armctl::servo::setup::{setup_one_watched, SetupTarget};
use armctl::servo::FamilyBus;
use std::ops::ControlFlow;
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
    /// The baud a step under way is scanning, if one is.
    scanning: Option<u32>,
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
    let mut setting = Setting {
        steps: todo.iter().map(step).collect(),
        done: Vec::new(),
        log: Vec::new(),
    };
    let mut published = Instant::now() - STATE_PERIOD;
    while !stop.load(Ordering::Relaxed) {
        while let Ok(from) = orders.try_recv() {
            let Some(order) = from.order else { continue };
            let said = setting.carry_out(&order, bus, &todo, bauds, hub, orders, stop);
            tell(hub, from.page, said);
            published = Instant::now() - STATE_PERIOD;
        }
        if published.elapsed() >= STATE_PERIOD {
            published = Instant::now();
            setting.publish(hub, None);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The set-up so far.
struct Setting {
    steps: Vec<Step>,
    done: Vec<SetupTarget>,
    /// What each step done found and made of it.
    log: Vec<String>,
}

impl Setting {
    /// Tells every page where the set-up stands (`scanning`: the baud a
    /// step under way looks at).
    fn publish(&self, hub: &Hub, scanning: Option<u32>) {
        let state = State {
            kind: "state",
            setup: Progress {
                steps: &self.steps,
                next: self.done.len(),
                log: &self.log,
                scanning,
            },
            controlled: hub.controlled(),
        };
        hub.publish(serde_json::to_string(&state).unwrap_or_default());
    }

    #[allow(clippy::too_many_arguments)]
    fn carry_out(
        &mut self,
        order: &Order,
        bus: &mut FamilyBus,
        todo: &[SetupTarget],
        bauds: &[u32],
        hub: &Hub,
        orders: &Receiver<FromPage>,
        stop: &AtomicBool,
    ) -> Said {
        match order {
            Order::Stop => Said::ok("stop: nothing moves while servos are set up"),
            Order::SetupNext => {
                let Some(t) = todo.get(self.done.len()) else {
                    return Said::refused("every servo is set up: restart the panel without --setup to drive the arm");
                };
                // A scan of every baud takes seconds: the pages see which baud
                // is looked at, orders meanwhile are answered, and a stop
                // (Ctrl-C) ends the step before the next baud.
                let mut watch = |baud: u32| {
                    self.publish(hub, Some(baud));
                    while let Ok(from) = orders.try_recv() {
                        if from.order.is_some() {
                            let busy = format!("a step is under way (setting up {}): wait for its answer", t.dof);
                            tell(hub, from.page, Said::refused(busy));
                        }
                    }
                    if stop.load(Ordering::Relaxed) {
                        ControlFlow::Break(())
                    } else {
                        ControlFlow::Continue(())
                    }
                };
                match setup_one_watched(bus, t, &self.done, bauds, &mut watch) {
                    Ok(r) => {
                        let line = format!(
                            "{}: found {} → now id {} at {} baud, Return Delay Time {} µs; verified",
                            t.dof, r.found, t.id, t.baud, t.return_delay_us
                        );
                        self.log.push(line.clone());
                        self.done.push(t.clone());
                        Said::ok(line)
                    }
                    Err(e) if e.wrote_nothing() => {
                        Said::refused(format!("{e}; nothing was written to it"))
                    }
                    Err(e) => Said::refused(e.to_string()),
                }
            }
            _ => Said::refused(
                "this panel sets up servos (--setup): restart it without --setup to drive the arm; nothing was sent",
            ),
        }
    }
}

fn tell(hub: &Hub, page: PageId, said: Said) {
    hub.tell(page, serde_json::to_string(&said).unwrap_or_default());
}
