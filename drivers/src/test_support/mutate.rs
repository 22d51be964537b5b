//! Structure-aware inputs for the file parsers' fuzz targets (docs/fuzzing.md): a valid
//! document with one or a few mutations (a number made huge, NaN or negative; deep nesting;
//! a value of the wrong type; truncation; random bytes spliced in), and raw bytes.
//!
//! Mutations work on text, so one set serves JSON, YAML, PGM headers and CARMEN lines.

use proptest::prelude::*;

/// Replacements for a number: what the probe found breaking parsers and the code behind them.
pub const NASTY_NUMBERS: &[&str] = &[
    "1e18",
    "-1e18",
    "1e300",
    "-1e300",
    "1e999",
    "NaN",
    "nan",
    ".nan",
    "inf",
    "-inf",
    ".inf",
    "0",
    "-0",
    "-1",
    "1e6",
    "1e-300",
    "4294967296",
    "18446744073709551616",
    "99999999999",
    "-0.0000001",
    "\"1\"",
    "[]",
    "{}",
    "null",
    "true",
    "0x10",
    "1_000",
];

/// Replacements for any token: wrong types and structure.
pub const NASTY_TOKENS: &[&str] = &[
    "[", "]", "{", "}", ",", ":", "\"", "'", "-", "#", "&a", "*a", "!!binary", "\n", "\t", "- ",
    ": ", "~", "null", "[[[[[[[[", "{{{{{{{{", "\u{0}", "\u{feff}", "é",
];

/// One edit of a document.
#[derive(Debug, Clone)]
pub enum Edit {
    /// The `n`-th number (modulo their count) becomes a nasty number.
    Number(usize, &'static str),
    /// The byte at `at` (modulo the length) is replaced by a nasty token.
    Token(usize, &'static str),
    /// The document is cut at `at`.
    Truncate(usize),
    /// These bytes are spliced in at `at`.
    Splice(usize, Vec<u8>),
    /// The document is wrapped in `depth` brackets (or the text at `at` is).
    Nest(usize, usize),
    /// The byte range `[at, at + len)` is removed.
    Delete(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), prop::sample::select(NASTY_NUMBERS)).prop_map(|(n, v)| Edit::Number(n, v)),
        2 => (any::<usize>(), prop::sample::select(NASTY_TOKENS)).prop_map(|(n, v)| Edit::Token(n, v)),
        1 => any::<usize>().prop_map(Edit::Truncate),
        2 => (any::<usize>(), prop::collection::vec(any::<u8>(), 1..16)).prop_map(|(a, b)| Edit::Splice(a, b)),
        1 => (any::<usize>(), 1usize..200).prop_map(|(a, d)| Edit::Nest(a, d)),
        1 => (any::<usize>(), 1usize..32).prop_map(|(a, l)| Edit::Delete(a, l)),
    ]
}

/// Byte offsets of the numbers in `doc` (runs of digits, signs, dots and exponents).
fn number_spans(doc: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < doc.len() {
        let starts = doc[i].is_ascii_digit()
            || (matches!(doc[i], b'-' | b'.') && doc.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (doc[i - 1].is_ascii_alphanumeric() || doc[i - 1] == b'_');
        if starts && !after_word {
            let start = i;
            i += 1;
            while i < doc.len()
                && (doc[i].is_ascii_digit() || matches!(doc[i], b'.' | b'e' | b'E' | b'-' | b'+'))
            {
                i += 1;
            }
            spans.push((start, i));
        } else {
            i += 1;
        }
    }
    spans
}

/// Applies one edit.
pub fn apply(doc: &[u8], edit: &Edit) -> Vec<u8> {
    let len = doc.len().max(1);
    let mut out = doc.to_vec();
    match edit {
        Edit::Number(n, v) => {
            let spans = number_spans(doc);
            if let Some(&(a, b)) = spans.get(n % spans.len().max(1)) {
                out.splice(a..b, v.bytes());
            }
        }
        Edit::Token(at, t) => {
            let at = at % len;
            if at < out.len() {
                out.splice(at..at + 1, t.bytes());
            } else {
                out.extend_from_slice(t.as_bytes());
            }
        }
        Edit::Truncate(at) => out.truncate(at % len),
        Edit::Splice(at, bytes) => {
            let at = (at % len).min(out.len());
            out.splice(at..at, bytes.iter().copied());
        }
        Edit::Nest(at, depth) => {
            let at = (at % len).min(out.len());
            let open = "[".repeat(*depth);
            out.splice(at..at, open.bytes());
        }
        Edit::Delete(at, n) => {
            let at = (at % len).min(out.len());
            let end = (at + n).min(out.len());
            out.drain(at..end);
        }
    }
    out
}

/// A document from `docs`, with 1 to 3 edits.
pub fn mutated(docs: &'static [&'static str]) -> impl Strategy<Value = Vec<u8>> {
    (
        prop::sample::select(docs),
        prop::collection::vec(edit(), 1..4),
    )
        .prop_map(|(doc, edits)| {
            edits
                .iter()
                .fold(doc.as_bytes().to_vec(), |d, e| apply(&d, e))
        })
}

/// Raw bytes, up to `max_len`, biased toward the characters of text formats.
pub fn raw_bytes(max_len: usize) -> impl Strategy<Value = Vec<u8>> {
    let byte = prop_oneof![
        3 => prop::sample::select(b" \n\t[]{}:,-\"'#.0123456789eE+PFLASER".to_vec()),
        1 => any::<u8>(),
    ];
    prop::collection::vec(byte, 0..max_len)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edits_change_what_they_say() {
        let doc = b"{\"x\": 1.5, \"y\": -2}";
        assert_eq!(number_spans(doc), vec![(6, 9), (16, 18)]);
        assert_eq!(
            apply(doc, &Edit::Number(1, "NaN")),
            b"{\"x\": 1.5, \"y\": NaN}"
        );
        assert_eq!(apply(doc, &Edit::Truncate(3)), b"{\"x");
        assert_eq!(apply(b"ab", &Edit::Nest(1, 2)), b"a[[b");
    }
}
