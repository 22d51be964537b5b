//! CARMEN laser logs: the `FLASER` lines (front laser scans with the robot's pose), plain or
//! gzipped (docs/carmen-log.md). Other lines are ignored. A bad `FLASER` line (malformed, not
//! UTF-8, too long, values out of range) is skipped and counted, its line number and reason
//! kept for the report: a real log with one corrupt line still replays. A log with no usable
//! `FLASER` line is an error naming the file and the first bad line.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use drivers::Pose2;

/// One `FLASER` line: `FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta timestamp ..`.
#[derive(Debug, Clone, PartialEq)]
pub struct LogScan {
    pub line: usize,
    pub stamp_s: f64,
    /// The laser pose of the line (in a corrected log: the ground truth).
    pub pose: Pose2,
    pub ranges_m: Vec<f32>,
}

#[derive(Debug, thiserror::Error)]
pub enum CarmenError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}:{line}: {what}")]
    Line {
        file: String,
        line: usize,
        what: String,
    },
    #[error("{file}: no FLASER lines")]
    Empty { file: String },
    #[error("{file}: no usable FLASER line ({skipped} skipped; the first, line {}: {})", first.line, first.reason)]
    NoneUsable {
        file: String,
        skipped: usize,
        first: SkippedLine,
    },
    #[error("{file}: {what}")]
    Refused { file: String, what: String },
}

// Limits of the format (docs/carmen-log.md, "Limits"), far beyond any real log.
/// Most beams a line may declare; far above any scanner.
pub const MAX_BEAMS: usize = 100_000;
/// Longest line, bytes (100,000 beams at 8 characters each, and the rest).
pub const MAX_LINE_BYTES: usize = 1 << 20;
/// Largest |x| or |y| of a pose, metres; the engine refuses frames beyond this too
/// (`engine::explorer::MAX_POSE_COORD_M`).
pub const MAX_COORD_M: f64 = 1e5;
/// Most `FLASER` scans kept (the Intel log has 910; 500,000 of 180 beams is 360 MB).
pub const MAX_SCANS: usize = 500_000;
/// Most bytes read from a log, after decompression: a gzip bomb ends here.
pub const MAX_LOG_BYTES: u64 = 1 << 30;
/// Most lines read from a log (a bomb of empty lines is cheap per byte, not per line).
pub const MAX_LINES: usize = 20_000_000;
/// Skipped lines whose number and reason the report keeps (all are counted).
pub const MAX_SKIPPED_KEPT: usize = 10;

/// A `FLASER` line left out, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SkippedLine {
    pub line: usize,
    pub reason: String,
}

/// The usable scans of a log, and what was skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct CarmenLog {
    pub scans: Vec<LogScan>,
    /// Bad `FLASER` lines (and non-UTF-8 lines), all counted.
    pub skipped_lines: usize,
    /// The first [`MAX_SKIPPED_KEPT`] of them.
    pub skipped: Vec<SkippedLine>,
}

/// Reads every `FLASER` line of `path` (gzipped if it ends in `.gz`), skipping bad ones.
pub fn read_log(path: &Path) -> Result<CarmenLog, CarmenError> {
    let file = path.display().to_string();
    let io = |source| CarmenError::Io {
        file: file.clone(),
        source,
    };
    let raw = std::fs::File::open(path).map_err(io)?;
    let meta = raw.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(CarmenError::Refused {
            file,
            what: "is not a regular file".into(),
        });
    }
    let reader: Box<dyn Read> = if path.extension().is_some_and(|e| e == "gz") {
        Box::new(flate2::read::GzDecoder::new(raw))
    } else {
        Box::new(raw)
    };
    let mut reader = BufReader::new(reader.take(MAX_LOG_BYTES + 1));
    let mut log = CarmenLog {
        scans: Vec::new(),
        skipped_lines: 0,
        skipped: Vec::new(),
    };
    let skip = |log: &mut CarmenLog, line: usize, reason: String| {
        log.skipped_lines += 1;
        if log.skipped.len() < MAX_SKIPPED_KEPT {
            log.skipped.push(SkippedLine { line, reason });
        }
    };
    let (mut bytes, mut total, mut number) = (Vec::new(), 0u64, 0usize);
    loop {
        bytes.clear();
        // One line, but never more than the limit in memory: the rest of a long line is
        // read and dropped.
        let n = (&mut reader)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut bytes)
            .map_err(io)?;
        if n == 0 {
            break;
        }
        total += n as u64;
        number += 1;
        if total > MAX_LOG_BYTES || number > MAX_LINES {
            return Err(too_long(file));
        }
        if bytes.len() > MAX_LINE_BYTES {
            let mut rest = 0u64;
            while !bytes.ends_with(b"\n") {
                bytes.clear();
                let n = (&mut reader)
                    .take(MAX_LINE_BYTES as u64)
                    .read_until(b'\n', &mut bytes)
                    .map_err(io)?;
                if n == 0 {
                    break;
                }
                rest += n as u64;
            }
            total += rest;
            if total > MAX_LOG_BYTES {
                return Err(too_long(file));
            }
            skip(
                &mut log,
                number,
                format!("longer than the limit of {MAX_LINE_BYTES} bytes"),
            );
            continue;
        }
        let Ok(line) = std::str::from_utf8(&bytes) else {
            // Only FLASER lines matter; a corrupt byte elsewhere is no loss.
            if bytes.starts_with(b"FLASER") {
                skip(&mut log, number, "not UTF-8 text".into());
            }
            continue;
        };
        match parse_line(line, number) {
            Ok(Some(scan)) => {
                if log.scans.len() == MAX_SCANS {
                    return Err(CarmenError::Refused {
                        file,
                        what: format!("more than the limit of {MAX_SCANS} FLASER scans"),
                    });
                }
                log.scans.push(scan);
            }
            Ok(None) => {}
            Err(reason) => skip(&mut log, number, reason),
        }
    }
    if log.scans.is_empty() {
        return Err(match log.skipped.first() {
            Some(first) => CarmenError::NoneUsable {
                file,
                skipped: log.skipped_lines,
                first: first.clone(),
            },
            None => CarmenError::Empty { file },
        });
    }
    Ok(log)
}

fn too_long(file: String) -> CarmenError {
    CarmenError::Refused {
        file,
        what: format!(
            "more than the limit of {MAX_LOG_BYTES} bytes (after decompression) or {MAX_LINES} lines"
        ),
    }
}

/// `Ok(None)` for lines other than `FLASER`.
pub fn parse_line(line: &str, number: usize) -> Result<Option<LogScan>, String> {
    let mut fields = line.split_whitespace();
    if fields.next() != Some("FLASER") {
        return Ok(None);
    }
    let fields: Vec<&str> = fields.collect();
    let n: usize = fields
        .first()
        .and_then(|f| f.parse().ok())
        .filter(|&n| n <= MAX_BEAMS)
        .ok_or_else(|| {
            let shown: Option<String> = fields.first().map(|f| f.chars().take(24).collect());
            format!("FLASER: beam count {shown:?} is not a number up to {MAX_BEAMS}")
        })?;
    if fields.len() < 1 + n + 7 {
        return Err(format!(
            "FLASER: {n} beams need {} fields after the count, got {}",
            n + 7,
            fields.len() - 1
        ));
    }
    let number_at = |i: usize, name: &str| -> Result<f64, String> {
        fields[i]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                // The field as written, clipped: a line may be a megabyte of one token.
                let shown: String = fields[i].chars().take(24).collect();
                format!("FLASER: {name} {shown:?} is not a finite number")
            })
    };
    let mut ranges_m = Vec::with_capacity(n);
    for k in 0..n {
        let r = number_at(1 + k, &format!("range {}", k + 1))?;
        ranges_m.push(r as f32);
    }
    let pose = Pose2::new(
        number_at(1 + n, "x")?,
        number_at(2 + n, "y")?,
        number_at(3 + n, "theta")?,
    );
    for (name, v) in [("x", pose.x), ("y", pose.y)] {
        if v.abs() > MAX_COORD_M {
            return Err(format!(
                "FLASER: {name} {v:e} is beyond the limit of {MAX_COORD_M} m"
            ));
        }
    }
    let stamp_s = number_at(7 + n, "timestamp")?;
    Ok(Some(LogScan {
        line: number,
        stamp_s,
        pose,
        ranges_m,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flaser_line_parses_and_others_are_skipped() {
        let s = parse_line(
            "FLASER 3 1.0 2.5 81.83 0.5 -0.25 1.5 0 0 0 12.5 host 12.6",
            7,
        )
        .unwrap()
        .unwrap();
        assert_eq!(s.ranges_m, vec![1.0, 2.5, 81.83]);
        assert_eq!(s.pose, Pose2::new(0.5, -0.25, 1.5));
        assert_eq!((s.stamp_s, s.line), (12.5, 7));
        assert_eq!(parse_line("ODOM 1 2 3", 1).unwrap(), None);
        assert_eq!(parse_line("# comment", 1).unwrap(), None);
    }

    #[test]
    fn malformed_lines_say_what_is_wrong() {
        assert!(parse_line("FLASER x", 1)
            .unwrap_err()
            .contains("beam count"));
        assert!(parse_line("FLASER 3 1 2", 1)
            .unwrap_err()
            .contains("3 beams need"));
        let e = parse_line("FLASER 2 1 NaN 0 0 0 0 0 0 1", 1).unwrap_err();
        assert!(e.contains("range 2"), "{e}");
        let e = parse_line("FLASER 1 1 0 zero 0 0 0 0 1", 1).unwrap_err();
        assert!(e.contains("y"), "{e}");
    }

    fn temp_log(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("carmen-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    }

    const GOOD: &str = "FLASER 3 1.0 2.5 81.83 0.5 -0.25 1.5 0 0 0 12.5 host 12.6\n";

    /// Regression (issue 16): x = 1e6 made the grid allocate 17 TB, x = 1e18 panicked.
    #[test]
    fn a_line_with_x_1e18_is_skipped_and_counted() {
        for x in ["1e6", "1e18", "-1e300"] {
            let line = format!("FLASER 1 1.0 {x} 0 0 0 0 0 1\n");
            let e = parse_line(&line, 3).unwrap_err();
            assert!(e.contains("x") && e.contains("limit of 100000 m"), "{e}");
        }
        let path = temp_log(
            "far.log",
            format!("{GOOD}FLASER 1 1.0 1e18 0 0 0 0 0 1\n{GOOD}").as_bytes(),
        );
        let log = read_log(&path).unwrap();
        assert_eq!((log.scans.len(), log.skipped_lines), (2, 1));
        assert_eq!(log.skipped[0].line, 2);
    }

    /// Regression (issue 16): one non-UTF-8 byte failed the whole log with no line number.
    #[test]
    fn a_non_utf8_line_is_skipped_with_its_number() {
        let mut bytes = format!("{GOOD}{GOOD}").into_bytes();
        bytes.extend_from_slice(b"FLASER 1 1.0 0 0 \xff 0 0 0 1\n");
        bytes.extend_from_slice(b"ODOM \xfe\n");
        bytes.extend_from_slice(GOOD.as_bytes());
        let log = read_log(&temp_log("bytes.log", &bytes)).unwrap();
        assert_eq!(log.scans.len(), 3);
        assert_eq!(log.skipped_lines, 1);
        assert_eq!(
            log.skipped[0],
            SkippedLine {
                line: 3,
                reason: "not UTF-8 text".into()
            }
        );
        assert_eq!(log.scans[2].line, 5);
        // Nothing usable: the error names the file and the first bad line.
        let path = temp_log("bad.log", b"FLASER 1 x\n\xff\nFLASER 2\n");
        let e = read_log(&path).unwrap_err().to_string();
        assert!(
            e.contains("bad.log") && e.contains("line 1") && e.contains("2 skipped"),
            "{e}"
        );
    }

    #[test]
    fn an_overlong_line_is_skipped_without_holding_it() {
        let mut bytes = GOOD.as_bytes().to_vec();
        bytes.extend(std::iter::repeat_n(b'7', MAX_LINE_BYTES * 3));
        bytes.push(b'\n');
        bytes.extend_from_slice(GOOD.as_bytes());
        let log = read_log(&temp_log("long.log", &bytes)).unwrap();
        assert_eq!((log.scans.len(), log.skipped_lines), (2, 1));
        assert!(
            log.skipped[0].reason.contains("longer than"),
            "{:?}",
            log.skipped
        );
        assert_eq!(log.scans[1].line, 3);
        let e = read_log(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("/dev/zero: is not a regular file"), "{e}");
    }

    #[test]
    fn a_missing_file_is_named() {
        let e = read_log(Path::new("/nonexistent/intel.log.gz")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/intel.log.gz"));
    }

    mod fuzz {
        use std::io::Write;
        use std::sync::atomic::{AtomicUsize, Ordering};

        use drivers::test_support::{fuzz, mutate};
        use proptest::prelude::*;

        use super::super::{parse_line, read_log, MAX_BEAMS, MAX_COORD_M, MAX_SKIPPED_KEPT};

        const LINES: &[&str] = &[
            "FLASER 3 1.0 2.5 81.83 0.5 -0.25 1.5 0 0 0 12.5 host 12.6",
            "FLASER 5 1.2 1.3 1.4 1.5 1.6 -10.25 3.5 -3.1 -10.2 3.4 -3.0 100.001 nohost 0.001",
            "ODOM 0.5 -0.25 1.5 0 0 0 12.5 host 12.6",
        ];

        /// A parsed line is within the limits; an error names the field, briefly.
        fn check_line(text: String) -> Result<(), TestCaseError> {
            match fuzz::within("CARMEN line", move || parse_line(&text, 1)) {
                Ok(Some(scan)) => {
                    prop_assert!(scan.ranges_m.len() <= MAX_BEAMS);
                    prop_assert!(scan.pose.is_finite() && scan.stamp_s.is_finite());
                    prop_assert!(
                        scan.pose.x.abs() <= MAX_COORD_M && scan.pose.y.abs() <= MAX_COORD_M
                    );
                }
                Ok(None) => {}
                Err(e) => prop_assert!(e.starts_with("FLASER: ") && e.len() < 200, "{e}"),
            }
            Ok(())
        }

        #[test]
        fn the_lines_mutated_here_parse() {
            for line in LINES {
                parse_line(line, 1).unwrap();
            }
        }

        fn write_log(lines: &[Vec<u8>], gz: bool) -> std::path::PathBuf {
            static CASE: AtomicUsize = AtomicUsize::new(0);
            let n = CASE.fetch_add(1, Ordering::Relaxed);
            let dir = std::env::temp_dir().join(format!("carmen-fuzz-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let path = dir.join(if gz {
                format!("{n}.log.gz")
            } else {
                format!("{n}.log")
            });
            let mut bytes = Vec::new();
            for line in lines {
                bytes.extend_from_slice(line);
                bytes.push(b'\n');
            }
            if gz {
                let mut enc =
                    flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
                enc.write_all(&bytes).unwrap();
                bytes = enc.finish().unwrap();
            }
            std::fs::write(&path, bytes).unwrap();
            path
        }

        fn line() -> impl Strategy<Value = Vec<u8>> {
            prop_oneof![
                2 => prop::sample::select(LINES).prop_map(|l| l.as_bytes().to_vec()),
                3 => mutate::mutated(LINES),
                1 => mutate::raw_bytes(256),
            ]
        }

        proptest! {
            #![proptest_config(drivers::test_support::fuzz::config())]

            #[test]
            fn fuzz_carmen_line_mutated(line in mutate::mutated(LINES)) {
                check_line(String::from_utf8_lossy(&line).into_owned())?;
            }

            #[test]
            fn fuzz_carmen_line_raw_bytes(bytes in mutate::raw_bytes(512)) {
                let mut line = b"FLASER ".to_vec();
                line.extend(bytes);
                check_line(String::from_utf8_lossy(&line).into_owned())?;
            }

            /// Whole logs, plain or gzipped (a gzip cut short too): good, mutated and raw
            /// lines. Bad lines are counted; an error names the file on one line.
            #[test]
            fn fuzz_carmen_log(lines in prop::collection::vec(line(), 0..12), gz in any::<bool>(), cut in prop::option::of(any::<usize>())) {
                let path = write_log(&lines, gz);
                if let Some(at) = cut {
                    let bytes = std::fs::read(&path).unwrap();
                    std::fs::write(&path, &bytes[..at % bytes.len().max(1)]).unwrap();
                }
                let p = path.clone();
                let result = fuzz::within("CARMEN log", move || read_log(&p).map_err(|e| e.to_string()));
                let _ = std::fs::remove_file(&path);
                match result {
                    Ok(log) => {
                        prop_assert!(!log.scans.is_empty());
                        prop_assert!(log.skipped.len() <= MAX_SKIPPED_KEPT);
                        prop_assert!(log.skipped.len() <= log.skipped_lines);
                        prop_assert!(log.scans.len() + log.skipped_lines <= lines.len());
                    }
                    Err(e) => {
                        prop_assert!(e.contains(&path.display().to_string()), "{e}");
                        prop_assert!(!e.contains('\n') && e.len() < 512, "{e}");
                    }
                }
            }
        }
    }
}
