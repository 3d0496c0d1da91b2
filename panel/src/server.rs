//! The page and its WebSocket: the files are in the binary (nothing to
//! install, no network needed); each page gets the arm's `hello`, then the
//! shared state as often as the loop publishes it, and its orders go to
//! the loop, a watching page's refused here.

use super::hub::Hub;
use super::protocol::{Order, Said};
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use std::collections::HashMap;
use std::sync::Arc;

const INDEX_HTML: &str = include_str!("page/index.html");
const PANEL_JS: &str = include_str!("page/panel.js");
const PANEL_CSS: &str = include_str!("page/panel.css");

/// Serves until `shutdown` fires.
pub(crate) async fn serve(
    listener: tokio::net::TcpListener,
    hub: Arc<Hub>,
    shutdown: tokio::sync::oneshot::Receiver<()>,
) -> std::io::Result<()> {
    let app = Router::new()
        .route(
            "/",
            get(|| async { page(INDEX_HTML, "text/html; charset=utf-8") }),
        )
        .route(
            "/panel.js",
            get(|| async { page(PANEL_JS, "text/javascript; charset=utf-8") }),
        )
        .route(
            "/panel.css",
            get(|| async { page(PANEL_CSS, "text/css; charset=utf-8") }),
        )
        .route("/ws", get(socket))
        .with_state(hub);
    axum::serve(listener, app)
        .with_graceful_shutdown(async {
            let _ = shutdown.await;
        })
        .await
}

fn page(body: &'static str, kind: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, kind),
            (header::CACHE_CONTROL, "no-store"),
        ],
        body,
    )
        .into_response()
}

async fn socket(
    ws: WebSocketUpgrade,
    Query(query): Query<HashMap<String, String>>,
    State(hub): State<Arc<Hub>>,
) -> Response {
    let token = query.get("token").filter(|t| !t.is_empty()).cloned();
    ws.on_upgrade(move |s| page_session(s, hub, token))
}

/// One page, until it goes (or the panel does).
async fn page_session(mut socket: WebSocket, hub: Arc<Hub>, token: Option<String>) {
    let (id, mut own, control) = hub.join(token.as_deref());
    let mut hello = hub.hello.clone();
    if let Some(h) = hello.as_object_mut() {
        h.insert("control".into(), control.control.into());
        h.insert("why".into(), control.why.clone().into());
    }
    let mut state = hub.watch_state();
    if socket
        .send(Message::Text(hello.to_string().into()))
        .await
        .is_ok()
    {
        loop {
            tokio::select! {
                changed = state.changed() => {
                    if changed.is_err() {
                        break;
                    }
                    let text = state.borrow_and_update().to_string();
                    if socket.send(Message::Text(text.into())).await.is_err() {
                        break;
                    }
                }
                Some(text) = own.recv() => {
                    if socket.send(Message::Text(text.into())).await.is_err() {
                        break;
                    }
                }
                incoming = socket.recv() => {
                    let text = match incoming {
                        Some(Ok(Message::Text(t))) => t.to_string(),
                        Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                        Some(Ok(_)) => continue,
                    };
                    match serde_json::from_str::<Order>(&text) {
                        Ok(order) if order.needs_control() && !hub.controls(id) => {
                            let why = control.why.clone().unwrap_or_default();
                            hub.tell(id, refused(&format!("this page watches ({why}); nothing was sent")));
                        }
                        Ok(order) => hub.order(id, Some(order)),
                        Err(e) => hub.tell(id, refused(&format!("not an order: {e}; nothing was sent"))),
                    }
                }
            }
        }
    }
    hub.leave(id);
}

fn refused(text: &str) -> String {
    serde_json::to_string(&Said::refused(text)).unwrap_or_default()
}
