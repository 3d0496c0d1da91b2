//! What the control loop and the pages share: the latest state (one read
//! a cycle, however many pages watch), the orders on their way to the
//! loop, each page's own line back, and which page controls.

use super::protocol::{Control, Order};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{mpsc, Mutex};
use tokio::sync::{mpsc as page_mpsc, watch};

/// A page's number, from 1.
pub(crate) type PageId = u64;

/// An order and the page that gave it; `None` for a page that left while
/// it controlled the arm (the loop stops a move under way).
pub(crate) struct FromPage {
    pub page: PageId,
    pub order: Option<Order>,
}

pub(crate) struct Hub {
    token: String,
    /// The arm's `hello`, without the page's control (JSON object).
    pub hello: serde_json::Value,
    state: watch::Sender<std::sync::Arc<str>>,
    orders: Mutex<mpsc::Sender<FromPage>>,
    pages: Mutex<HashMap<PageId, page_mpsc::UnboundedSender<String>>>,
    controller: Mutex<Option<PageId>>,
    next: AtomicU64,
}

impl Hub {
    /// A hub for the arm of `hello`, control for `token`; the loop's end
    /// of the orders.
    pub(crate) fn new(hello: serde_json::Value, token: String) -> (Hub, mpsc::Receiver<FromPage>) {
        let (orders, inbox) = mpsc::channel();
        let (state, _) = watch::channel(std::sync::Arc::from("{}"));
        let hub = Hub {
            token,
            hello,
            state,
            orders: Mutex::new(orders),
            pages: Mutex::new(HashMap::new()),
            controller: Mutex::new(None),
            next: AtomicU64::new(1),
        };
        (hub, inbox)
    }

    /// The latest state, for a page to watch.
    pub(crate) fn watch_state(&self) -> watch::Receiver<std::sync::Arc<str>> {
        self.state.subscribe()
    }

    /// Publishes the cycle's state to every page (they all share it).
    pub(crate) fn publish(&self, json: String) {
        self.state.send_replace(std::sync::Arc::from(json));
    }

    /// Whether a page controls the arm.
    pub(crate) fn controlled(&self) -> bool {
        self.controller.lock().map(|c| c.is_some()).unwrap_or(false)
    }

    /// A new page: its number, its line for messages of its own, and
    /// whether it controls the arm (with the token, when no other page
    /// does) or, if not, why.
    pub(crate) fn join(
        &self,
        token: Option<&str>,
    ) -> (PageId, page_mpsc::UnboundedReceiver<String>, Control) {
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        let (tx, rx) = page_mpsc::unbounded_channel();
        if let Ok(mut pages) = self.pages.lock() {
            pages.insert(id, tx);
        }
        let why = match token {
            Some(t) if same(t, &self.token) => match self.controller.lock() {
                Ok(mut c) if c.is_none() => {
                    *c = Some(id);
                    None
                }
                _ => Some("another page controls the arm".to_string()),
            },
            Some(_) => Some("the token is not this panel's".to_string()),
            None => Some("control needs the token the panel printed".to_string()),
        };
        let control = Control {
            kind: "control",
            control: why.is_none(),
            why,
        };
        (id, rx, control)
    }

    /// Whether `page` controls the arm.
    pub(crate) fn controls(&self, page: PageId) -> bool {
        self.controller
            .lock()
            .map(|c| *c == Some(page))
            .unwrap_or(false)
    }

    /// A page has gone: if it controlled the arm, control is free and the
    /// loop is told (it stops a move under way).
    pub(crate) fn leave(&self, page: PageId) {
        if let Ok(mut pages) = self.pages.lock() {
            pages.remove(&page);
        }
        let controlled = match self.controller.lock() {
            Ok(mut c) if *c == Some(page) => {
                *c = None;
                true
            }
            _ => false,
        };
        if controlled {
            self.order(page, None);
        }
    }

    /// Passes an order to the loop.
    pub(crate) fn order(&self, page: PageId, order: Option<Order>) {
        if let Ok(orders) = self.orders.lock() {
            let _ = orders.send(FromPage { page, order });
        }
    }

    /// Says `message` (JSON) to one page.
    pub(crate) fn tell(&self, page: PageId, message: String) {
        if let Some(tx) = self.pages.lock().ok().and_then(|p| p.get(&page).cloned()) {
            let _ = tx.send(message);
        }
    }
}

/// Whether two tokens are the same, taking as long whatever differs.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

/// A fresh token: 128 random bits from the kernel, as hex.
pub(crate) fn token() -> std::io::Result<String> {
    use std::io::Read;
    let mut bytes = [0u8; 16];
    std::fs::File::open("/dev/urandom")?.read_exact(&mut bytes)?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_page_controls_and_only_with_the_token() {
        let (hub, inbox) = Hub::new(serde_json::json!({}), "abc".to_string());
        let (a, _ra, ca) = hub.join(Some("abc"));
        assert!(ca.control);
        let (b, _rb, cb) = hub.join(Some("abc"));
        assert!(!cb.control && cb.why.as_deref() == Some("another page controls the arm"));
        let (_, _, cc) = hub.join(Some("abd"));
        assert!(!cc.control);
        let (_, _, cd) = hub.join(None);
        assert!(!cd.control);
        assert!(hub.controls(a) && !hub.controls(b));
        // A watching page leaving tells the loop nothing; the controller
        // leaving frees control and tells it.
        hub.leave(b);
        assert!(inbox.try_recv().is_err());
        hub.leave(a);
        assert!(matches!(inbox.try_recv(), Ok(FromPage { order: None, .. })));
        assert!(!hub.controlled());
        let (_, _, again) = hub.join(Some("abc"));
        assert!(again.control);
        assert_eq!(token().map(|t| t.len()).ok(), Some(32));
    }
}
