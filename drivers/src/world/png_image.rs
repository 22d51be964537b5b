//! PNG map images via the `png` crate; colour is reduced to luminance (Rec. 601).

use std::io::Cursor;

use super::image::GreyImage;
use super::limits::MAX_PIXELS;

pub(crate) fn decode(bytes: &[u8]) -> Result<GreyImage, String> {
    // The decoder's own allocations (metadata chunks, buffers) are capped as well.
    let limits = png::Limits {
        bytes: MAX_PIXELS * 8,
    };
    let mut decoder = png::Decoder::new_with_limits(Cursor::new(bytes), limits);
    // Palette and sub-byte depths expand to 8 bits, 16-bit samples are reduced to 8.
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| format!("bad PNG: {e}"))?;
    // The header's size, before any pixel is decoded: a small file may declare a huge image
    // (157 KB declaring 11,584 px square reached 1.25 GB when this came after decoding).
    let (width, height) = (reader.info().width, reader.info().height);
    if u64::from(width) * u64::from(height) > MAX_PIXELS as u64 {
        return Err(format!(
            "PNG header declares {width}x{height} px, more than the limit of {MAX_PIXELS} pixels"
        ));
    }
    let size = reader
        .output_buffer_size()
        .filter(|&n| n <= MAX_PIXELS * 4)
        .ok_or_else(|| "PNG is too large".to_owned())?;
    let mut buf = vec![0u8; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| format!("bad PNG: {e}"))?;
    let channels = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err("PNG palette was not expanded".to_owned()),
    };
    let (width, height) = (info.width as usize, info.height as usize);
    let mut pixels = Vec::with_capacity(width * height);
    for row in buf.chunks(info.line_size).take(height) {
        for px in row.chunks(channels).take(width) {
            let grey = if channels >= 3 {
                let l = 299 * u32::from(px[0]) + 587 * u32::from(px[1]) + 114 * u32::from(px[2]);
                ((l + 500) / 1000) as u8
            } else {
                px[0]
            };
            pixels.push(grey);
        }
    }
    if pixels.len() != width * height {
        return Err(format!("truncated PNG: {width}x{height} px expected"));
    }
    Ok(GreyImage {
        width,
        height,
        pixels,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Encodes a small PNG for tests.
    pub(crate) fn encode(width: u32, height: u32, color: png::ColorType, data: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, width, height);
            enc.set_color(color);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().unwrap();
            w.write_image_data(data).unwrap();
        }
        out
    }

    #[test]
    fn grey_and_rgb() {
        let img = decode(&encode(2, 1, png::ColorType::Grayscale, &[0, 200])).unwrap();
        assert_eq!(img.pixels, vec![0, 200]);
        let rgb = encode(2, 1, png::ColorType::Rgb, &[255, 255, 255, 255, 0, 0]);
        assert_eq!(decode(&rgb).unwrap().pixels, vec![255, 76]);
    }

    #[test]
    fn truncated_png_is_an_error() {
        let bytes = encode(4, 4, png::ColorType::Grayscale, &[9; 16]);
        assert!(decode(&bytes[..bytes.len() - 20]).is_err());
    }

    /// The CRC of a PNG chunk (its type and data), for patching chunks in tests.
    pub(crate) fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in bytes {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 == 1 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }

    /// `png` with the header's width and height replaced (the CRC fixed, so the decoder
    /// believes them).
    pub(crate) fn with_declared_size(mut png: Vec<u8>, width: u32, height: u32) -> Vec<u8> {
        // Signature (8), length (4), "IHDR" at 12..16, width, height, 5 more bytes, the CRC.
        png[16..20].copy_from_slice(&width.to_be_bytes());
        png[20..24].copy_from_slice(&height.to_be_bytes());
        let crc = crc32(&png[12..29]);
        png[29..33].copy_from_slice(&crc.to_be_bytes());
        png
    }

    mod fuzz {
        use proptest::prelude::*;

        use super::super::decode;
        use super::{encode, with_declared_size};
        use crate::test_support::fuzz;
        use crate::world::limits::MAX_PIXELS;

        /// A small valid PNG of any colour type, then: its declared size replaced, bytes
        /// flipped, or a cut (each maybe).
        fn png_input() -> impl Strategy<Value = Vec<u8>> {
            let colour = prop::sample::select(vec![
                (png::ColorType::Grayscale, 1usize),
                (png::ColorType::GrayscaleAlpha, 2),
                (png::ColorType::Rgb, 3),
                (png::ColorType::Rgba, 4),
            ]);
            (
                1u32..24,
                1u32..24,
                colour,
                any::<u8>(),
                prop::option::of((any::<u32>(), any::<u32>())),
                prop::collection::vec((any::<usize>(), any::<u8>()), 0..3),
                prop::option::of(any::<usize>()),
            )
                .prop_map(|(w, h, (colour, channels), fill, size, flips, cut)| {
                    let data = vec![fill; w as usize * h as usize * channels];
                    let mut png = encode(w, h, colour, &data);
                    if let Some((dw, dh)) = size {
                        png = with_declared_size(png, dw % 100_000, dh % 100_000);
                    }
                    for (at, byte) in flips {
                        let i = 8 + at % (png.len() - 8);
                        png[i] ^= byte;
                    }
                    if let Some(at) = cut {
                        png.truncate(at % png.len());
                    }
                    png
                })
        }

        proptest! {
            #![proptest_config(fuzz::config())]

            #[test]
            fn fuzz_png_mutated(bytes in png_input()) {
                match fuzz::within("PNG", move || decode(&bytes)) {
                    Ok(image) => {
                        prop_assert_eq!(image.pixels.len(), image.width * image.height);
                        prop_assert!(image.pixels.len() <= MAX_PIXELS);
                    }
                    Err(e) => prop_assert!(!e.contains('\n') && e.len() < 300, "{e}"),
                }
            }

            #[test]
            fn fuzz_png_raw_bytes(bytes in crate::test_support::mutate::raw_bytes(1024)) {
                let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
                png.extend(bytes);
                if let Err(e) = fuzz::within("PNG", move || decode(&png)) {
                    prop_assert!(!e.contains('\n') && e.len() < 300, "{e}");
                }
            }
        }
    }
}
