//! Greyscale map images: PGM (P5 binary, P2 ASCII) and PNG, decoded to 8-bit grey.

use std::path::Path;

use super::limits::MAX_IMAGE_FILE_BYTES;
use super::{pgm, png_image};

/// 8-bit grey pixels as stored in the file: row 0 is the TOP row of the map.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GreyImage {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<u8>,
}

/// Reads a map image, choosing the decoder by its magic bytes. The error is the reason only.
pub(crate) fn read_grey_image(path: &Path) -> Result<GreyImage, String> {
    // Bounded and regular files only: `image: /dev/zero` read until memory ran out.
    let bytes = crate::input::read_bounded(path, MAX_IMAGE_FILE_BYTES)?;
    decode_grey_image(&bytes)
}

pub(crate) fn decode_grey_image(bytes: &[u8]) -> Result<GreyImage, String> {
    let image = if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        pgm::decode(bytes)?
    } else if bytes.starts_with(b"\x89PNG") {
        png_image::decode(bytes)?
    } else {
        return Err("not a PGM (P5/P2) or PNG image".to_owned());
    };
    if image.width == 0 || image.height == 0 {
        return Err(format!("is empty ({}x{} px)", image.width, image.height));
    }
    Ok(image)
}
