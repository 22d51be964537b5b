//! Binary netpbm images, the saved state's layers (docs/saved-state.md): PGM (`P5`, one
//! channel) and PPM (`P6`, three), 8-bit (maxval ≤ 255) or 16-bit big-endian (maxval
//! 256..=65535), as `netpbm`, GIMP, ImageMagick, Python's imageio and ROS's map_server read
//! them. The reader takes a file already read into memory with a size cap, checks the header
//! before it allocates, and wants exactly the bytes the header announces.

/// A decoded image: `samples` row-major, `channels` per pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub maxval: u16,
    pub samples: Vec<u16>,
}

/// Encodes `samples` (row-major, `channels` 1 or 3 per pixel, each ≤ `maxval`) with a
/// comment line.
pub fn encode(
    width: usize,
    height: usize,
    channels: usize,
    maxval: u16,
    comment: &str,
    samples: &[u16],
) -> Vec<u8> {
    let magic = if channels == 3 { "P6" } else { "P5" };
    let comment: String = comment.chars().filter(|c| *c != '\n').collect();
    let mut out = format!("{magic}\n# {comment}\n{width} {height}\n{maxval}\n").into_bytes();
    let wide = maxval > 255;
    out.reserve(samples.len() * if wide { 2 } else { 1 });
    for &s in samples {
        if wide {
            out.extend_from_slice(&s.to_be_bytes());
        } else {
            // maxval ≤ 255 here and every sample is at most maxval.
            out.push(s.min(255) as u8);
        }
    }
    out
}

/// Decodes a `P5` or `P6` image of at most `max_pixels` pixels.
pub fn decode(bytes: &[u8], max_pixels: usize) -> Result<Image, String> {
    let mut at = 0;
    let magic = token(bytes, &mut at).ok_or("empty file: no netpbm magic number")?;
    let channels = match magic {
        b"P5" => 1,
        b"P6" => 3,
        _ => return Err("not a binary PGM or PPM (magic number P5 or P6)".into()),
    };
    let width = number(bytes, &mut at, "width")?;
    let height = number(bytes, &mut at, "height")?;
    let maxval = number(bytes, &mut at, "maxval")?;
    if maxval == 0 || maxval > 65_535 {
        return Err(format!("maxval {maxval}: not in 1..=65535"));
    }
    if width == 0 || height == 0 || width.saturating_mul(height) > max_pixels {
        return Err(format!(
            "{width} x {height} pixels: at least 1 x 1, at most {max_pixels} pixels"
        ));
    }
    // Exactly one whitespace byte ends the header.
    match bytes.get(at) {
        Some(b) if b.is_ascii_whitespace() => at += 1,
        _ => return Err("no whitespace after maxval".into()),
    }
    let sample_bytes = if maxval > 255 { 2 } else { 1 };
    let expected = width * height * channels * sample_bytes;
    let data = &bytes[at..];
    if data.len() != expected {
        return Err(format!(
            "{} bytes of pixels, the header announces {expected} ({width} x {height} x {channels} channels x {sample_bytes} bytes)",
            data.len()
        ));
    }
    let samples: Vec<u16> = if sample_bytes == 2 {
        data.chunks_exact(2)
            .map(|c| u16::from_be_bytes([c[0], c[1]]))
            .collect()
    } else {
        data.iter().map(|&b| u16::from(b)).collect()
    };
    if let Some(i) = samples.iter().position(|&s| usize::from(s) > maxval) {
        return Err(format!(
            "sample {i} is {}, above maxval {maxval}",
            samples[i]
        ));
    }
    Ok(Image {
        width,
        height,
        channels,
        // Checked to be at most 65535 above.
        maxval: maxval as u16,
        samples,
    })
}

/// The next header token, skipping whitespace and `#` comments.
fn token<'a>(bytes: &'a [u8], at: &mut usize) -> Option<&'a [u8]> {
    loop {
        while bytes.get(*at).is_some_and(u8::is_ascii_whitespace) {
            *at += 1;
        }
        if bytes.get(*at) == Some(&b'#') {
            while bytes.get(*at).is_some_and(|&b| b != b'\n') {
                *at += 1;
            }
            continue;
        }
        break;
    }
    let start = *at;
    while bytes
        .get(*at)
        .is_some_and(|b| !b.is_ascii_whitespace() && *b != b'#')
    {
        *at += 1;
    }
    (*at > start).then(|| &bytes[start..*at])
}

fn number(bytes: &[u8], at: &mut usize, name: &str) -> Result<usize, String> {
    let t = token(bytes, at).ok_or_else(|| format!("the header ends before {name}"))?;
    let ok = !t.is_empty() && t.len() <= 9 && t.iter().all(u8::is_ascii_digit);
    let text = String::from_utf8_lossy(&t[..t.len().min(12)]).into_owned();
    if !ok {
        return Err(format!(
            "{name} {text:?} is not a number of at most 9 digits"
        ));
    }
    text.parse()
        .map_err(|_| format!("{name} {text:?} is not a number"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eight_and_sixteen_bit_images_round_trip() {
        let gray = encode(3, 2, 1, 255, "a\nb", &[0, 1, 2, 253, 254, 255]);
        assert!(gray.starts_with(b"P5\n# ab\n3 2\n255\n"));
        let back = decode(&gray, 100).expect("gray");
        assert_eq!((back.width, back.height, back.channels), (3, 2, 1));
        assert_eq!(back.samples, vec![0, 1, 2, 253, 254, 255]);
        let rgb: Vec<u16> = (0..12).map(|i| i * 5000).collect();
        let back = decode(&encode(2, 2, 3, 65_535, "x", &rgb), 100).expect("rgb");
        assert_eq!((back.channels, back.maxval), (3, 65_535));
        assert_eq!(back.samples, rgb);
    }

    #[test]
    fn hostile_headers_and_cut_files_are_named_errors() {
        let cases: [(&[u8], &str); 8] = [
            (b"", "magic"),
            (b"P2\n1 1\n255\n0", "P5 or P6"),
            (b"P5\n1", "height"),
            (b"P5\n99999999999 1\n255\n", "9 digits"),
            (b"P5\n100000 100000\n255\n", "at most"),
            (b"P5\n2 2\n70000\n", "maxval"),
            (b"P5\n2 2\n255\n\x01\x02\x03", "announces 4"),
            (b"P5\n1 1\n3\n\x09", "above maxval"),
        ];
        for (bytes, needle) in cases {
            let e = decode(bytes, 1000).expect_err("refused");
            assert!(e.contains(needle), "{e:?} should mention {needle:?}");
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic() {
        // A cheap property test: every prefix and every single-byte change of a valid file
        // gives an image or an error, never a panic or a huge allocation.
        let good = encode(4, 3, 3, 65_535, "c", &[7; 36]);
        for cut in 0..good.len() {
            let _ = decode(&good[..cut], 64);
        }
        for i in 0..good.len() {
            for b in [0u8, b' ', b'#', b'9', 0xff] {
                let mut bad = good.clone();
                bad[i] = b;
                let _ = decode(&bad, 64);
            }
        }
    }
}
