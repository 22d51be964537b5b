//! A minimal Chrome DevTools Protocol client for the browser test: send `{id, method,
//! params, sessionId}`, wait for the response with that id, skip every event. Enough to
//! drive one page; not a general CDP library.

use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

/// How long one command may take: navigation and screenshots are the slow ones.
const CALL_TIMEOUT: Duration = crate::support::PATIENCE;

#[derive(Debug)]
pub struct Cdp {
    ws: WebSocketStream<MaybeTlsStream<TcpStream>>,
    next_id: u64,
}

impl Cdp {
    /// Connects to the browser's DevTools WebSocket (`ws://127.0.0.1:PORT/devtools/browser/..`).
    pub async fn connect(url: &str) -> Result<Cdp, String> {
        let (ws, _) = tokio_tungstenite::connect_async(url)
            .await
            .map_err(|e| format!("connecting to DevTools at {url}: {e}"))?;
        Ok(Cdp { ws, next_id: 1 })
    }

    /// Sends one command (to the browser, or to a page with `session`) and returns its
    /// `result`, or the protocol's error as text.
    pub async fn call(
        &mut self,
        session: Option<&str>,
        method: &str,
        params: Value,
    ) -> Result<Value, String> {
        let id = self.next_id;
        self.next_id += 1;
        let mut msg = json!({ "id": id, "method": method, "params": params });
        if let Some(s) = session {
            msg["sessionId"] = json!(s);
        }
        self.ws
            .send(Message::Text(msg.to_string().into()))
            .await
            .map_err(|e| format!("{method}: sending: {e}"))?;
        let wait = async {
            loop {
                let frame = match self.ws.next().await {
                    Some(Ok(frame)) => frame,
                    Some(Err(e)) => return Err(format!("{method}: reading: {e}")),
                    None => return Err(format!("{method}: DevTools closed the connection")),
                };
                let text = match frame {
                    Message::Text(t) => t,
                    Message::Close(_) => {
                        return Err(format!("{method}: DevTools closed the connection"))
                    }
                    _ => continue,
                };
                let Ok(v) = serde_json::from_str::<Value>(text.as_str()) else {
                    continue;
                };
                // Events have no id; responses to other (earlier, timed-out) calls are stale.
                if v.get("id").and_then(Value::as_u64) != Some(id) {
                    continue;
                }
                if let Some(err) = v.get("error") {
                    return Err(format!("{method}: {err}"));
                }
                return Ok(v.get("result").cloned().unwrap_or(Value::Null));
            }
        };
        tokio::time::timeout(CALL_TIMEOUT, wait)
            .await
            .map_err(|_| format!("{method}: no answer within {CALL_TIMEOUT:?}"))?
    }

    /// Evaluates a JavaScript expression in the page and returns its value (JSON-able
    /// values only); a thrown exception is an error.
    pub async fn evaluate(&mut self, session: &str, expression: &str) -> Result<Value, String> {
        let r = self
            .call(
                Some(session),
                "Runtime.evaluate",
                json!({ "expression": expression, "returnByValue": true, "awaitPromise": true }),
            )
            .await?;
        if let Some(ex) = r.get("exceptionDetails") {
            return Err(format!("evaluating {expression:?} threw: {ex}"));
        }
        Ok(r.pointer("/result/value").cloned().unwrap_or(Value::Null))
    }
}
