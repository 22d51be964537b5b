//! The object library: known objects with a label, a physical width and reference pictures.
//!
//! Folder format (`docs/object-library.md`): one sub-folder per object holding an
//! `object.json` (`{"label": "chair", "width_m": 0.45, "images": ["front.png"]}`) and the
//! images it names, relative to that sub-folder. Other files at the top level are ignored.

use std::path::{Path, PathBuf};

use opencv::core::{Mat, Vector};
use opencv::imgcodecs;
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use super::error::VisionError;
use super::features::{Features, SiftExtractor};
use super::texture;

/// A reference picture with fewer SIFT features cannot be told apart reliably (geometric
/// verification needs a dozen inliers out of ratio-tested matches).
pub const MIN_REFERENCE_FEATURES: usize = 40;
/// Strongest features kept per reference picture: bounds the matching time.
pub const MAX_REFERENCE_FEATURES: usize = 500;
/// Widest object the library accepts, metres: far beyond indoor objects, catches unit slips.
const MAX_WIDTH_M: f64 = 20.0;

// Limits of the folder format (docs/object-library.md, "Limits"): far beyond a real library,
// small enough that loading one at the limit takes seconds, not memory.
/// Most object folders in a library.
pub const MAX_LIBRARY_OBJECTS: usize = 256;
/// Most pictures one object.json may name.
pub const MAX_PICTURES_PER_OBJECT: usize = 16;
/// Largest object.json, bytes.
pub const MAX_OBJECT_FILE_BYTES: u64 = 64 << 10;
/// Largest picture file, bytes.
pub const MAX_PICTURE_FILE_BYTES: u64 = 32 << 20;
/// Most pixels in a picture (4096 px square), read from a PNG's or JPEG's header before
/// decoding; other formats are bounded by their file size and OpenCV's own limit.
pub const MAX_PICTURE_PIXELS: u64 = 1 << 24;
/// Longest label, characters.
pub const MAX_LABEL_CHARS: usize = 64;

/// The labels of the built-in worlds (drivers/worlds/*.json) and the width of their pictures.
/// A picture stands for the object seen from the side; the world's disc is its footprint.
pub const BUILTIN_OBJECTS: &[(&str, f64)] = &[
    ("backpack", 0.4),
    ("bin", 0.4),
    ("bottle", 0.4),
    ("box", 0.4),
    ("chair", 0.45),
    ("extinguisher", 0.4),
    ("lamp", 0.4),
    ("laptop", 0.4),
    ("plant", 0.45),
    ("robot", 0.5),
    ("sofa", 0.6),
    ("table", 0.6),
];

/// An object's reference pictures (BGR) with where each came from.
pub type Pictures = Vec<(PathBuf, Mat)>;

/// Contents of `object.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectFile {
    pub label: String,
    /// Physical width of what the reference pictures show, metres.
    pub width_m: f64,
    /// Picture files, relative to the object's folder.
    pub images: Vec<String>,
}

/// One reference picture and its features.
#[derive(Debug, Clone)]
pub struct Reference {
    /// Where it came from (a file, or `builtin:<label>`), for messages.
    pub source: PathBuf,
    /// BGR picture.
    pub image: Mat,
    pub features: Features,
}

#[derive(Debug, Clone)]
pub struct LibraryObject {
    pub label: String,
    pub width_m: f64,
    pub references: Vec<Reference>,
}

impl LibraryObject {
    /// Metres per pixel of reference picture `k`'s width.
    pub fn metres_per_px(&self, reference: &Reference) -> f64 {
        self.width_m / f64::from(reference.image.cols().max(1))
    }
}

/// All known objects, sorted by label.
#[derive(Debug, Clone)]
pub struct ObjectLibrary {
    objects: Vec<LibraryObject>,
}

fn library_error(path: &Path, reason: impl Into<String>) -> VisionError {
    VisionError::Library {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn grey(image: &Mat) -> Result<Mat, VisionError> {
    let mut out = Mat::default();
    imgproc::cvt_color_def(image, &mut out, imgproc::COLOR_BGR2GRAY)?;
    Ok(out)
}

/// Width and height from a PNG's IHDR or a JPEG's start-of-frame, without decoding; `None`
/// for other formats (and for headers too short to say).
fn declared_size(bytes: &[u8]) -> Option<(u32, u32)> {
    let be16 = |i: usize| -> Option<u32> {
        Some(u32::from(u16::from_be_bytes([
            *bytes.get(i)?,
            *bytes.get(i + 1)?,
        ])))
    };
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        let be32 = |i: usize| Some(u32::from_be_bytes(bytes.get(i..i + 4)?.try_into().ok()?));
        return Some((be32(16)?, be32(20)?));
    }
    if !bytes.starts_with(&[0xFF, 0xD8]) {
        return None;
    }
    // JPEG: walk the marker segments to the first start-of-frame (C0..CF except the
    // DHT, JPG and DAC markers C4, C8, CC).
    let mut i = 2;
    while i + 4 <= bytes.len() {
        if bytes[i] != 0xFF {
            return None;
        }
        let marker = bytes[i + 1];
        if marker == 0xFF {
            i += 1;
            continue;
        }
        let len = be16(i + 2)? as usize;
        if (0xC0..=0xCF).contains(&marker) && !matches!(marker, 0xC4 | 0xC8 | 0xCC) {
            return Some((be16(i + 7)?, be16(i + 5)?));
        }
        i += 2 + len;
    }
    None
}

impl ObjectLibrary {
    /// The library of the built-in worlds, generated in memory (the same pictures as the
    /// shipped folder `assets/objects`).
    pub fn builtin() -> Result<Self, VisionError> {
        let mut entries = Vec::new();
        for &(label, width_m) in BUILTIN_OBJECTS {
            let source = PathBuf::from(format!("builtin:{label}"));
            entries.push((
                label.to_owned(),
                width_m,
                vec![(source, texture::generate(label)?)],
            ));
        }
        Self::from_images(entries)
    }

    /// Loads a library folder; errors name the file and what is wrong with it.
    pub fn load(dir: &Path) -> Result<Self, VisionError> {
        let listing = std::fs::read_dir(dir).map_err(|e| library_error(dir, e.to_string()))?;
        let mut folders: Vec<PathBuf> = Vec::new();
        for path in listing.filter_map(Result::ok).map(|e| e.path()) {
            if path.is_dir() {
                folders.push(path);
                if folders.len() > MAX_LIBRARY_OBJECTS {
                    return Err(library_error(
                        dir,
                        format!("more than the limit of {MAX_LIBRARY_OBJECTS} object folders"),
                    ));
                }
            }
        }
        folders.sort();
        let mut entries = Vec::new();
        for folder in folders {
            let json_path = folder.join("object.json");
            let text = crate::input::read_text_bounded(&json_path, MAX_OBJECT_FILE_BYTES)
                .map_err(|e| library_error(&json_path, e))?;
            let mut de = serde_json::Deserializer::from_str(&text);
            let file: ObjectFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
                library_error(&json_path, crate::input::clip_quoted(&e.to_string()))
            })?;
            if file.images.is_empty() {
                return Err(library_error(&json_path, "images: lists no picture"));
            }
            if file.images.len() > MAX_PICTURES_PER_OBJECT {
                return Err(library_error(
                    &json_path,
                    format!(
                        "images: {} pictures, more than the limit of {MAX_PICTURES_PER_OBJECT}",
                        file.images.len()
                    ),
                ));
            }
            let mut images = Vec::new();
            for name in &file.images {
                let path = folder.join(name);
                if !path.is_file() {
                    return Err(library_error(&path, "image missing (named in object.json)"));
                }
                let bytes = crate::input::read_bounded(&path, MAX_PICTURE_FILE_BYTES)
                    .map_err(|e| library_error(&path, e))?;
                if let Some((w, h)) = declared_size(&bytes) {
                    if u64::from(w) * u64::from(h) > MAX_PICTURE_PIXELS {
                        return Err(library_error(
                            &path,
                            format!("header declares {w}x{h} px, more than the limit of {MAX_PICTURE_PIXELS} pixels"),
                        ));
                    }
                }
                let image =
                    imgcodecs::imdecode(&Vector::<u8>::from_slice(&bytes), imgcodecs::IMREAD_COLOR)
                        .unwrap_or_default();
                if image.empty() {
                    return Err(library_error(
                        &path,
                        "image unreadable (not a PNG, JPEG or other format OpenCV decodes)",
                    ));
                }
                images.push((path, image));
            }
            entries.push((file.label, file.width_m, images));
        }
        if entries.is_empty() {
            return Err(library_error(
                dir,
                "no object folder (each needs an object.json)",
            ));
        }
        Self::from_images(entries)
    }

    /// A library from `(label, width_m, [(source, BGR picture)])`: checks the values and
    /// extracts each picture's features once.
    pub fn from_images(entries: Vec<(String, f64, Pictures)>) -> Result<Self, VisionError> {
        let mut sift = SiftExtractor::new()?;
        let mut objects: Vec<LibraryObject> = Vec::new();
        for (label, width_m, images) in entries {
            let first = images.first().map(|(p, _)| p.clone()).unwrap_or_default();
            if label.trim().is_empty() {
                return Err(library_error(&first, "label: is empty"));
            }
            if label.chars().count() > MAX_LABEL_CHARS {
                return Err(library_error(
                    &first,
                    format!("label: longer than the limit of {MAX_LABEL_CHARS} characters"),
                ));
            }
            if !(width_m.is_finite() && width_m > 0.0 && width_m <= MAX_WIDTH_M) {
                return Err(library_error(
                    &first,
                    format!("width_m: must be in (0, {MAX_WIDTH_M}] metres, got {width_m}"),
                ));
            }
            if objects.iter().any(|o| o.label == label) {
                return Err(library_error(
                    &first,
                    format!("label: {label} appears twice"),
                ));
            }
            let mut references = Vec::new();
            for (source, image) in images {
                if image.empty() || image.typ() != opencv::core::CV_8UC3 {
                    return Err(library_error(
                        &source,
                        "image must be a non-empty 8-bit colour picture",
                    ));
                }
                let features = sift.extract(&grey(&image)?, MAX_REFERENCE_FEATURES)?;
                if features.len() < MIN_REFERENCE_FEATURES {
                    return Err(VisionError::TooFewFeatures {
                        path: source,
                        found: features.len(),
                        needed: MIN_REFERENCE_FEATURES,
                    });
                }
                references.push(Reference {
                    source,
                    image,
                    features,
                });
            }
            objects.push(LibraryObject {
                label,
                width_m,
                references,
            });
        }
        objects.sort_by(|a, b| a.label.cmp(&b.label));
        Ok(Self { objects })
    }

    /// Writes the library in the folder format (one sub-folder per label, PNG pictures).
    pub fn write(&self, dir: &Path) -> Result<(), VisionError> {
        for object in &self.objects {
            let folder = dir.join(&object.label);
            std::fs::create_dir_all(&folder).map_err(|e| library_error(&folder, e.to_string()))?;
            let mut images = Vec::new();
            for (k, reference) in object.references.iter().enumerate() {
                let name = format!("reference_{k}.png");
                let path = folder.join(&name);
                let text_path = path
                    .to_str()
                    .ok_or_else(|| library_error(&path, "path is not UTF-8"))?;
                if !imgcodecs::imwrite(text_path, &reference.image, &Vector::new())? {
                    return Err(library_error(&path, "OpenCV could not write the picture"));
                }
                images.push(name);
            }
            let file = ObjectFile {
                label: object.label.clone(),
                width_m: object.width_m,
                images,
            };
            let json_path = folder.join("object.json");
            let text = serde_json::to_string_pretty(&file)
                .map_err(|e| library_error(&json_path, e.to_string()))?;
            std::fs::write(&json_path, text + "\n")
                .map_err(|e| library_error(&json_path, e.to_string()))?;
        }
        Ok(())
    }

    pub fn objects(&self) -> &[LibraryObject] {
        &self.objects
    }

    pub fn get(&self, label: &str) -> Option<&LibraryObject> {
        self.objects.iter().find(|o| o.label == label)
    }
}

#[cfg(test)]
mod fuzz {
    use std::path::{Path, PathBuf};
    use std::sync::atomic::{AtomicUsize, Ordering};

    use proptest::prelude::*;

    use super::ObjectLibrary;
    use crate::test_support::{fuzz, mutate};

    /// A real reference picture (enough SIFT features to load).
    const CHAIR_PNG: &[u8] = include_bytes!("../../../assets/objects/chair/reference_0.png");

    const DOCS: &[&str] = &[
        r#"{"label": "chair", "width_m": 0.45, "images": ["reference_0.png"]}"#,
        r#"{"label": "lamp", "width_m": 0.4, "images": ["reference_0.png", "b.png"]}"#,
    ];

    #[derive(Debug, Clone)]
    enum Picture {
        Chair,
        /// The chair with its header declaring this size (CRC fixed).
        Declared(u32, u32),
        /// The chair cut short.
        Cut(usize),
        Bytes(Vec<u8>),
    }

    impl Picture {
        fn bytes(&self) -> Vec<u8> {
            match self {
                Self::Chair => CHAIR_PNG.to_vec(),
                Self::Declared(w, h) => {
                    crate::world::png_image::tests::with_declared_size(CHAIR_PNG.to_vec(), *w, *h)
                }
                Self::Cut(at) => CHAIR_PNG[..at % CHAIR_PNG.len()].to_vec(),
                Self::Bytes(b) => b.clone(),
            }
        }
    }

    fn picture() -> impl Strategy<Value = Picture> {
        prop_oneof![
            1 => Just(Picture::Chair),
            2 => (any::<u32>(), any::<u32>()).prop_map(|(w, h)| Picture::Declared(w, h)),
            1 => any::<usize>().prop_map(Picture::Cut),
            2 => mutate::raw_bytes(256).prop_map(Picture::Bytes),
        ]
    }

    /// One object folder: its object.json and pictures named `reference_0.png`, `b.png`.
    fn folder() -> impl Strategy<Value = (Vec<u8>, Vec<Picture>)> {
        let json = prop_oneof![
            1 => prop::sample::select(DOCS).prop_map(|d| d.as_bytes().to_vec()),
            3 => mutate::mutated(DOCS),
            1 => mutate::raw_bytes(512),
        ];
        (json, prop::collection::vec(picture(), 0..3))
    }

    fn write(dir: &Path, folders: &[(Vec<u8>, Vec<Picture>)]) {
        for (k, (json, pictures)) in folders.iter().enumerate() {
            let folder = dir.join(format!("object{k}"));
            std::fs::create_dir_all(&folder).unwrap();
            std::fs::write(folder.join("object.json"), json).unwrap();
            for (name, p) in ["reference_0.png", "b.png"].iter().zip(pictures) {
                std::fs::write(folder.join(name), p.bytes()).unwrap();
            }
        }
    }

    fn case_dir() -> PathBuf {
        static CASE: AtomicUsize = AtomicUsize::new(0);
        let n = CASE.fetch_add(1, Ordering::Relaxed);
        std::env::temp_dir().join(format!("drivers-fuzz-library-{}-{n}", std::process::id()))
    }

    #[test]
    fn the_documents_mutated_here_load() {
        let dir = case_dir();
        write(&dir, &[(DOCS[0].as_bytes().to_vec(), vec![Picture::Chair])]);
        let library = ObjectLibrary::load(&dir).unwrap();
        assert_eq!(library.objects().len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }

    proptest! {
        #![proptest_config(fuzz::config())]

        /// No panic or hang; an error names a file in the folder and carries no document.
        #[test]
        fn fuzz_object_library_folder(folders in prop::collection::vec(folder(), 0..3)) {
            let dir = case_dir();
            write(&dir, &folders);
            let d = dir.clone();
            let result = fuzz::within("object library", move || {
                ObjectLibrary::load(&d).map(|l| l.objects().len()).map_err(|e| e.to_string())
            });
            let _ = std::fs::remove_dir_all(&dir);
            match result {
                Ok(n) => prop_assert!(n >= 1 && n <= folders.len()),
                Err(e) => {
                    prop_assert!(e.contains(&dir.display().to_string()), "{e}");
                    prop_assert!(e.len() < 1024, "{} bytes: {e}", e.len());
                }
            }
        }
    }
}
