//! Who may command the robot: the token (when the server has one) on every request and
//! WebSocket, and the Origin of browsers' requests, so that another page open in the
//! operator's browser cannot drive the robot.

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;
use super::AppState;

/// Rejects requests without the token (401) and cross-origin commands and WebSockets (403).
pub async fn guard(State(state): State<Arc<AppState>>, request: Request, next: Next) -> Response {
    // The page's own files hold no data, and a browser cannot add the token to a stylesheet
    // or a module import: they are served to anyone who can reach the server.
    let path = request.uri().path();
    let page_file = !(path.starts_with("/api") || path.starts_with("/ws"));
    if let Some(token) = state.config.token.as_ref().filter(|_| !page_file) {
        if !has_token(request.headers(), request.uri().query(), token) {
            return ApiError {
                status: StatusCode::UNAUTHORIZED,
                message:
                    "missing or wrong token: send `Authorization: Bearer TOKEN` or `?token=TOKEN`"
                        .into(),
            }
            .into_response();
        }
    }
    let is_ws = request
        .headers()
        .get(header::UPGRADE)
        .is_some_and(|v| v.as_bytes().eq_ignore_ascii_case(b"websocket"));
    let changes = !matches!(
        *request.method(),
        Method::GET | Method::HEAD | Method::OPTIONS
    );
    if (is_ws || changes) && !origin_allowed(request.headers(), &state.config.allowed_origins) {
        return ApiError {
            status: StatusCode::FORBIDDEN,
            message: "cross-origin request refused: the Origin header names another site".into(),
        }
        .into_response();
    }
    next.run(request).await
}

fn has_token(headers: &HeaderMap, query: Option<&str>, token: &str) -> bool {
    let bearer = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    let in_query = query.and_then(|q| q.split('&').find_map(|kv| kv.strip_prefix("token=")));
    [bearer, in_query]
        .into_iter()
        .flatten()
        .any(|given| constant_time_eq(given.as_bytes(), token.as_bytes()))
}

/// Compares without an early exit, so response time says nothing about how much matched.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// No Origin (not a browser, e.g. curl): allowed, the token is the guard then. A browser's
/// Origin must be this server itself (scheme and the Host it was reached at) or listed.
fn origin_allowed(headers: &HeaderMap, allowed: &[String]) -> bool {
    let Some(origin) = headers.get(header::ORIGIN).and_then(|v| v.to_str().ok()) else {
        return true;
    };
    if allowed.iter().any(|a| a == origin) {
        return true;
    }
    let host = headers.get(header::HOST).and_then(|v| v.to_str().ok());
    let origin_host = origin
        .strip_prefix("http://")
        .or_else(|| origin.strip_prefix("https://"));
    matches!((host, origin_host), (Some(h), Some(o)) if h.eq_ignore_ascii_case(o))
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    #[test]
    fn tokens_and_origins() {
        let mut h = HeaderMap::new();
        assert!(!has_token(&h, None, "s3cret"));
        assert!(has_token(&h, Some("a=1&token=s3cret"), "s3cret"));
        assert!(!has_token(&h, Some("token=s3cre"), "s3cret"));
        h.insert(
            header::AUTHORIZATION,
            HeaderValue::from_static("Bearer s3cret"),
        );
        assert!(has_token(&h, None, "s3cret"));
        let mut h = HeaderMap::new();
        assert!(origin_allowed(&h, &[]));
        h.insert(header::HOST, HeaderValue::from_static("127.0.0.1:8080"));
        h.insert(
            header::ORIGIN,
            HeaderValue::from_static("http://127.0.0.1:8080"),
        );
        assert!(origin_allowed(&h, &[]));
        h.insert(
            header::ORIGIN,
            HeaderValue::from_static("http://evil.example"),
        );
        assert!(!origin_allowed(&h, &[]));
        assert!(origin_allowed(&h, &["http://evil.example".to_string()]));
    }
}
