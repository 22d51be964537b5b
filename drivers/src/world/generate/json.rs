//! The generated building as a world JSON file (docs/worlds.md), one wall, object or room per
//! line, numbers in metres with two decimals: the same building always gives the same bytes.

use std::fmt::Write as _;

use super::rect::Cm;

/// A room of the ground truth: its name and corners in cm.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TruthRoom {
    pub name: String,
    pub corners: Vec<[Cm; 2]>,
}

/// What the file holds, in cm.
#[derive(Debug)]
pub(super) struct Contents<'a> {
    pub name: &'a str,
    pub walls: &'a [Vec<[Cm; 2]>],
    pub objects: &'a [super::objects::Object],
    pub rooms: &'a [TruthRoom],
    pub start: [Cm; 2],
}

/// Centimetres as metres with two decimals.
fn m(cm: Cm) -> String {
    let sign = if cm < 0 { "-" } else { "" };
    format!("{sign}{}.{:02}", cm.abs() / 100, cm.abs() % 100)
}

fn point(p: [Cm; 2]) -> String {
    format!("[{}, {}]", m(p[0]), m(p[1]))
}

/// A JSON string literal (names and labels are plain ASCII, but quote them properly anyway).
fn string(text: &str) -> String {
    serde_json::Value::String(text.to_owned()).to_string()
}

fn list(items: Vec<String>) -> String {
    if items.is_empty() {
        return "[]".into();
    }
    format!("[\n    {}\n  ]", items.join(",\n    "))
}

pub(super) fn write(c: &Contents<'_>) -> String {
    let walls = c
        .walls
        .iter()
        .map(|line| {
            let points: Vec<String> = line.iter().map(|&p| point(p)).collect();
            format!("[{}]", points.join(", "))
        })
        .collect();
    let objects = c
        .objects
        .iter()
        .map(|o| {
            format!(
                "{{\"label\": {}, \"x\": {}, \"y\": {}, \"radius\": {}}}",
                string(o.label),
                m(o.x),
                m(o.y),
                m(o.radius)
            )
        })
        .collect();
    let rooms = c
        .rooms
        .iter()
        .map(|r| {
            let corners: Vec<String> = r.corners.iter().map(|&p| point(p)).collect();
            format!(
                "{{\"name\": {}, \"polygon\": [{}]}}",
                string(&r.name),
                corners.join(", ")
            )
        })
        .collect();
    let mut text = String::from("{\n");
    let _ = writeln!(text, "  \"name\": {},", string(c.name));
    let _ = writeln!(text, "  \"walls\": {},", list(walls));
    let _ = writeln!(text, "  \"objects\": {},", list(objects));
    let _ = writeln!(text, "  \"rooms\": {},", list(rooms));
    let _ = writeln!(
        text,
        "  \"start\": {{\"x\": {}, \"y\": {}, \"theta\": 0.0}}",
        m(c.start[0]),
        m(c.start[1])
    );
    text.push_str("}\n");
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centimetres_are_written_as_metres() {
        assert_eq!(m(0), "0.00");
        assert_eq!(m(1205), "12.05");
        assert_eq!(m(-35), "-0.35");
        assert_eq!(string("a \"b\""), "\"a \\\"b\\\"\"");
    }
}
