//! The rules a world must satisfy. Errors are reasons only; callers add the file name.

use super::error::num;
use super::limits::{
    MAX_COORD_M, MAX_EXTENT_M, MAX_NAME_CHARS, MAX_OBJECTS, MAX_OBJECT_RADIUS_M, MAX_ROOMS,
    MAX_ROOM_CORNERS, MAX_WALL_SEGMENTS, MAX_WALL_THICKNESS_M,
};
use super::{World, WorldObject, WorldRoom, ROBOT_RADIUS_M};
use crate::types::Pose2;

/// Resolution of the closure check for wall worlds: fine enough that a gap a robot could use
/// is never missed.
const CHECK_RESOLUTION_M: f64 = 0.05;

/// Finite and within [`MAX_COORD_M`] of the origin: checked before any geometry, so that no
/// later step sees a coordinate whose cell index could overflow.
fn finite(values: &[f64]) -> bool {
    values
        .iter()
        .all(|v| v.is_finite() && v.abs() <= MAX_COORD_M)
}

fn check_count(field: &str, count: usize, max: usize) -> Result<(), String> {
    if count > max {
        return Err(format!("{field}: {count} is more than the limit of {max}"));
    }
    Ok(())
}

/// `wall_thickness_m`: finite, in [0, [`MAX_WALL_THICKNESS_M`]].
pub(crate) fn check_wall_thickness(thickness_m: f64) -> Result<(), String> {
    if (0.0..=MAX_WALL_THICKNESS_M).contains(&thickness_m) {
        Ok(())
    } else {
        Err(format!(
            "wall_thickness_m: must be in [0, {MAX_WALL_THICKNESS_M}] m, got {}",
            num(thickness_m)
        ))
    }
}

/// A name or label: not blank, at most [`MAX_NAME_CHARS`] characters.
pub(crate) fn check_name(field: &str, name: &str) -> Result<(), String> {
    if name.trim().is_empty() {
        return Err(format!("{field}: must not be empty"));
    }
    let chars = name.chars().count();
    if chars > MAX_NAME_CHARS {
        return Err(format!(
            "{field}: {chars} characters, more than the limit of {MAX_NAME_CHARS}"
        ));
    }
    Ok(())
}

fn fmt_point(p: [f64; 2]) -> String {
    format!("[{}, {}]", num(p[0]), num(p[1]))
}

/// Per-field checks that need no geometry.
pub(crate) fn check_fields(
    walls: Option<&[Vec<[f64; 2]>]>,
    objects: &[WorldObject],
    rooms: &[WorldRoom],
    start: Option<[f64; 3]>,
) -> Result<(), String> {
    let walls_list = walls.unwrap_or_default();
    let segments: usize = walls_list.iter().map(|l| l.len().saturating_sub(1)).sum();
    check_count("walls (segments)", segments, MAX_WALL_SEGMENTS)?;
    check_count("objects", objects.len(), MAX_OBJECTS)?;
    check_count("rooms", rooms.len(), MAX_ROOMS)?;
    for (i, line) in walls.unwrap_or_default().iter().enumerate() {
        if line.len() < 2 {
            return Err(format!(
                "walls[{i}]: a polyline needs at least 2 points, got {}",
                line.len()
            ));
        }
        if let Some((j, p)) = line.iter().enumerate().find(|(_, p)| !finite(&p[..])) {
            return Err(format!(
                "walls[{i}][{j}]: coordinates must be finite and within {MAX_COORD_M} m of the origin, got {}",
                fmt_point(*p)
            ));
        }
    }
    for (i, o) in objects.iter().enumerate() {
        check_name(&format!("objects[{i}].label"), &o.label)?;
        if !finite(&[o.x, o.y]) {
            return Err(format!(
                "objects[{i}]: position must be finite and within {MAX_COORD_M} m of the origin, got {}",
                fmt_point([o.x, o.y])
            ));
        }
        if !(o.radius.is_finite() && o.radius > 0.0 && o.radius <= MAX_OBJECT_RADIUS_M) {
            return Err(format!(
                "objects[{i}].radius: must be positive and at most {MAX_OBJECT_RADIUS_M} m, got {}",
                num(o.radius)
            ));
        }
    }
    for (i, r) in rooms.iter().enumerate() {
        check_name(&format!("rooms[{i}].name"), &r.name)?;
        check_count(
            &format!("rooms[{i}].polygon (corners)"),
            r.polygon.len(),
            MAX_ROOM_CORNERS,
        )?;
        if r.polygon.len() < 3 {
            return Err(format!(
                "rooms[{i}].polygon: needs at least 3 points, got {}",
                r.polygon.len()
            ));
        }
        if let Some(p) = r.polygon.iter().find(|p| !finite(&p[..])) {
            return Err(format!(
                "rooms[{i}].polygon: coordinates must be finite and within {MAX_COORD_M} m of the origin, got {}",
                fmt_point(*p)
            ));
        }
    }
    if let Some(s) = start {
        check_start_finite(&Pose2::new(s[0], s[1], s[2]))?;
    }
    Ok(())
}

/// The start pose: finite, its position within [`MAX_COORD_M`] (a `--start` override is
/// checked here too, not only a file's).
pub(crate) fn check_start_finite(start: &Pose2) -> Result<(), String> {
    if finite(&[start.x, start.y]) && start.theta.is_finite() {
        Ok(())
    } else {
        Err(format!(
            "start: must be finite and within {MAX_COORD_M} m of the origin, got ({}, {}, {})",
            num(start.x),
            num(start.y),
            num(start.theta)
        ))
    }
}

/// The world's size: its walls (or map) and start within [`MAX_EXTENT_M`] each way, and
/// traced walls within [`MAX_WALL_SEGMENTS`]. Checked before any rasterising.
pub(crate) fn check_extent(world: &World) -> Result<(), String> {
    check_count("walls (segments)", world.walls.len(), MAX_WALL_SEGMENTS)?;
    let (mut min, mut max) = match &world.pixels {
        Some(p) => (
            p.origin_m,
            [
                p.origin_m[0] + p.width as f64 * p.resolution_m,
                p.origin_m[1] + p.height as f64 * p.resolution_m,
            ],
        ),
        None => world.bounds(),
    };
    for k in 0..2 {
        let s = [world.start.x, world.start.y][k];
        min[k] = min[k].min(s);
        max[k] = max[k].max(s);
    }
    let (w, h) = (max[0] - min[0], max[1] - min[1]);
    if !(w <= MAX_EXTENT_M && h <= MAX_EXTENT_M) {
        return Err(format!(
            "the world is {w:.1} x {h:.1} m, more than the limit of {MAX_EXTENT_M} m each way"
        ));
    }
    if !finite(&[min[0], min[1], max[0], max[1]]) {
        return Err(format!(
            "the world reaches beyond {MAX_COORD_M} m of the origin"
        ));
    }
    Ok(())
}

fn check_objects(world: &World) -> Result<(), String> {
    for (i, o) in world.objects.iter().enumerate() {
        let overlaps = match &world.pixels {
            Some(p) => p.clearance_m([o.x, o.y], o.radius) < o.radius,
            None => world.distance_to_walls([o.x, o.y]) < o.radius,
        };
        if overlaps {
            return Err(format!(
                "objects[{i}] ({}) at ({:.2}, {:.2}) with radius {} overlaps a wall",
                o.label, o.x, o.y, o.radius
            ));
        }
    }
    Ok(())
}

fn check_start_clearance(world: &World) -> Result<(), String> {
    let s = world.start;
    let at = format!("start ({:.2}, {:.2})", s.x, s.y);
    let d = world.distance_to_walls([s.x, s.y]);
    if d < 1e-9 {
        return Err(format!("{at} is inside a wall"));
    }
    if d < ROBOT_RADIUS_M {
        return Err(format!(
            "{at} is {d:.2} m from a wall, closer than the robot radius {ROBOT_RADIUS_M} m"
        ));
    }
    for (i, o) in world.objects.iter().enumerate() {
        let d = (o.x - s.x).hypot(o.y - s.y) - o.radius;
        if d < 0.0 {
            return Err(format!("{at} is inside objects[{i}] ({})", o.label));
        }
        if d < ROBOT_RADIUS_M {
            return Err(format!(
                "{at} is {d:.2} m from objects[{i}] ({}), closer than the robot radius {ROBOT_RADIUS_M} m",
                o.label
            ));
        }
    }
    Ok(())
}

/// Geometric checks on a built world: objects clear of walls, a safe start, closed free space.
pub(crate) fn check_world(world: &World) -> Result<(), String> {
    check_start_finite(&world.start)?;
    check_wall_thickness(world.wall_thickness_m)?;
    check_extent(world)?;
    check_objects(world)?;
    check_start_clearance(world)?;
    let res = world
        .pixels
        .as_ref()
        .map_or(CHECK_RESOLUTION_M, |p| p.resolution_m);
    let truth = world
        .try_truth_grid(res)
        .map_err(|e| e.reason().to_owned())?;
    let s = world.start;
    if !truth.is_closed() {
        return Err(format!(
            "start ({:.2}, {:.2}) is not enclosed by walls: the free space around it leaks out of the world (is the start outside the walls, or a wall open?)",
            s.x, s.y
        ));
    }
    if truth.free_count() == 0 {
        return Err(format!(
            "no free space around start ({:.2}, {:.2})",
            s.x, s.y
        ));
    }
    Ok(())
}
