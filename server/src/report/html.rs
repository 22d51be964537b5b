//! The report as one self-contained HTML page: inline CSS (`report.css`), the map picture
//! as a PNG data URI, no script and nothing fetched, so that it reads the same saved to
//! disk, mailed or printed to PDF. Every text from the mission goes through
//! [`escape::text`](super::escape::text).

use std::fmt::Write as _;

use base64::Engine as _;

use super::escape::text as esc;
use super::format::{clock, duration, num, pct, NONE};
use super::rooms::room_name;
use super::{Figures, Picture, PlacedObject, Report};

const CSS: &str = include_str!("report.css");

/// The whole page.
pub fn render(report: &Report) -> String {
    let h = &report.heading;
    let mut out = String::with_capacity(64 * 1024);
    let _ = writeln!(
        out,
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>Mission report: {world}</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n\
         <header>\n<h1>Mission report: {world}</h1>\n\
         <p class=\"sub\"><span id=\"state\" class=\"state\">{state}</span> · {source} · \
         strategy {strategy}{planner} · seed {seed} · robot {robot}</p>\n</header>",
        world = esc(&h.world),
        state = esc(&h.state),
        source = esc(&h.source),
        strategy = esc(&h.strategy),
        planner = h
            .planner
            .as_deref()
            .map_or(String::new(), |p| format!(", planner {}", esc(p))),
        seed = h.seed,
        robot = esc(&h.robot),
    );
    summary(&mut out, report);
    picture(&mut out, &report.picture);
    coverage(&mut out, report);
    path(&mut out, report);
    return_home(&mut out, report);
    rooms(&mut out, report);
    objects(&mut out, report);
    events(&mut out, report);
    let _ = writeln!(
        out,
        "<footer>mission-control {} · figures as docs/report.md describes them</footer>\n\
         </body>\n</html>",
        env!("CARGO_PKG_VERSION")
    );
    out
}

/// One `<div><dt>…</dt><dd>…</dd></div>` of a figures grid; `name` is the figure's
/// `data-figure` (docs/report.md), `value` its raw value (`data-value`).
fn figure(out: &mut String, name: &str, title: &str, shown: &str, value: Option<f64>) {
    let raw = value
        .filter(|v| v.is_finite())
        .map_or(String::new(), |v| format!(" data-value=\"{v}\""));
    let _ = writeln!(
        out,
        "<div><dt>{title}</dt><dd data-figure=\"{name}\"{raw}>{shown}</dd></div>"
    );
}

/// The mission's time and distance, which the summary and the path's section both lead with.
fn time_and_distance(out: &mut String, f: &Figures) {
    let time = duration(f.mission_time_s);
    figure(
        out,
        "mission_time_s",
        "Mission time",
        &time,
        Some(f.mission_time_s),
    );
    let dist = num(Some(f.path_length_m), 1, " m");
    figure(
        out,
        "path_length_m",
        "Distance driven",
        &dist,
        Some(f.path_length_m),
    );
}

fn summary(out: &mut String, r: &Report) {
    let f = &r.figures;
    out.push_str("<section id=\"summary\">\n<h2>Summary</h2>\n<dl class=\"figs\">\n");
    time_and_distance(out, f);
    let camera = pct(r.coverage.camera);
    figure(
        out,
        "camera_coverage",
        "Floor seen by the camera",
        &camera,
        r.coverage.camera,
    );
    let rooms = r.rooms.len().to_string();
    figure(out, "rooms", "Rooms", &rooms, Some(r.rooms.len() as f64));
    let objects = r.objects.len().to_string();
    figure(
        out,
        "objects",
        "Objects",
        &objects,
        Some(r.objects.len() as f64),
    );
    let collisions = f.collisions.to_string();
    figure(
        out,
        "collisions",
        "Collisions",
        &collisions,
        Some(f.collisions as f64),
    );
    out.push_str("</dl>\n</section>\n");
}

fn picture(out: &mut String, p: &Picture) {
    out.push_str("<section id=\"map\">\n<h2>Map</h2>\n");
    match p {
        Picture::Png(png) => {
            let b64 = base64::engine::general_purpose::STANDARD.encode(png);
            let _ = writeln!(
                out,
                "<img class=\"map\" alt=\"The map: occupancy grid, floor seen by the camera, \
                 rooms, the robot's path and the objects with their 95 % ellipses\" \
                 src=\"data:image/png;base64,{b64}\">"
            );
        }
        Picture::Unavailable(why) => {
            let _ = writeln!(
                out,
                "<p class=\"unavailable\">The map picture is unavailable: {}.</p>",
                esc(why)
            );
        }
    }
    out.push_str("</section>\n");
}

fn coverage(out: &mut String, r: &Report) {
    let c = &r.coverage;
    out.push_str("<section id=\"coverage\">\n<h2>Coverage</h2>\n<dl class=\"figs\">\n");
    figure(
        out,
        "laser_coverage",
        "Floor mapped by the laser",
        &pct(c.laser),
        c.laser,
    );
    figure(
        out,
        "camera_coverage",
        "Floor seen by the camera",
        &pct(c.camera),
        c.camera,
    );
    let known = Some(c.camera_of_known);
    figure(
        out,
        "camera_coverage_of_known",
        "Camera, of the floor mapped",
        &pct(known),
        known,
    );
    if c.free_area_m2.is_some() {
        let free = num(c.free_area_m2, 1, " m²");
        figure(
            out,
            "free_area_m2",
            "Free floor of the building",
            &free,
            c.free_area_m2,
        );
    }
    match &c.reachable {
        Some(reach) => {
            let (l, k, a) = (Some(reach.laser), Some(reach.camera), Some(reach.area_m2));
            figure(
                out,
                "laser_coverage_reachable",
                "Laser, of the reachable floor",
                &pct(l),
                l,
            );
            figure(
                out,
                "camera_coverage_reachable",
                "Camera, of the reachable floor",
                &pct(k),
                k,
            );
            let area = num(a, 1, " m²");
            figure(
                out,
                "reachable_area_m2",
                "Floor the robot can reach",
                &area,
                a,
            );
        }
        None => figure(
            out,
            "laser_coverage_reachable",
            "Of the reachable floor",
            "not measured (headless runs measure it)",
            None,
        ),
    }
    out.push_str("</dl>\n");
    if c.laser.is_none() {
        out.push_str(
            "<p class=\"note\">No ground truth (a real robot): the building's floor is not \
             known, only the engine's own estimate is.</p>\n",
        );
    }
    out.push_str("</section>\n");
}

fn path(out: &mut String, r: &Report) {
    let f = &r.figures;
    let g = &r.goals;
    out.push_str("<section id=\"path\">\n<h2>Path, time and distance</h2>\n<dl class=\"figs\">\n");
    time_and_distance(out, f);
    let decisions = f.decisions.to_string();
    figure(
        out,
        "decisions",
        "Decisions",
        &decisions,
        Some(f.decisions as f64),
    );
    let parts: Vec<String> = [
        (g.reached, "reached"),
        (g.abandoned, "abandoned"),
        (g.invalidated, "too near an obstacle"),
        (g.interrupted, "interrupted"),
        (g.pending, "under way"),
    ]
    .into_iter()
    .filter(|(n, _)| *n > 0)
    .map(|(n, what)| format!("{n} {what}"))
    .collect();
    let goals = match parts.is_empty() {
        true => g.total().to_string(),
        false => format!("{}: {}", g.total(), parts.join(", ")),
    };
    figure(out, "goals", "Goals", &goals, Some(g.total() as f64));
    let visits = g.visits.to_string();
    figure(
        out,
        "visits",
        "Second looks at objects",
        &visits,
        Some(g.visits as f64),
    );
    if let Some(i) = &f.improvement {
        let shown = format!(
            "{} and {} ({} looks: {} confirmed, {} removed)",
            duration(i.sim_time_s),
            num(Some(i.path_length_m), 1, " m"),
            i.visits,
            i.confirmed,
            i.removed
        );
        figure(
            out,
            "improvement",
            "Of which the second looks",
            &shown,
            None,
        );
    }
    if let Some(w) = f.wall_time_s {
        let shown = num(Some(w), 1, " s");
        figure(
            out,
            "wall_time_s",
            "Computer time (headless run)",
            &shown,
            Some(w),
        );
    }
    out.push_str("</dl>\n</section>\n");
}

fn return_home(out: &mut String, r: &Report) {
    let h = &r.return_home;
    out.push_str("<section id=\"return-home\">\n<h2>Return home</h2>\n<dl class=\"figs\">\n");
    let home = h
        .home_m
        .map_or(NONE.to_string(), |[x, y]| format!("({x:.2}, {y:.2}) m"));
    figure(out, "home", "Home", &home, None);
    match &h.measured {
        Some(m) => {
            let (d, t, e) = (Some(m.distance_m), Some(m.time_s), Some(m.final_error_m));
            figure(out, "return_distance_m", "Driven home", &num(d, 1, " m"), d);
            figure(out, "return_time_s", "Time home", &duration(m.time_s), t);
            let reached = if m.reached { "yes" } else { "no" };
            figure(
                out,
                "return_reached",
                "Reached",
                reached,
                Some(f64::from(u8::from(m.reached))),
            );
            figure(
                out,
                "return_final_error_m",
                "Ended from home",
                &num(e, 2, " m"),
                e,
            );
        }
        None => {
            let status = h.status.as_deref().unwrap_or("not measured");
            figure(out, "return_status", "Return", &esc(status), None);
        }
    }
    out.push_str("</dl>\n</section>\n");
}

fn rooms(out: &mut String, r: &Report) {
    let total: f64 = r.rooms.iter().map(|room| room.area_m2).sum();
    let _ = writeln!(
        out,
        "<section id=\"rooms\">\n<h2>Rooms</h2>\n<p>{} rooms and corridors, {} m² in all, \
         {} doors.</p>",
        r.rooms.len(),
        num(Some(total), 1, ""),
        r.doors
    );
    if r.rooms.is_empty() {
        out.push_str("<p class=\"note\">No rooms segmented yet.</p>\n</section>\n");
        return;
    }
    out.push_str(
        "<table class=\"rooms\">\n<thead><tr><th>room</th><th class=\"n\">area m²</th>\
         <th class=\"n\">widest m</th><th class=\"n\">doors</th><th class=\"n\">objects</th>\
         </tr></thead>\n<tbody>\n",
    );
    for room in &r.rooms {
        let objects = r.objects.iter().filter(|o| o.room == Some(room.id)).count();
        let _ = writeln!(
            out,
            "<tr data-room=\"{id}\"><td>{name}</td><td class=\"n\" data-area-m2=\"{area}\">{a}</td>\
             <td class=\"n\">{w}</td><td class=\"n\">{doors}</td><td class=\"n\">{objects}</td></tr>",
            id = room.id,
            name = esc(&room_name(room)),
            area = room.area_m2,
            a = num(Some(room.area_m2), 1, ""),
            w = num(Some(room.width_m), 1, ""),
            doors = room.door_ids.len(),
        );
    }
    out.push_str("</tbody>\n</table>\n</section>\n");
}

fn objects(out: &mut String, r: &Report) {
    let _ = writeln!(
        out,
        "<section id=\"objects\">\n<h2>Objects</h2>\n<p>{} objects. Positions are in metres \
         in the map's frame; ± is the 95 % ellipse's semi-axes: \
         the object is within it with 95 % probability.</p>",
        r.objects.len()
    );
    let mut groups: Vec<(String, Vec<&PlacedObject>)> = r
        .rooms
        .iter()
        .map(|room| {
            let list = r
                .objects
                .iter()
                .filter(|o| o.room == Some(room.id))
                .collect();
            (
                format!(
                    "{} ({} m²)",
                    room_name(room),
                    num(Some(room.area_m2), 1, "")
                ),
                list,
            )
        })
        .collect();
    let known = |o: &&PlacedObject| o.room.is_some_and(|id| r.rooms.iter().any(|x| x.id == id));
    let loose: Vec<&PlacedObject> = r.objects.iter().filter(|o| !known(o)).collect();
    groups.push(("In no room".to_string(), loose));
    for (title, list) in groups.iter().filter(|(_, l)| !l.is_empty()) {
        let _ = writeln!(
            out,
            "<h3>{}</h3>\n<table class=\"objects\">\n<thead><tr><th class=\"n\">id</th>\
             <th>label</th><th class=\"n\">x m</th><th class=\"n\">y m</th>\
             <th class=\"n\">± major mm</th><th class=\"n\">± minor mm</th>\
             <th class=\"n\">axis °</th><th class=\"n\">sightings</th>\
             <th class=\"n\">p(object)</th></tr></thead>\n<tbody>",
            esc(title)
        );
        for p in list {
            let o = &p.object;
            let e = &o.ellipse;
            let _ = writeln!(
                out,
                "<tr data-object=\"{id}\"><td class=\"n\">{id}</td><td>{label}</td>\
                 <td class=\"n\">{x}</td><td class=\"n\">{y}</td><td class=\"n\">{maj}</td>\
                 <td class=\"n\">{min}</td><td class=\"n\">{deg}</td><td class=\"n\">{hits}</td>\
                 <td class=\"n\">{p}</td></tr>",
                id = o.id,
                label = esc(&o.label),
                x = num(Some(o.mean[0]), 2, ""),
                y = num(Some(o.mean[1]), 2, ""),
                maj = num(Some(1000.0 * e.semi_major_m), 0, ""),
                min = num(Some(1000.0 * e.semi_minor_m), 0, ""),
                deg = num(Some(e.angle_rad.to_degrees()), 0, ""),
                hits = o.hits,
                p = num(Some(o.existence_probability), 2, ""),
            );
        }
        out.push_str("</tbody>\n</table>\n");
    }
    out.push_str("</section>\n");
}

fn events(out: &mut String, r: &Report) {
    let e = &r.events;
    let _ = writeln!(
        out,
        "<section id=\"events\">\n<h2>Events</h2>\n<p>{} events{}.</p>",
        e.lines.len(),
        e.note
            .as_deref()
            .map_or(String::new(), |n| format!(" ({})", esc(n)))
    );
    if e.lines.is_empty() {
        out.push_str("</section>\n");
        return;
    }
    out.push_str(
        "<table class=\"events\">\n<thead><tr><th class=\"n\">time</th><th>what</th>\
         <th>event</th></tr></thead>\n<tbody>\n",
    );
    for line in &e.lines {
        let kind = serde_json::to_value(line.kind)
            .ok()
            .and_then(|v| v.as_str().map(|s| s.replace('_', " ")))
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "<tr><td class=\"n\">{}</td><td class=\"kind\">{}</td><td>{}</td></tr>",
            clock(line.t),
            esc(&kind),
            esc(&line.message)
        );
    }
    out.push_str("</tbody>\n</table>\n</section>\n");
}
