//! The record directory of `serve --record DIR`: one file per mission, named by its start
//! (UTC) and the mission, and the listing `GET /api/recordings` serves. A name from a
//! client is only ever looked up among the directory's own files.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::Serialize;

/// Files listed at most (newest first).
pub const MAX_LISTED: usize = 1000;
/// Longest accepted name.
pub const MAX_NAME_BYTES: usize = 128;

/// `2026-12-25T02-40-00Z-mission-3-pacom.mcap`: sortable, no characters a shell or a URL
/// needs to quote.
pub fn file_name(started: SystemTime, mission_id: u64, world: &str) -> String {
    let secs = started
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let world: String = world
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(40)
        .collect();
    format!("{}-mission-{mission_id}-{world}.mcap", utc_stamp(secs))
}

/// `YYYY-MM-DDTHH-MM-SSZ` of a Unix time (the civil calendar from days, Howard Hinnant's
/// algorithm), with dashes for colons so that it is a portable file name.
pub fn utc_stamp(unix_s: u64) -> String {
    let days = (unix_s / 86_400) as i64;
    let rem = unix_s % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}-{:02}-{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// A name a client may ask for: a plain `.mcap` file name, no path, nothing hidden.
pub fn valid_name(name: &str) -> bool {
    name.len() <= MAX_NAME_BYTES
        && name.ends_with(".mcap")
        && !name.starts_with('.')
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.'))
}

/// One recorded mission in the listing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingEntry {
    pub name: String,
    pub size_bytes: u64,
    /// When the file was last written, Unix seconds.
    pub modified_unix_s: u64,
    /// Mission time the file spans, from its summary; `None` while it is being written or
    /// when it was cut off.
    pub duration_s: Option<f64>,
    pub complete: bool,
}

/// The directory's `.mcap` files, newest first.
pub fn list(dir: &Path) -> std::io::Result<Vec<RecordingEntry>> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if !valid_name(&name) {
            continue;
        }
        let Ok(meta) = entry.metadata() else { continue };
        if !meta.is_file() {
            continue;
        }
        let duration_s = summary_duration_s(&entry.path());
        out.push(RecordingEntry {
            name,
            size_bytes: meta.len(),
            modified_unix_s: meta
                .modified()
                .ok()
                .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
                .map_or(0, |d| d.as_secs()),
            duration_s,
            complete: duration_s.is_some(),
        });
        if out.len() >= MAX_LISTED * 4 {
            break;
        }
    }
    out.sort_by(|a, b| {
        b.modified_unix_s
            .cmp(&a.modified_unix_s)
            .then(b.name.cmp(&a.name))
    });
    out.truncate(MAX_LISTED);
    Ok(out)
}

/// The file for `name` in `dir`, if `name` is valid and names a regular file there (no
/// symbolic link out of the directory).
pub fn resolve(dir: &Path, name: &str) -> Option<PathBuf> {
    if !valid_name(name) {
        return None;
    }
    let path = dir.join(name);
    let meta = std::fs::symlink_metadata(&path).ok()?;
    meta.is_file().then_some(path)
}

/// Footer: opcode, length, summary start, summary offset start, CRC; then the magic.
const FOOTER_TAIL_BYTES: u64 = 1 + 8 + 8 + 8 + 4 + 8;
/// A summary section larger than this is not read for the listing.
const MAX_SUMMARY_BYTES: u64 = 1 << 20;

/// The span of a closed file's messages, from the Statistics record of its summary:
/// reads the footer and the summary only, not the data.
pub fn summary_duration_s(path: &Path) -> Option<f64> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = std::fs::File::open(path).ok()?;
    let len = f.metadata().ok()?.len();
    if len < FOOTER_TAIL_BYTES + 8 {
        return None;
    }
    f.seek(SeekFrom::Start(len - FOOTER_TAIL_BYTES)).ok()?;
    let mut tail = [0u8; FOOTER_TAIL_BYTES as usize];
    f.read_exact(&mut tail).ok()?;
    if tail[0] != mcap::records::op::FOOTER || tail[29..] != mcap::MAGIC[..] {
        return None;
    }
    let summary_start = u64::from_le_bytes(tail[9..17].try_into().ok()?);
    let summary_end = len - FOOTER_TAIL_BYTES;
    if summary_start == 0
        || summary_start >= summary_end
        || summary_end - summary_start > MAX_SUMMARY_BYTES
    {
        return None;
    }
    f.seek(SeekFrom::Start(summary_start)).ok()?;
    let mut summary = vec![0u8; (summary_end - summary_start) as usize];
    f.read_exact(&mut summary).ok()?;
    for record in mcap::read::LinearReader::sans_magic(&summary) {
        if let Ok(mcap::records::Record::Statistics(s)) = record {
            if s.message_count == 0 {
                return Some(0.0);
            }
            return Some(s.message_end_time.saturating_sub(s.message_start_time) as f64 * 1e-9);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_dated_and_checked() {
        assert_eq!(utc_stamp(0), "1970-01-01T00-00-00Z");
        assert_eq!(utc_stamp(1_798_156_800 + 3661), "2026-12-25T01-01-01Z");
        let t = UNIX_EPOCH + std::time::Duration::from_secs(951_782_400); // 2000-02-29
        let name = file_name(t, 7, "my world/../x");
        assert_eq!(name, "2000-02-29T00-00-00Z-mission-7-my_world____x.mcap");
        assert!(valid_name(&name));
        for bad in [
            "../a.mcap",
            "a/b.mcap",
            ".hidden.mcap",
            "a.mcap.txt",
            "a%2F.mcap",
            "",
            "a\0.mcap",
        ] {
            assert!(!valid_name(bad), "{bad:?}");
        }
        assert!(!valid_name(&format!("{}.mcap", "a".repeat(200))));
    }
}
