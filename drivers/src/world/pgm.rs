//! Netpbm greymaps: P5 (binary) and P2 (ASCII), 8-bit samples.

use super::image::GreyImage;
use super::limits::MAX_PIXELS;

/// Splits the header into tokens, skipping `#` comments; returns the tokens and the offset
/// just past the single whitespace byte that ends the last one.
fn header_tokens(bytes: &[u8], count: usize) -> Result<(Vec<&[u8]>, usize), String> {
    let mut tokens = Vec::with_capacity(count);
    let mut i = 0;
    while tokens.len() < count {
        match bytes.get(i) {
            None => return Err("truncated PGM header".to_owned()),
            Some(b'#') => {
                while bytes.get(i).is_some_and(|&b| b != b'\n') {
                    i += 1;
                }
            }
            Some(b) if b.is_ascii_whitespace() => i += 1,
            Some(_) => {
                let start = i;
                while bytes.get(i).is_some_and(|b| !b.is_ascii_whitespace()) {
                    i += 1;
                }
                tokens.push(&bytes[start..i]);
            }
        }
    }
    // Exactly one whitespace byte separates the header from binary data.
    Ok((tokens, (i + 1).min(bytes.len())))
}

fn number(token: &[u8], what: &str) -> Result<usize, String> {
    std::str::from_utf8(token)
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .ok_or_else(|| {
            format!(
                "bad PGM {what} {:?}",
                String::from_utf8_lossy(token)
                    .chars()
                    .take(20)
                    .collect::<String>()
            )
        })
}

fn scale(value: usize, maxval: usize) -> u8 {
    // maxval < 255 files are rescaled so thresholds keep their meaning.
    if maxval == 255 {
        value as u8
    } else {
        ((value * 255 + maxval / 2) / maxval) as u8
    }
}

pub(crate) fn decode(bytes: &[u8]) -> Result<GreyImage, String> {
    let (tokens, data_start) = header_tokens(bytes, 4)?;
    let width = number(tokens[1], "width")?;
    let height = number(tokens[2], "height")?;
    let maxval = number(tokens[3], "maxval")?;
    if maxval == 0 || maxval > 255 {
        return Err(format!(
            "PGM maxval {maxval} is not supported (only 8-bit images, maxval 1..=255)"
        ));
    }
    let count = width
        .checked_mul(height)
        .filter(|&n| n <= MAX_PIXELS)
        .ok_or_else(|| {
            format!("PGM header declares {width}x{height} px, more than the limit of {MAX_PIXELS} pixels")
        })?;
    let mut pixels = Vec::with_capacity(count);
    if tokens[0] == b"P5" {
        let data = &bytes[data_start..];
        if data.len() < count {
            return Err(format!(
                "truncated: header says {width}x{height} px ({count} bytes) but only {} bytes of pixel data follow",
                data.len()
            ));
        }
        if data.len() > count {
            return Err(format!(
                "size does not match header: {width}x{height} px is {count} bytes but {} bytes of pixel data follow",
                data.len()
            ));
        }
        for &v in data {
            if usize::from(v) > maxval {
                return Err(format!("pixel value {v} exceeds maxval {maxval}"));
            }
            pixels.push(scale(usize::from(v), maxval));
        }
    } else {
        let text = &bytes[data_start..];
        for token in text
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty())
        {
            if pixels.len() == count {
                return Err(format!(
                    "size does not match header: more than {width}x{height} = {count} samples"
                ));
            }
            let v = number(token, "sample")?;
            if v > maxval {
                return Err(format!("pixel value {v} exceeds maxval {maxval}"));
            }
            pixels.push(scale(v, maxval));
        }
        if pixels.len() < count {
            return Err(format!(
                "truncated: header says {width}x{height} px ({count} samples) but only {} follow",
                pixels.len()
            ));
        }
    }
    Ok(GreyImage {
        width,
        height,
        pixels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_and_ascii() {
        let img = decode(b"P5\n# c\n2 2\n255\n\x00\x10\x20\xff").unwrap();
        assert_eq!((img.width, img.height), (2, 2));
        assert_eq!(img.pixels, vec![0, 16, 32, 255]);
        let img = decode(b"P2 3 1 15\n0 15\n 5").unwrap();
        assert_eq!(img.pixels, vec![0, 255, 85]);
    }

    #[test]
    fn rejects_bad_files() {
        let e = decode(b"P5\n2 2\n255\n\x00\x10").unwrap_err();
        assert!(e.starts_with("truncated"), "{e}");
        let e = decode(b"P5\n2 2\n255\n\x00\x10\x00\x10\x00").unwrap_err();
        assert!(e.contains("does not match header"), "{e}");
        assert!(decode(b"P5\n2 2\n65535\n").unwrap_err().contains("maxval"));
        assert!(decode(b"P5\n2").unwrap_err().contains("truncated"));
        assert!(decode(b"P5\nx 2 255\n").unwrap_err().contains("width"));
        assert!(decode(b"P2 2 1 255\n1\n")
            .unwrap_err()
            .contains("truncated"));
        assert!(decode(b"P2 1 1 255\n300\n")
            .unwrap_err()
            .contains("exceeds"));
        assert!(decode(b"P5 99999999 99999999 255\n")
            .unwrap_err()
            .contains("more than the limit"));
    }
}

#[cfg(test)]
mod fuzz {
    use proptest::prelude::*;

    use super::decode;
    use crate::test_support::{fuzz, mutate};
    use crate::world::limits::MAX_PIXELS;

    const DOCS: &[&str] = &[
        "P5\n# c\n4 2\n255\n\x10\x20\x30\x40\x50\x60\x70\x7f",
        "P2\n3 2\n15\n0 15 5\n1 2 3\n",
        "P2 # comment\n2 2 255\n255 0\n0 255\n",
    ];

    /// Decodes on a guarded thread: an image is as big as its header says and within the
    /// limit; an error is one short line.
    fn check(bytes: Vec<u8>) -> Result<(), TestCaseError> {
        match fuzz::within("PGM", move || decode(&bytes)) {
            Ok(image) => {
                prop_assert_eq!(image.pixels.len(), image.width * image.height);
                prop_assert!(image.pixels.len() <= MAX_PIXELS);
            }
            Err(e) => {
                prop_assert!(!e.contains('\n') && e.len() < 300, "{e}");
            }
        }
        Ok(())
    }

    #[test]
    fn the_documents_mutated_here_decode() {
        for doc in DOCS {
            decode(doc.as_bytes()).unwrap();
        }
    }

    proptest! {
        #![proptest_config(fuzz::config())]

        #[test]
        fn fuzz_pgm_mutated(doc in mutate::mutated(DOCS)) {
            check(doc)?;
        }

        #[test]
        fn fuzz_pgm_raw_bytes(magic in prop::sample::select(vec!["P5", "P2"]), bytes in mutate::raw_bytes(1024)) {
            let mut doc = magic.as_bytes().to_vec();
            doc.extend(bytes);
            check(doc)?;
        }
    }
}
