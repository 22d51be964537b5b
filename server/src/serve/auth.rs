//! Who may command the robot: the Host a request names (so that a web page whose own name
//! resolves to this machine, DNS rebinding, is refused), the token (when the server has one)
//! on every request and WebSocket, and the Origin of browsers' requests, so that another
//! page open in the operator's browser cannot drive the robot (docs/security.md).

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;
use super::AppState;

/// Rejects requests for a Host this server does not serve (421), without the token (401),
/// and cross-origin commands and WebSockets (403).
pub async fn guard(State(state): State<Arc<AppState>>, request: Request, next: Next) -> Response {
    if let Err(host) = host_allowed(request.headers(), &state.config.allowed_hosts) {
        return ApiError {
            status: StatusCode::MISDIRECTED_REQUEST,
            message: format!(
                "Host {host:?} is not served here (a page whose name points at this machine \
                 may not drive the robot): use the address the server printed, or start it \
                 with --allow-host NAME"
            ),
        }
        .into_response();
    }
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

/// Whether the Host header names this server: an IP address (what a browser sends when the
/// page was opened by address; a rebinding page always has a name), `localhost` and names
/// under `.localhost` (which browsers resolve to loopback themselves), or a name given
/// with `--allow-host`. No Host (HTTP/1.0, a test's in-process request) is allowed: every
/// browser sends one. Errors with the host name refused.
pub fn host_allowed(headers: &HeaderMap, allowed: &[String]) -> Result<(), String> {
    let Some(value) = headers.get(header::HOST) else {
        return Ok(());
    };
    let Ok(host) = value.to_str() else {
        return Err(String::from_utf8_lossy(value.as_bytes()).into_owned());
    };
    let name = host_name(host);
    let lower = name.to_ascii_lowercase();
    let is_ip = name.parse::<std::net::Ipv4Addr>().is_ok()
        || name
            .strip_prefix('[')
            .and_then(|n| n.strip_suffix(']'))
            .is_some_and(|n| n.parse::<std::net::Ipv6Addr>().is_ok());
    let loopback_name = lower == "localhost" || lower.ends_with(".localhost");
    if is_ip || loopback_name || allowed.iter().any(|a| a.eq_ignore_ascii_case(name)) {
        Ok(())
    } else {
        Err(name.to_string())
    }
}

/// The name part of a Host header: `[::1]:8080` → `[::1]`, `robot.lab:80` → `robot.lab`.
fn host_name(host: &str) -> &str {
    if host.starts_with('[') {
        return host.find(']').map_or(host, |end| &host[..=end]);
    }
    host.rsplit_once(':').map_or(host, |(name, _port)| name)
}

fn has_token(headers: &HeaderMap, query: Option<&str>, token: &str) -> bool {
    let bearer = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    if bearer.is_some_and(|given| constant_time_eq(given.as_bytes(), token.as_bytes())) {
        return true;
    }
    // The page sends the token percent-encoded (`encodeURIComponent`): decode it as a form
    // value, so that tokens with `+ / =` work.
    query.is_some_and(|q| {
        form_urlencoded::parse(q.as_bytes())
            .filter(|(k, _)| k == "token")
            .any(|(_, given)| constant_time_eq(given.as_bytes(), token.as_bytes()))
    })
}

/// Compares in time that depends on the token's length only, never on the given value or
/// how much of it matched (no early exit, not even on a length mismatch).
fn constant_time_eq(given: &[u8], token: &[u8]) -> bool {
    let mut diff = u8::from(given.len() != token.len());
    for (i, t) in token.iter().enumerate() {
        diff |= t ^ given.get(i).copied().unwrap_or(!t);
    }
    diff == 0
}

/// Why a token is too weak to guard a robot, if it is: at least [`MIN_TOKEN_LEN`]
/// characters, no white space or control characters, and at least [`MIN_TOKEN_DISTINCT`]
/// different ones (so `aaaaaaaaaaaaaaaa` and `1234123412341234` are refused). A random
/// token (`openssl rand -hex 16`) passes.
pub fn token_weakness(token: &str) -> Option<String> {
    let len = token.chars().count();
    if len < MIN_TOKEN_LEN {
        return Some(format!(
            "it has {len} characters; use at least {MIN_TOKEN_LEN} (e.g. `openssl rand -hex 16`)"
        ));
    }
    if token.chars().any(|c| c.is_whitespace() || c.is_control()) {
        return Some("it contains white space or control characters".into());
    }
    let distinct = token
        .chars()
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    if distinct < MIN_TOKEN_DISTINCT {
        return Some(format!(
            "it has only {distinct} different characters; use a random one (e.g. `openssl rand -hex 16`)"
        ));
    }
    None
}

pub const MIN_TOKEN_LEN: usize = 16;
pub const MIN_TOKEN_DISTINCT: usize = 8;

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

    fn host(value: &'static str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::HOST, HeaderValue::from_static(value));
        h
    }

    /// DNS rebinding: a page at rebind.evil.example (resolving to 127.0.0.1) reaches the
    /// server with its own name in Host, and its Origin matches that Host.
    #[test]
    fn dns_rebinding_host_names_are_refused() {
        let none: &[String] = &[];
        assert_eq!(
            host_allowed(&host("rebind.evil.example:8080"), none),
            Err("rebind.evil.example".into())
        );
        for ok in [
            "127.0.0.1:8080",
            "127.0.0.1",
            "localhost:8080",
            "LOCALHOST",
            "app.localhost:1",
            "[::1]:8080",
            "10.1.2.3:80",
        ] {
            assert_eq!(host_allowed(&host(ok), none), Ok(()), "{ok}");
        }
        assert!(host_allowed(&host("[::1"), none).is_err());
        assert!(host_allowed(&host("localhost.evil.example"), none).is_err());
        let allowed = ["robot.lab".to_string()];
        assert_eq!(host_allowed(&host("Robot.Lab:8080"), &allowed), Ok(()));
        assert_eq!(host_allowed(&HeaderMap::new(), none), Ok(()));
    }

    #[test]
    fn query_tokens_are_percent_decoded() {
        let h = HeaderMap::new();
        let token = "a+b/c=d%e f";
        assert!(has_token(&h, Some("token=a%2Bb%2Fc%3Dd%25e%20f"), token));
        assert!(has_token(&h, Some("x=1&token=a%2Bb%2Fc%3Dd%25e+f"), token));
        assert!(!has_token(&h, Some("token=a+b/c=d%e f"), token));
    }

    #[test]
    fn token_comparison_has_no_length_shortcut() {
        assert!(constant_time_eq(b"s3cret", b"s3cret"));
        assert!(!constant_time_eq(b"s3cre", b"s3cret"));
        assert!(!constant_time_eq(b"s3cret!", b"s3cret"));
        assert!(!constant_time_eq(b"", b"s3cret"));
        assert!(!constant_time_eq(b"\0", b""));
        assert!(constant_time_eq(b"", b""));
    }

    #[test]
    fn weak_tokens_are_refused() {
        assert!(token_weakness(" ").is_some());
        assert!(token_weakness("short").is_some());
        assert!(token_weakness("aaaaaaaaaaaaaaaaaaaa").is_some());
        assert!(token_weakness("with a space in it ok").is_some());
        assert_eq!(token_weakness("3f9c2a7be14d08c6a5b2e9d1"), None);
    }
}
