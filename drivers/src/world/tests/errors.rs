//! Every kind of bad input gives a one-line error naming the file and the problem.

use std::path::Path;

use super::{assert_error, room_pgm, square_room, TempDir};
use crate::{Pose2, World};

fn parse(text: &str) -> Result<World, crate::WorldError> {
    World::from_json_str(text, Path::new("."), "foo.json", None)
}

const START: &str = r#""start": {"x": 2, "y": 2, "theta": 0}"#;

#[test]
fn a_valid_square_room_loads() {
    let w = parse(&square_room(START)).unwrap();
    assert_eq!(w.name, "square");
    assert_eq!(w.walls.len(), 4);
    assert_eq!(w.start, Pose2::new(2.0, 2.0, 0.0));
}

#[test]
fn missing_file_and_unknown_type() {
    assert_error(
        World::load(Path::new("/nonexistent/foo.json"), None),
        &["world file /nonexistent/foo.json: cannot read"],
    );
    assert_error(
        World::load(Path::new("foo.txt"), None),
        &["foo.txt", "unsupported"],
    );
    assert_error(
        World::resolve("no-such-world", None),
        &["no-such-world", "not a built-in", "pacom"],
    );
}

#[test]
fn malformed_json_names_line_and_column() {
    assert_error(
        parse("{\n  \"name\": \"x\",\n  oops\n}"),
        &["world file foo.json: bad JSON", "line 3 column"],
    );
    assert_error(
        parse(&square_room(&format!("{START}, \"colour\": 1"))),
        &["unknown field `colour`"],
    );
    assert_error(
        parse(&square_room(r#""start": {"x": 2, "y": 2, "heading": 0}"#)),
        &["unknown field `heading`"],
    );
    assert_error(
        parse(&square_room(&format!(
            r#"{START}, "objects": [{{"label": "a", "x": 1, "y": 1, "radius": 0.2, "z": 0}}]"#
        ))),
        &["unknown field `z`"],
    );
}

#[test]
fn walls_xor_map() {
    assert_error(
        parse(&format!(r#"{{"name": "x", {START}}}"#)),
        &["neither `walls` nor `map`"],
    );
    assert_error(
        parse(&square_room(&format!(r#""map": "m.yaml", {START}"#))),
        &["both `walls` and `map`"],
    );
}

#[test]
fn wall_thickness_defaults_is_bounded_and_only_for_walls() {
    let w = parse(&square_room(START)).unwrap();
    assert_eq!(w.wall_thickness_m, crate::world::DEFAULT_WALL_THICKNESS_M);
    let with = |t: &str| {
        parse(&square_room(&format!(
            r#""wall_thickness_m": {t}, {START}"#
        )))
    };
    assert_eq!(with("0").unwrap().wall_thickness_m, 0.0);
    assert_eq!(with("0.25").unwrap().wall_thickness_m, 0.25);
    assert_error(
        with("-0.1"),
        &["world file foo.json: wall_thickness_m: must be in [0, 1] m, got -0.1"],
    );
    assert_error(
        with("1.5"),
        &["world file foo.json: wall_thickness_m: must be in [0, 1] m, got 1.5"],
    );
    assert_error(with(r#""thick""#), &["foo.json", "wall_thickness_m"]);
    assert_error(
        parse(&format!(
            r#"{{"map": "m.yaml", "wall_thickness_m": 0.1, {START}}}"#
        )),
        &["wall_thickness_m: applies to `walls` only"],
    );
}

#[test]
fn non_finite_numbers() {
    assert_error(
        parse(&square_room(r#""start": {"x": 1e999, "y": 2}"#)),
        &["foo.json", "bad JSON"],
    );
    let nan = Pose2::new(f64::NAN, 1.0, 0.0);
    let r = World::from_json_str(&square_room(START), Path::new("."), "foo.json", Some(nan));
    assert_error(r, &["foo.json", "start: must be finite"]);
}

#[test]
fn polylines_objects_rooms() {
    let text = r#"{"walls": [[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]], [[1, 1]]], "start": {"x": 2, "y": 2}}"#;
    assert_error(
        parse(text),
        &["walls[1]: a polyline needs at least 2 points, got 1"],
    );
    let obj = |o: &str| parse(&square_room(&format!(r#"{START}, "objects": [{o}]"#)));
    assert_error(
        obj(r#"{"label": "a", "x": 1, "y": 1, "radius": -0.2}"#),
        &["world file foo.json: objects[0].radius: must be positive and at most 5 m, got -0.2"],
    );
    assert_error(
        obj(r#"{"label": "a", "x": 1, "y": 1, "radius": 0}"#),
        &["objects[0].radius"],
    );
    assert_error(
        obj(r#"{"label": "", "x": 1, "y": 1, "radius": 0.2}"#),
        &["objects[0].label"],
    );
    // Wrong types and unknown fields name the object and the field.
    assert_error(
        obj(
            r#"{"label": "a", "x": 1, "y": 1, "radius": 0.2}, {"label": "b", "x": "one", "y": 1, "radius": 0.2}"#,
        ),
        &["world file foo.json: objects[1].x: invalid type: string \"one\", expected f64"],
    );
    assert_error(
        obj(r#"{"label": 7, "x": 1, "y": 1, "radius": 0.2}"#),
        &["objects[0].label: invalid type: integer `7`"],
    );
    assert_error(
        obj(r#"{"label": "a", "x": 1, "y": 1, "radius": 0.2, "height": 1}"#),
        &["objects[0].height: unknown field `height`"],
    );
    assert_error(
        obj(r#"{"label": "box", "x": 0.1, "y": 1, "radius": 0.2}"#),
        &["objects[0] (box)", "overlaps a wall"],
    );
    let room = parse(&square_room(&format!(
        r#"{START}, "rooms": [{{"name": "r", "polygon": [[0, 0], [1, 1]]}}]"#
    )));
    assert_error(room, &["rooms[0].polygon: needs at least 3 points, got 2"]);
}

#[test]
fn bad_start_poses() {
    let at = |x: f64, y: f64| {
        World::from_json_str(
            &square_room(START),
            Path::new("."),
            "foo.json",
            Some(Pose2::new(x, y, 0.0)),
        )
    };
    assert_error(
        at(0.0, 2.0),
        &["world file foo.json: start (0.00, 2.00) is inside a wall"],
    );
    // The wall at x = 0 is 0.1 m thick: its face is at x = 0.05.
    assert_error(at(0.1, 2.0), &["start (0.10, 2.00) is 0.05 m from a wall"]);
    assert_error(
        at(0.03, 2.0),
        &["world file foo.json: start (0.03, 2.00) is inside a wall"],
    );
    assert_error(at(6.0, 2.0), &["start (6.00, 2.00) is not enclosed"]);
    let object = |y: f64| {
        let o = format!(r#""objects": [{{"label": "box", "x": 2, "y": {y}, "radius": 0.3}}]"#);
        parse(&square_room(&format!("{START}, {o}")))
    };
    assert_error(
        object(2.2),
        &["start (2.00, 2.00) is inside objects[0] (box)"],
    );
    assert_error(
        object(2.5),
        &["start (2.00, 2.00) is 0.20 m from objects[0] (box)"],
    );
    assert_error(parse(&square_room(r#""name2": 1"#)), &["unknown field"]);
    let open = r#"{"walls": [[[0, 0], [4, 0], [4, 4], [0, 4]]], "start": {"x": 2, "y": 2}}"#;
    assert_error(parse(open), &["not enclosed"]);
    let missing = r#"{"walls": [[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]]}"#;
    assert_error(parse(missing), &["start: missing"]);
}

fn write_map(dir: &TempDir, yaml: &str, image: Option<&[u8]>) -> std::path::PathBuf {
    if let Some(bytes) = image {
        dir.write("m.pgm", bytes);
    }
    dir.write("m.yaml", yaml)
}

const GOOD_YAML: &str = "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

#[test]
fn map_files() {
    let dir = TempDir::new("map-errors");
    let ok = World::load(&write_map(&dir, GOOD_YAML, Some(&room_pgm(12))), None).unwrap();
    assert!(ok.is_map_world());
    assert!(ok.objects.is_empty());

    let yaml = write_map(&dir, &GOOD_YAML.replace("0.1\n", "-0.1\n"), None);
    assert_error(
        World::load(&yaml, None),
        &[
            "map ",
            "m.yaml: resolution must be in [0.01, 1] m per pixel, got -0.1",
        ],
    );
    let yaml = write_map(&dir, &GOOD_YAML.replace("0.65", "1.5"), None);
    assert_error(
        World::load(&yaml, None),
        &["occupied_thresh must be in [0, 1], got 1.5"],
    );
    let yaml = write_map(&dir, &GOOD_YAML.replace("0.196", "-0.1"), None);
    assert_error(World::load(&yaml, None), &["free_thresh must be in [0, 1]"]);
    let yaml = write_map(&dir, &GOOD_YAML.replace("[0, 0, 0]", "[0, 0, 0.5]"), None);
    assert_error(World::load(&yaml, None), &["origin yaw"]);
    let yaml = write_map(&dir, "image: [\n", None);
    assert_error(World::load(&yaml, None), &["m.yaml: bad YAML"]);
    let yaml = write_map(&dir, &GOOD_YAML.replace("m.pgm", "missing.pgm"), None);
    assert_error(
        World::load(&yaml, None),
        &["image missing.pgm: cannot read"],
    );

    let pgm = room_pgm(12);
    let yaml = write_map(&dir, GOOD_YAML, Some(&pgm[..pgm.len() - 5]));
    assert_error(World::load(&yaml, None), &["image m.pgm: truncated"]);
    let mut long = pgm.clone();
    long.extend_from_slice(&[0; 7]);
    let yaml = write_map(&dir, GOOD_YAML, Some(&long));
    assert_error(
        World::load(&yaml, None),
        &["image m.pgm: size does not match header"],
    );
    let yaml = write_map(&dir, GOOD_YAML, Some(b"GIF89a garbage"));
    assert_error(World::load(&yaml, None), &["image m.pgm: not a PGM"]);
    let yaml = write_map(&dir, GOOD_YAML, Some(b"P5\n2 2\n65535\n\0\0\0\0\0\0\0\0"));
    assert_error(World::load(&yaml, None), &["maxval 65535"]);

    // All solid: nowhere to start.
    let mut solid = b"P5\n4 4\n255\n".to_vec();
    solid.extend_from_slice(&[0; 16]);
    let yaml = write_map(&dir, GOOD_YAML, Some(&solid));
    assert_error(World::load(&yaml, None), &["m.yaml", "no free spot"]);
    // A start given on a solid pixel.
    let yaml = write_map(&dir, GOOD_YAML, Some(&pgm));
    assert_error(
        World::load(&yaml, Some(Pose2::new(0.05, 0.05, 0.0))),
        &["start (0.05, 0.05) is inside a wall"],
    );
}

#[test]
fn json_world_with_a_bad_map_names_the_map() {
    let dir = TempDir::new("json-map-errors");
    dir.write("m.yaml", GOOD_YAML.replace("m.pgm", "nope.pgm"));
    let json = dir.write(
        "w.json",
        r#"{"name": "w", "map": "m.yaml", "start": {"x": 0.6, "y": 0.6}}"#,
    );
    assert_error(
        World::load(&json, None),
        &["map ", "m.yaml: image nope.pgm: cannot read"],
    );
}

#[test]
fn world_file_zones_are_read_and_a_bad_kind_names_the_field() {
    let walls = r#""walls": [[[0,0],[4,0],[4,4],[0,4],[0,0]]], "start": {"x": 1, "y": 1}"#;
    let ok = format!(
        r#"{{{walls}, "zones": [{{"kind": "keep_out", "polygon": [[2,2],[3,2],[3,3]]}}]}}"#
    );
    let w =
        crate::World::from_json_str(&ok, std::path::Path::new("."), "z.json", None).expect("valid");
    assert_eq!(w.zones.len(), 1);
    assert_eq!(w.zones[0].kind, crate::WorldZoneKind::KeepOut);
    let bad =
        format!(r#"{{{walls}, "zones": [{{"kind": "moat", "polygon": [[2,2],[3,2],[3,3]]}}]}}"#);
    let e = crate::World::from_json_str(&bad, std::path::Path::new("."), "z.json", None)
        .expect_err("unknown kind");
    let text = e.to_string();
    assert!(
        text.contains("z.json") && text.contains("zones[0].kind"),
        "{text}"
    );
}
