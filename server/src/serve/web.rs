//! The operator's page, embedded in the binary so that it runs from anywhere, offline.

use axum::extract::Path;
use axum::http::header;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;

/// (path, content type, content) of every file under `web/`.
const FILES: &[(&str, &str, &str)] = &[
    (
        "index.html",
        "text/html; charset=utf-8",
        include_str!("../../../web/index.html"),
    ),
    (
        "style.css",
        "text/css; charset=utf-8",
        include_str!("../../../web/style.css"),
    ),
    (
        "app.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/app.js"),
    ),
    (
        "chart.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/chart.js"),
    ),
    (
        "map.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/map.js"),
    ),
    (
        "stream.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/stream.js"),
    ),
    (
        "recordings.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/recordings.js"),
    ),
    (
        "saved.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/saved.js"),
    ),
    (
        "corrections.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/corrections.js"),
    ),
    (
        "zones.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/zones.js"),
    ),
    (
        "util.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/util.js"),
    ),
    (
        "labels.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/labels.js"),
    ),
    (
        "icons.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/icons.js"),
    ),
    (
        "goto.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/goto.js"),
    ),
    (
        "parameters.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../web/parameters.js"),
    ),
];

fn file(name: &str) -> Response {
    match FILES.iter().find(|(path, _, _)| *path == name) {
        Some((_, content_type, body)) => (
            [
                (header::CONTENT_TYPE, *content_type),
                (header::CACHE_CONTROL, "no-cache"),
            ],
            *body,
        )
            .into_response(),
        None => ApiError {
            status: axum::http::StatusCode::NOT_FOUND,
            message: format!("no such file: /{name}"),
        }
        .into_response(),
    }
}

pub async fn index() -> Response {
    file("index.html")
}

pub async fn asset(Path(name): Path<String>) -> Response {
    file(&name)
}
