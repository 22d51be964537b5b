//! Reading input files with bounds: a size cap checked before and while reading, regular
//! files only, and a cheap nesting check before YAML text reaches the parser.
//!
//! Every file format has its own size limit (docs: the "Limits" section of each format);
//! what they share is here. Errors are reasons only; callers add the file name.

use std::io::Read;
use std::path::Path;

/// Deepest nesting of YAML flow collections (`[` and `{`) accepted. The YAML parser takes
/// time quadratic in the depth (100,000 nested `[` took 45 s to be refused); none of our
/// YAML formats nests more than 4 levels.
pub const MAX_YAML_FLOW_DEPTH: usize = 32;

/// Widest indentation of a YAML line accepted, in columns (leading spaces, and the `- `, `? `
/// indicators of compact nested blocks). Block nesting needs at least one column per level,
/// so this bounds the block depth as [`MAX_YAML_FLOW_DEPTH`] bounds the flow depth.
pub const MAX_YAML_INDENT_COLUMNS: usize = 128;

/// Reads a whole regular file of at most `max_bytes`. The size is checked from the metadata
/// first, and the read itself stops at `max_bytes + 1`, so a file that grows while it is read
/// cannot escape the limit. Devices, FIFOs and folders are refused (`/dev/zero` never ends).
pub fn read_bounded(path: &Path, max_bytes: u64) -> Result<Vec<u8>, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read: {e}"))?;
    let meta = file.metadata().map_err(|e| format!("cannot read: {e}"))?;
    if !meta.is_file() {
        return Err("is not a regular file".to_owned());
    }
    if meta.len() > max_bytes {
        return Err(too_large(meta.len(), max_bytes));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read: {e}"))?;
    if bytes.len() as u64 > max_bytes {
        return Err(format!(
            "is larger than the limit of {max_bytes} bytes (it grew while being read)"
        ));
    }
    Ok(bytes)
}

/// [`read_bounded`], as UTF-8 text.
pub fn read_text_bounded(path: &Path, max_bytes: u64) -> Result<String, String> {
    let bytes = read_bounded(path, max_bytes)?;
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// Longest quoted value an error message keeps, characters.
pub const MAX_QUOTED_CHARS: usize = 32;

/// Shortens every `"..."` and backquoted span in a parser's message to [`MAX_QUOTED_CHARS`] characters: parsers
/// quote the offending value, and when the whole document is one string (a text file given
/// where a map was expected) that value is the file's contents.
pub fn clip_quoted(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(512));
    // The quote that opened the current span: `"` for values, backquotes for field names.
    let mut inside: Option<char> = None;
    let mut kept = 0usize;
    let mut clipped = false;
    for c in message.chars() {
        if (c == '"' || c == '`') && inside.is_none_or(|q| q == c) {
            if inside.is_some() && clipped {
                out.push('…');
            }
            inside = if inside.is_some() { None } else { Some(c) };
            kept = 0;
            clipped = false;
            out.push(c);
        } else if inside.is_some() {
            kept += 1;
            if kept <= MAX_QUOTED_CHARS {
                out.push(c);
            } else {
                clipped = true;
            }
        } else {
            out.push(c);
        }
    }
    out
}

fn too_large(len: u64, max_bytes: u64) -> String {
    format!("is {len} bytes, larger than the limit of {max_bytes} bytes")
}

/// Refuses YAML nested deeper than [`MAX_YAML_FLOW_DEPTH`] or indented wider than
/// [`MAX_YAML_INDENT_COLUMNS`], in one pass over the text. Brackets inside quoted scalars
/// and comments do not count. The scan over-counts in rare cases (a bracket inside a plain
/// scalar), which only matters far beyond any real file's depth.
pub fn check_yaml_nesting(text: &str) -> Result<(), String> {
    let mut depth = 0usize;
    for (index, line) in text.lines().enumerate() {
        let number = index + 1;
        let indent = line
            .bytes()
            .take_while(|b| matches!(b, b' ' | b'\t' | b'-' | b'?'))
            .count();
        if indent > MAX_YAML_INDENT_COLUMNS {
            return Err(format!(
                "line {number}: indented {indent} columns, more than the limit of {MAX_YAML_INDENT_COLUMNS}"
            ));
        }
        // Quotes are tracked within a line only: a scalar quoted across lines counts its
        // brackets, which over-counts (safe) rather than hiding a deep document.
        let mut quote: Option<u8> = None;
        let mut previous = b' ';
        let mut bytes = line.bytes().peekable();
        while let Some(b) = bytes.next() {
            match quote {
                Some(b'"') if b == b'\\' => {
                    bytes.next();
                }
                Some(q) if b == q => {
                    // '' inside a single-quoted scalar is an escaped quote.
                    if q == b'\'' && bytes.peek() == Some(&b'\'') {
                        bytes.next();
                    } else {
                        quote = None;
                    }
                }
                Some(_) => {}
                None => match b {
                    b'#' if previous.is_ascii_whitespace() => break,
                    // A quote opens a scalar only where a scalar may start (`robot's` is plain).
                    b'"' | b'\''
                        if previous.is_ascii_whitespace()
                            || matches!(previous, b'[' | b'{' | b',' | b':' | b'-' | b'?') =>
                    {
                        quote = Some(b)
                    }
                    b'[' | b'{' => {
                        depth += 1;
                        if depth > MAX_YAML_FLOW_DEPTH {
                            return Err(format!(
                                "line {number}: nested deeper than the limit of {MAX_YAML_FLOW_DEPTH} levels"
                            ));
                        }
                    }
                    b']' | b'}' => depth = depth.saturating_sub(1),
                    _ => {}
                },
            }
            previous = b;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deep_yaml_is_refused_at_once() {
        // Regression: 100,000 nested `[` took the YAML parser 45 s to refuse.
        let text = "[".repeat(100_000);
        let t0 = std::time::Instant::now();
        let e = check_yaml_nesting(&text).unwrap_err();
        assert!(e.contains("nested deeper"), "{e}");
        assert!(t0.elapsed().as_millis() < 500);
        let wide = format!("{}x: 1", " ".repeat(500));
        assert!(check_yaml_nesting(&wide).unwrap_err().contains("indented"));
        let compact = format!("{}x", "- ".repeat(100));
        assert!(check_yaml_nesting(&compact)
            .unwrap_err()
            .contains("indented"));
    }

    #[test]
    fn long_quoted_values_are_clipped() {
        let long = "x".repeat(1000);
        let m = clip_quoted(&format!("invalid type: string \"{long}\", expected a map"));
        assert!(m.len() < 100, "{m}");
        assert!(m.ends_with("…\", expected a map"), "{m}");
        assert_eq!(clip_quoted("field \"a\" bad"), "field \"a\" bad");
    }

    #[test]
    fn ordinary_yaml_passes() {
        let text = "a: [1, {b: [2, 3]}]\n  # [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\nc: '[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[['\nd: \"{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{\"\n";
        check_yaml_nesting(text).unwrap();
        check_yaml_nesting(include_str!("../../docs/robots/pioneer-3dx.yaml")).unwrap();
    }

    #[test]
    fn devices_and_large_files_are_refused() {
        let e = read_bounded(Path::new("/dev/zero"), 1024).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        let dir = std::env::temp_dir().join(format!("drivers-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("big.json");
        std::fs::write(&path, vec![b' '; 2048]).unwrap();
        let e = read_bounded(&path, 1024).unwrap_err();
        assert!(e.contains("2048 bytes") && e.contains("1024"), "{e}");
        assert_eq!(read_bounded(&path, 4096).unwrap().len(), 2048);
        std::fs::write(&path, [b'a', 0xff, b'b']).unwrap();
        let e = read_text_bounded(&path, 4096).unwrap_err();
        assert!(e.contains("offset 1"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
