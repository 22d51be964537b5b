//! The experiment's PNG figures, drawn with plotters into an RGB buffer and encoded with `png`.
//! Text uses DejaVu Sans, shipped in assets/fonts (no system font library needed).
//!
//! - `coverage-<world>.png`: laser and camera coverage against distance travelled, one line
//!   per strategy and planner (mean over its seeds, [`curves::mean`]; the paper's planner
//!   dashed).
//! - `trajectory-<world>-<strategy>-<planner>.png`: the first seed's path and goals over the
//!   world's walls ([`trajectory_plot`]).

use std::path::Path;
use std::sync::OnceLock;

use anyhow::Context;
use plotters::backend::BitMapBackend;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::curves::{self, MeanCurve};
use super::milestones::{CAMERA_LEVEL, LASER_LEVEL};
use super::record::Record;
use super::{file_safe, trajectory_plot, Plan, Run};

static FONT: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../assets/fonts/DejaVuSans.ttf"
));

pub const VISION_COLOUR: RGBColor = RGBColor(214, 39, 40);
pub const FRONTIER_COLOUR: RGBColor = RGBColor(31, 119, 180);

/// A strategy's line colour, the same in every figure.
pub fn strategy_colour(name: &str) -> RGBColor {
    match name {
        "vision" => VISION_COLOUR,
        "frontier" => FRONTIER_COLOUR,
        "combined" => RGBColor(44, 160, 44),
        "nearest-frontier" => RGBColor(255, 127, 14),
        "explore-lite" => RGBColor(148, 103, 189),
        _ => RGBColor(127, 127, 127),
    }
}

/// Writes every figure of the experiment into `dir`.
pub fn write_all(plan: &Plan, runs: &[Run], dir: &Path) -> anyhow::Result<()> {
    register_font()?;
    for world in &plan.worlds {
        let mut lines = Vec::new();
        let pairs = plan
            .strategies
            .iter()
            .flat_map(|s| plan.planners.iter().map(move |p| (s.name(), p.name())));
        for (strategy, planner) in pairs {
            let of_strategy: Vec<&Run> = runs
                .iter()
                .filter(|r| r.world == world.name && r.strategy == strategy && r.planner == planner)
                .collect();
            // The plan's first seed, or the first that did not fail.
            let Some((first, result)) = of_strategy
                .iter()
                .find_map(|r| r.result.as_deref().ok().map(|result| (*r, result)))
            else {
                continue;
            };
            let name = format!(
                "trajectory-{}-{strategy}-{planner}.png",
                file_safe(&world.name)
            );
            save_png(&dir.join(name), trajectory_plot::size(world), |root| {
                trajectory_plot::draw(root, world, result, first.trajectory.as_deref())
            })?;
            let ok: Vec<&Record> = of_strategy
                .iter()
                .filter_map(|r| r.result.as_deref().ok())
                .collect();
            lines.push(CoverageLine {
                strategy,
                planner,
                runs: ok.len(),
                curve: curves::mean(&ok),
            });
        }
        let name = format!("coverage-{}.png", file_safe(&world.name));
        save_png(&dir.join(name), (1200, 520), |root| {
            draw_coverage(root, &world.name, &lines)
        })?;
    }
    Ok(())
}

fn register_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    anyhow::ensure!(
        ok,
        "the plot font (assets/fonts/DejaVuSans.ttf) does not load"
    );
    Ok(())
}

pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
pub(super) type DrawResult =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

fn save_png(
    path: &Path,
    (width, height): (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> DrawResult,
) -> anyhow::Result<()> {
    let mut rgb = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        draw(&root)
            .and_then(|()| root.present())
            .map_err(|e| anyhow::anyhow!("drawing {}: {e}", path.display()))?;
    }
    let file =
        std::fs::File::create(path).with_context(|| format!("writing {}", path.display()))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder
        .write_header()
        .and_then(|mut w| w.write_image_data(&rgb))
        .with_context(|| format!("writing {}", path.display()))
}

/// Which coverage of a mean curve a panel shows.
type Coverage = fn(&MeanCurve) -> &[f64];

/// One line of a coverage figure: a strategy and planner's mean over its runs.
struct CoverageLine {
    strategy: &'static str,
    planner: &'static str,
    runs: usize,
    curve: MeanCurve,
}

fn draw_coverage(root: &Area<'_>, world: &str, lines: &[CoverageLine]) -> DrawResult {
    let root = root.titled(
        &format!("{world}: coverage against distance travelled (mean over seeds)"),
        ("sans-serif", 22),
    )?;
    let longest_m = lines
        .iter()
        .filter_map(|l| l.curve.distance_m.last().copied())
        .fold(1.0, f64::max);
    let panels = root.split_evenly((1, 2));
    let kinds: [(&str, f64, Coverage); 2] = [
        ("laser", LASER_LEVEL, |c| &c.laser),
        ("camera", CAMERA_LEVEL, |c| &c.camera),
    ];
    for (panel, (kind, level, values)) in panels.iter().zip(kinds) {
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{kind} coverage"), ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..longest_m * 1.02, 0.0..1.02)?;
        chart
            .configure_mesh()
            .x_desc("distance travelled (m)")
            .y_desc(format!("{kind} coverage"))
            .draw()?;
        let grey = RGBColor(150, 150, 150);
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, level), (longest_m * 1.02, level)],
                6,
                4,
                grey.stroke_width(1),
            ))?
            .label(format!("{:.0} %", 100.0 * level))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], grey));
        for line in lines {
            let colour = strategy_colour(line.strategy);
            let points: Vec<(f64, f64)> = line
                .curve
                .distance_m
                .iter()
                .copied()
                .zip(values(&line.curve).iter().copied())
                .collect();
            let label = format!("{} {} ({} runs)", line.strategy, line.planner, line.runs);
            // The paper's planner dashed, so that both planners of a strategy share its colour.
            let series = if line.planner == engine::Planner::Paper.name() {
                chart.draw_series(DashedLineSeries::new(points, 8, 5, colour.stroke_width(2)))?
            } else {
                chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))?
            };
            series.label(label).legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    Ok(())
}
