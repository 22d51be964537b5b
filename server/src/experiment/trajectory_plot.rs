//! `trajectory-<world>-<strategy>-<planner>.png`, in the style of the paper's figures 2-4: the world's
//! walls, the robot's path, and the goals numbered in order, red where vision dominated their
//! choice and blue where the frontier did. Without a recorded path the goals are joined in
//! order from the start.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::plots::{Area, DrawResult, FRONTIER_COLOUR, VISION_COLOUR};
use super::record::{Dominant, Record};
use drivers::World;

/// The longer side of the world is this many pixels (at most [`MAX_PX_PER_M`] per metre).
const WORLD_PX: f64 = 800.0;
const MAX_PX_PER_M: f64 = 100.0;
const PAD_M: f64 = 0.5;
const X_LABELS_PX: u32 = 45;
const Y_LABELS_PX: u32 = 55;
const MARGIN_PX: u32 = 15;
const CAPTION_PX: u32 = 40;
const LEGEND_PX: u32 = 34;

const PATH_COLOUR: RGBColor = RGBColor(140, 140, 140);
const START_COLOUR: RGBColor = RGBColor(0, 150, 0);

/// The drawn extent of the world and its scale.
fn frame(world: &World) -> ([f64; 2], [f64; 2], f64) {
    let (min, max) = world.bounds();
    let min = [min[0] - PAD_M, min[1] - PAD_M];
    let max = [max[0] + PAD_M, max[1] + PAD_M];
    let px_per_m = (WORLD_PX / (max[0] - min[0]).max(max[1] - min[1])).min(MAX_PX_PER_M);
    (min, max, px_per_m)
}

/// Image size giving both axes the same scale.
pub fn size(world: &World) -> (u32, u32) {
    let (min, max, px_per_m) = frame(world);
    let side = |a: f64, b: f64| ((b - a) * px_per_m).round().max(200.0) as u32;
    (
        side(min[0], max[0]) + Y_LABELS_PX + 2 * MARGIN_PX,
        side(min[1], max[1]) + X_LABELS_PX + CAPTION_PX + 2 * MARGIN_PX + LEGEND_PX,
    )
}

pub fn draw(
    root: &Area<'_>,
    world: &World,
    result: &Record,
    path: Option<&[[f64; 2]]>,
) -> DrawResult {
    let (min, max, _) = frame(world);
    let (_, height) = root.dim_in_pixel();
    let (plot, legend) = root.split_vertically(height.saturating_sub(LEGEND_PX));
    let caption = format!(
        "{}: {} ({} planner), seed {} ({} goals, {:.0} m, {})",
        result.world,
        result.strategy,
        result.planner,
        result.seed,
        result.goals.len(),
        result.path_length_m,
        result.outcome.name()
    );
    let mut chart = ChartBuilder::on(&plot)
        .caption(caption, ("sans-serif", 18))
        .margin(MARGIN_PX)
        .x_label_area_size(X_LABELS_PX)
        .y_label_area_size(Y_LABELS_PX)
        .build_cartesian_2d(min[0]..max[0], min[1]..max[1])?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()?;
    chart.draw_series(
        world
            .walls
            .iter()
            .map(|[a, b]| PathElement::new([(a[0], a[1]), (b[0], b[1])], BLACK.stroke_width(2))),
    )?;
    let start = (world.start.x, world.start.y);
    let line: Vec<(f64, f64)> = match path {
        Some(points) => points.iter().map(|p| (p[0], p[1])).collect(),
        None => std::iter::once(start)
            .chain(result.goals.iter().map(|g| (g.pose.x, g.pose.y)))
            .collect(),
    };
    chart.draw_series(LineSeries::new(line, PATH_COLOUR.stroke_width(2)))?;
    chart.draw_series(result.goals.iter().enumerate().map(|(i, g)| {
        let colour = match g.dominant {
            Dominant::Vision => VISION_COLOUR,
            Dominant::Frontier => FRONTIER_COLOUR,
        };
        EmptyElement::at((g.pose.x, g.pose.y))
            + Circle::new((0, 0), 4, colour.filled())
            + Text::new((i + 1).to_string(), (5, -15), ("sans-serif", 11))
    }))?;
    chart.draw_series([TriangleMarker::new(start, 7, START_COLOUR.filled())])?;
    let path_label = if path.is_some() {
        "path"
    } else {
        "goals in order"
    };
    draw_legend(&legend, path_label)
}

enum Marker {
    Line,
    Dot(RGBColor),
    Triangle,
}

/// One row of markers and labels under the plot.
fn draw_legend(area: &Area<'_>, path_label: &str) -> DrawResult {
    let style =
        TextStyle::from(("sans-serif", 14).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let y = (LEGEND_PX / 2) as i32;
    let mut x = (Y_LABELS_PX + MARGIN_PX) as i32;
    let items = [
        (path_label, Marker::Line),
        ("vision-dominated goal", Marker::Dot(VISION_COLOUR)),
        ("frontier-dominated goal", Marker::Dot(FRONTIER_COLOUR)),
        ("start", Marker::Triangle),
    ];
    for (label, marker) in items {
        match marker {
            Marker::Line => area.draw(&PathElement::new(
                [(x - 8, y), (x + 8, y)],
                PATH_COLOUR.stroke_width(2),
            ))?,
            Marker::Dot(colour) => area.draw(&Circle::new((x, y), 4, colour.filled()))?,
            Marker::Triangle => {
                area.draw(&TriangleMarker::new((x, y), 6, START_COLOUR.filled()))?
            }
        }
        area.draw(&Text::new(label, (x + 14, y), style.clone()))?;
        let (width, _) = area.estimate_text_size(label, &style)?;
        x += 14 + width as i32 + 28;
    }
    Ok(())
}
