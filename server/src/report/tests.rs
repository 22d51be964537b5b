//! The report's HTML: every section there, every text escaped, the picture embedded or its
//! absence said.

use super::*;
use crate::export::semantic_map::ObjectExport;
use crate::serve::messages::EventKind;
use engine::objects::ellipse::Ellipse;
use engine::rooms::RoomKind;

const HOSTILE: &str = "<img src=x onerror=alert(1)>\"&'";

fn object(id: u64, label: &str, mean: [f64; 2]) -> ObjectExport {
    ObjectExport {
        id,
        label: label.into(),
        mean,
        covariance: [1e-3, 0.0, 1e-3],
        map_covariance: [1e-3, 0.0, 1e-3],
        ellipse: Ellipse {
            center: mean,
            semi_major_m: 0.123,
            semi_minor_m: 0.045,
            angle_rad: 0.5,
            confidence: 0.95,
        },
        hits: 7,
        misses: 1,
        existence_probability: 0.97,
        confidence: 0.9,
        first_seen_s: 1.0,
        last_seen_s: 2.0,
        image: None,
        confirmed: false,
    }
}

fn sample(picture: Picture) -> Report {
    let room = |id, kind, area_m2| Room {
        id,
        kind,
        area_m2,
        centroid_m: [0.0, 0.0],
        width_m: 2.0,
        outline_m: vec![],
        door_ids: vec![0],
        name: None,
    };
    Report {
        heading: Heading {
            world: format!("world {HOSTILE}"),
            strategy: "combined".into(),
            planner: Some("tour".into()),
            seed: 7,
            state: "Complete".into(),
            source: "headless run".into(),
            robot: "simulator".into(),
        },
        figures: Figures {
            mission_time_s: 725.0,
            path_length_m: 112.56,
            decisions: 23,
            collisions: 0,
            wall_time_s: Some(1.1),
            improvement: None,
        },
        coverage: Coverage {
            laser: Some(0.9995),
            camera: Some(0.9614),
            camera_of_known: 0.998,
            free_area_m2: Some(58.57),
            reachable: Some(Reachable {
                laser: 0.9991,
                camera: 0.9652,
                area_m2: 58.2,
            }),
        },
        return_home: ReturnHome {
            home_m: Some([2.0, 2.0]),
            measured: None,
            status: Some("not driven".into()),
        },
        rooms: vec![
            room(1, RoomKind::Room, 8.0),
            room(2, RoomKind::Corridor, 30.5),
        ],
        doors: 1,
        objects: vec![
            PlacedObject {
                room: Some(1),
                object: object(3, HOSTILE, [1.35, 2.65]),
            },
            PlacedObject {
                room: Some(2),
                object: object(4, "chair", [5.5, 1.4]),
            },
            PlacedObject {
                room: None,
                object: object(5, "box", [50.0, 50.0]),
            },
        ],
        goals: GoalCounts::new([GoalOutcome::Reached, GoalOutcome::Abandoned], 3),
        events: EventList {
            lines: vec![EventMsg {
                t: 65.0,
                kind: EventKind::ObjectFound,
                message: format!("{HOSTILE} (object 3) found"),
            }],
            earlier: Some(0),
            note: None,
        },
        picture,
    }
}

#[test]
fn every_section_is_there_with_its_figures() {
    let html = html::render(&sample(Picture::Png(b"\x89PNG\r\n\x1a\nfake".to_vec())));
    for id in [
        "summary",
        "map",
        "coverage",
        "path",
        "return-home",
        "rooms",
        "objects",
        "events",
    ] {
        assert!(html.contains(&format!("<section id=\"{id}\">")), "{id}");
    }
    assert!(html.contains("data:image/png;base64,iVBORw0KGg"));
    assert!(html.contains(r#"data-figure="laser_coverage" data-value="0.9995">100.0"#));
    assert!(html.contains(r#"data-figure="camera_coverage_reachable" data-value="0.9652">96.5"#));
    assert!(html.contains(
        r#"<tr data-room="2"><td>corridor 2</td><td class="n" data-area-m2="30.5">30.5</td>"#
    ));
    // Objects under their room's heading, the one in no room last.
    let room1 = html
        .find("<h3>room 1 (8.0 m²)</h3>")
        .expect("room 1's objects");
    let room2 = html
        .find("<h3>corridor 2 (30.5 m²)</h3>")
        .expect("corridor 2's objects");
    let loose = html
        .find("<h3>In no room</h3>")
        .expect("the objects in no room");
    let chair = html.find(r#"<tr data-object="4">"#).expect("the chair");
    assert!(room1 < room2 && room2 < chair && chair < loose);
    assert!(html.contains("<td class=\"n\">5.50</td><td class=\"n\">1.40</td><td class=\"n\">123</td><td class=\"n\">45</td>"));
    assert!(html.contains("<td class=\"n\">01:05</td><td class=\"kind\">object found</td>"));
    assert!(html.contains("12 min 05 s") && html.contains("2: 1 reached, 1 abandoned<"));
    assert!(!html.contains("<script"), "the report runs no script");
}

#[test]
fn a_hostile_label_or_name_is_text_not_markup() {
    let html = html::render(&sample(Picture::Unavailable(format!(
        "no adapter {HOSTILE}"
    ))));
    assert!(
        !html.contains("<img src=x"),
        "unescaped markup in the report"
    );
    assert!(!html.contains("onerror=alert(1)>\""));
    let escaped = "&lt;img src=x onerror=alert(1)&gt;&quot;&amp;&#39;";
    // The world in the title and heading, the label in its table, the event, the reason.
    assert!(html.matches(escaped).count() >= 5, "{html}");
    assert!(html.contains("The map picture is unavailable: no adapter &lt;img"));
    assert!(!html.contains("data:image/png"));
}
