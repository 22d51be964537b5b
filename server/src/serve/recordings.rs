//! `GET /api/recordings` (the record directory's mission logs) and
//! `GET /api/recordings/{name}` (one of them, for download). Behind the same guard as every
//! route; a name is only ever looked up among the directory's own regular files.

use std::sync::Arc;

use axum::body::Body;
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::json;

use super::error::ApiError;
use super::AppState;
use crate::recording::files;

/// Bytes per read of a download.
const READ_CHUNK_BYTES: usize = 64 * 1024;

fn not_found(message: &str) -> ApiError {
    ApiError {
        status: StatusCode::NOT_FOUND,
        message: message.into(),
    }
}

pub async fn list(State(state): State<Arc<AppState>>) -> Result<Json<serde_json::Value>, ApiError> {
    let Some(dir) = state.config.record_dir.clone() else {
        return Ok(Json(json!({ "recording": false, "recordings": [] })));
    };
    // Reading the directory and the files' footers is blocking I/O.
    let entries = tokio::task::spawn_blocking(move || files::list(&dir))
        .await
        .map_err(|_| ApiError::internal("listing the recordings failed"))?
        .map_err(|e| ApiError::internal(format!("listing the recordings: {e}")))?;
    Ok(Json(json!({ "recording": true, "recordings": entries })))
}

pub async fn download(
    State(state): State<Arc<AppState>>,
    Path(name): Path<String>,
) -> Result<Response, ApiError> {
    let dir = state
        .config
        .record_dir
        .clone()
        .ok_or_else(|| not_found("this server does not record missions"))?;
    if !files::valid_name(&name) {
        return Err(ApiError::bad_request(
            "a recording's name is a plain .mcap file name (letters, digits, - _ .)",
        ));
    }
    let path = files::resolve(&dir, &name).ok_or_else(|| not_found("no such recording"))?;
    let file = tokio::fs::File::open(&path)
        .await
        .map_err(|_| not_found("no such recording"))?;
    let stream = futures_util::stream::unfold(file, |mut file| async move {
        use tokio::io::AsyncReadExt;
        let mut buf = vec![0u8; READ_CHUNK_BYTES];
        match file.read(&mut buf).await {
            Ok(0) => None,
            Ok(n) => {
                buf.truncate(n);
                Some((Ok::<_, std::io::Error>(axum::body::Bytes::from(buf)), file))
            }
            Err(e) => Some((Err(e), file)),
        }
    });
    Ok((
        [
            (header::CONTENT_TYPE, "application/octet-stream".to_string()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{name}\""),
            ),
        ],
        Body::from_stream(stream),
    )
        .into_response())
}
