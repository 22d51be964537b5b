//! The limits of docs/worlds.md ("Limits"): each input the attack probe found hanging or
//! exhausting memory is refused at once, with a one-line error naming the file and field.

use std::path::Path;
use std::time::{Duration, Instant};

use super::{assert_error, room_pgm, square_room, TempDir};
use crate::world::limits;
use crate::World;

const START: &str = r#""start": {"x": 2, "y": 2, "theta": 0}"#;

fn parse(text: &str) -> Result<World, crate::WorldError> {
    World::from_json_str(text, Path::new("."), "foo.json", None)
}

/// Runs `f`, failing if it takes longer than a refusal should.
#[track_caller]
fn quickly<T>(f: impl FnOnce() -> T) -> T {
    let t0 = Instant::now();
    let out = f();
    assert!(
        t0.elapsed() < Duration::from_secs(2),
        "took {:?}",
        t0.elapsed()
    );
    out
}

#[test]
fn walls_at_1e18_are_refused_before_rasterising() {
    // Regression: the cell index wrapped, the size check passed and the raster looped forever.
    let text = r#"{"walls": [[[-1e18, -1e18], [1e18, -1e18], [1e18, 1e18], [-1e18, 1e18], [-1e18, -1e18]]], "start": {"x": 0, "y": 0}}"#;
    assert_error(
        quickly(|| parse(text)),
        &["foo.json", "walls[0][0]", "10000 m"],
    );
    // Within the coordinate limit but wider than a building: refused by extent.
    let text = r#"{"walls": [[[-5000, -5000], [5000, -5000], [5000, 5000], [-5000, 5000], [-5000, -5000]]], "start": {"x": 0, "y": 0}}"#;
    assert_error(
        quickly(|| parse(text)),
        &["foo.json", "10000.0 x 10000.0 m", "250 m"],
    );
    assert_error(
        quickly(|| {
            World::from_json_str(
                &square_room(START),
                Path::new("."),
                "foo.json",
                Some(crate::Pose2::new(1e300, 0.0, 0.0)),
            )
        }),
        &["start: must be finite and within"],
    );
}

#[test]
fn world_with_100000_objects_is_refused() {
    // Regression: 100,000 objects made the simulator take a minute per 5 simulated seconds.
    let objects: Vec<String> = (0..100_000)
        .map(|_| r#"{"label": "box", "x": 1, "y": 1, "radius": 0.1}"#.to_owned())
        .collect();
    let text = square_room(&format!(r#"{START}, "objects": [{}]"#, objects.join(",")));
    assert_error(
        quickly(|| parse(&text)),
        &["foo.json", "objects: 100000 is more than the limit of 1000"],
    );
    let rooms: Vec<String> = (0..2000)
        .map(|_| r#"{"name": "r", "polygon": [[0, 0], [1, 0], [1, 1]]}"#.to_owned())
        .collect();
    let text = square_room(&format!(r#"{START}, "rooms": [{}]"#, rooms.join(",")));
    assert_error(
        quickly(|| parse(&text)),
        &["rooms: 2000 is more than the limit"],
    );
    let text = square_room(&format!(
        r#"{START}, "objects": [{{"label": "box", "x": 2, "y": 2, "radius": 1e9}}]"#
    ));
    assert_error(
        quickly(|| parse(&text)),
        &["objects[0].radius", "at most 5 m"],
    );
    let text = square_room(START).replace(r#""square""#, &format!(r#""{}""#, "n".repeat(1000)));
    assert_error(quickly(|| parse(&text)), &["name: 1000 characters"]);
}

const YAML: &str = "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n";

#[test]
fn map_resolution_1e300_or_1000_is_refused() {
    // Regression: 1e300 hung in the first scan; 1000 on 100 x 100 px ran at 945 MB.
    let dir = TempDir::new("limits-resolution");
    dir.write("m.pgm", room_pgm(100));
    let yaml = dir.write("m.yaml", YAML.replace("0.1", "1e300"));
    assert_error(
        quickly(|| World::load(&yaml, None)),
        &["m.yaml", "resolution must be in [0.01, 1]", "1e300"],
    );
    let yaml = dir.write("m.yaml", YAML.replace("0.1", "1000"));
    assert_error(
        quickly(|| World::load(&yaml, None)),
        &["resolution", "got 1000"],
    );
    // At 1 m per pixel, 300 px is wider than a building.
    dir.write("m.pgm", room_pgm(300));
    let yaml = dir.write("m.yaml", YAML.replace("0.1", "1"));
    assert_error(
        quickly(|| World::load(&yaml, None)),
        &["image m.pgm: 300x300 px at 1 m", "250 m"],
    );
    let yaml = dir.write("m.yaml", YAML.replace("[0, 0, 0]", "[1e17, 0, 0]"));
    assert_error(
        quickly(|| World::load(&yaml, None)),
        &["origin", "within 10000 m"],
    );
}

#[test]
fn map_yaml_with_100000_nested_brackets_is_refused_at_once() {
    // Regression: the YAML parser took 45 s to refuse it.
    let dir = TempDir::new("limits-nesting");
    let yaml = dir.write("m.yaml", "[".repeat(60_000));
    assert_error(
        quickly(|| World::load(&yaml, None)),
        &["m.yaml", "bad YAML", "nested deeper than the limit of 32"],
    );
    let yaml = dir.write("m.yaml", vec![b' '; 100_000]);
    assert_error(
        quickly(|| World::load(&yaml, None)),
        &["m.yaml", "larger than the limit of 65536 bytes"],
    );
}

/// A 1 x 1 PNG whose header then declares `side` x `side` pixels, with a valid CRC.
fn png_declaring(side: u32) -> Vec<u8> {
    let png = crate::world::png_image::tests::encode(1, 1, png::ColorType::Grayscale, &[255]);
    crate::world::png_image::tests::with_declared_size(png, side, side)
}

#[test]
fn png_declaring_11584_px_square_is_refused_from_its_header() {
    // Regression: the pixel check came after decoding, at 1.25 GB.
    let dir = TempDir::new("limits-png");
    dir.write("m.png", png_declaring(11_584));
    let yaml = dir.write("m.yaml", YAML.replace("m.pgm", "m.png"));
    assert_error(
        quickly(|| World::load(&yaml, None)),
        &["image m.png", "11584x11584 px", "limit of 33554432 pixels"],
    );
    assert!(crate::world::image::decode_grey_image(&png_declaring(1)).is_ok());
}

#[test]
fn a_1_gb_world_file_is_refused_unread() {
    // Regression: a 1 GB file given as a world was read whole.
    let dir = TempDir::new("limits-size");
    let path = dir.0.join("big.json");
    let file = std::fs::File::create(&path).unwrap();
    file.set_len(1 << 30).unwrap(); // sparse: costs no disk
    assert_error(
        quickly(|| World::load(&path, None)),
        &["big.json", "larger than the limit of 16777216 bytes"],
    );
    const { assert!(limits::MAX_WORLD_FILE_BYTES < 1 << 30) };
}

#[test]
fn image_dev_zero_is_refused() {
    // Regression: `image: /dev/zero` read until memory ran out.
    let dir = TempDir::new("limits-dev-zero");
    let yaml = dir.write("m.yaml", YAML.replace("m.pgm", "/dev/zero"));
    assert_error(
        quickly(|| World::load(&yaml, None)),
        &["image /dev/zero", "not a regular file"],
    );
}

#[test]
fn a_map_naming_a_text_file_does_not_echo_it() {
    // Regression: the error printed the named file's contents.
    let dir = TempDir::new("limits-echo");
    let secret = "top secret line one that must never appear in an error message";
    dir.write("notes.txt", secret);
    let json = dir.write(
        "w.json",
        r#"{"map": "notes.txt", "start": {"x": 1, "y": 1}}"#,
    );
    let err = World::load(&json, None).unwrap_err().to_string();
    assert!(!err.contains("must never appear"), "{err}");
    assert!(
        err.contains("notes.txt") && err.contains("is not a map_server YAML"),
        "{err}"
    );
    // A map whose image is a text file: named, not echoed.
    dir.write("m.yaml", YAML.replace("m.pgm", "notes.txt"));
    let err = World::load(&dir.0.join("m.yaml"), None)
        .unwrap_err()
        .to_string();
    assert!(
        !err.contains("secret") && err.contains("image notes.txt: not a PGM"),
        "{err}"
    );
}
