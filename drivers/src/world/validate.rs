//! The rules a world must satisfy. Errors are reasons only; callers add the file name.

use super::geometry::distance_to_segments;
use super::{World, WorldObject, WorldRoom, ROBOT_RADIUS_M};
use crate::types::Pose2;

/// Resolution of the closure check for wall worlds: fine enough that a gap a robot could use
/// is never missed.
const CHECK_RESOLUTION_M: f64 = 0.05;

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

fn fmt_point(p: [f64; 2]) -> String {
    format!("[{}, {}]", p[0], p[1])
}

/// Per-field checks that need no geometry.
pub(crate) fn check_fields(
    walls: Option<&[Vec<[f64; 2]>]>,
    objects: &[WorldObject],
    rooms: &[WorldRoom],
    start: Option<[f64; 3]>,
) -> Result<(), String> {
    for (i, line) in walls.unwrap_or_default().iter().enumerate() {
        if line.len() < 2 {
            return Err(format!(
                "walls[{i}]: a polyline needs at least 2 points, got {}",
                line.len()
            ));
        }
        if let Some((j, p)) = line.iter().enumerate().find(|(_, p)| !finite(&p[..])) {
            return Err(format!(
                "walls[{i}][{j}]: coordinates must be finite, got {}",
                fmt_point(*p)
            ));
        }
    }
    for (i, o) in objects.iter().enumerate() {
        if o.label.trim().is_empty() {
            return Err(format!("objects[{i}].label: must not be empty"));
        }
        if !finite(&[o.x, o.y]) {
            return Err(format!(
                "objects[{i}]: position must be finite, got {}",
                fmt_point([o.x, o.y])
            ));
        }
        if !(o.radius.is_finite() && o.radius > 0.0) {
            return Err(format!(
                "objects[{i}].radius: must be positive, got {}",
                o.radius
            ));
        }
    }
    for (i, r) in rooms.iter().enumerate() {
        if r.name.trim().is_empty() {
            return Err(format!("rooms[{i}].name: must not be empty"));
        }
        if r.polygon.len() < 3 {
            return Err(format!(
                "rooms[{i}].polygon: needs at least 3 points, got {}",
                r.polygon.len()
            ));
        }
        if let Some(p) = r.polygon.iter().find(|p| !finite(&p[..])) {
            return Err(format!(
                "rooms[{i}].polygon: coordinates must be finite, got {}",
                fmt_point(*p)
            ));
        }
    }
    if let Some(s) = start.filter(|s| !finite(s)) {
        return Err(format!(
            "start: must be finite, got ({}, {}, {})",
            s[0], s[1], s[2]
        ));
    }
    Ok(())
}

pub(crate) fn check_start_finite(start: &Pose2) -> Result<(), String> {
    if start.is_finite() {
        Ok(())
    } else {
        Err(format!(
            "start: must be finite, got ({}, {}, {})",
            start.x, start.y, start.theta
        ))
    }
}

fn check_objects(world: &World) -> Result<(), String> {
    for (i, o) in world.objects.iter().enumerate() {
        let overlaps = match &world.pixels {
            Some(p) => p.clearance_m([o.x, o.y], o.radius) < o.radius,
            None => distance_to_segments([o.x, o.y], &world.walls) < o.radius,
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
    let d = distance_to_segments([s.x, s.y], &world.walls);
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
