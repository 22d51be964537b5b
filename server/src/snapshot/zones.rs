//! The operator's zones in a snapshot: a keep-out as a red outline hatched at 45°, the
//! exploration boundary as a dashed blue outline. Only polylines: the renderer needs no
//! polygon fill for them.

use engine::map::zones::{Zone, ZoneKind};
use renderer::{LegendEntry, Polyline, Rgba, Scene};

pub const KEEP_OUT: Rgba = Rgba::rgb(215, 25, 25);
pub const BOUNDARY: Rgba = Rgba::rgb(20, 70, 190);
/// Hatch lines this far apart, metres.
const HATCH_SPACING_M: f64 = 0.25;
/// The boundary's dashes and gaps, metres.
const DASH_M: f64 = 0.3;
const GAP_M: f64 = 0.2;
/// Bounds the hatching of a huge polygon: a zone is at most 20 km across.
const MAX_HATCH_LINES: usize = 4096;

/// Draws `zones` into `s` (line widths from `unit`, the scene's text size) and adds their
/// legend entries to `legend`.
pub fn draw(s: &mut Scene, zones: &[Zone], unit: f32, legend: &mut Vec<LegendEntry>) {
    let width_px = (unit / 6.0).max(1.5);
    for z in zones {
        let mut ring = z.vertices_in_map.clone();
        if let Some(&first) = ring.first() {
            ring.push(first);
        }
        match z.kind {
            ZoneKind::KeepOut => {
                for segment in hatch(&z.vertices_in_map) {
                    s.polylines.push(Polyline {
                        points_m: segment.to_vec(),
                        colour: KEEP_OUT.with_alpha(170),
                        width_px: (unit / 10.0).max(1.0),
                    });
                }
                s.polylines.push(Polyline {
                    points_m: ring,
                    colour: KEEP_OUT,
                    width_px,
                });
            }
            ZoneKind::Boundary => {
                s.polylines
                    .extend(dashes(&ring).into_iter().map(|d| Polyline {
                        points_m: d.to_vec(),
                        colour: BOUNDARY,
                        width_px,
                    }));
            }
        }
    }
    for (kind, colour, text) in [
        (ZoneKind::KeepOut, KEEP_OUT, "keep-out zone"),
        (ZoneKind::Boundary, BOUNDARY, "exploration boundary"),
    ] {
        if zones.iter().any(|z| z.kind == kind) {
            legend.push(LegendEntry {
                colour,
                text: text.into(),
            });
        }
    }
}

/// The polygon's hatching: the parts of the lines x + y = c, `HATCH_SPACING_M` apart, inside
/// it (even-odd, as the engine decides inside).
pub fn hatch(polygon: &[[f64; 2]]) -> Vec<[[f64; 2]; 2]> {
    let n = polygon.len();
    if n < 3 {
        return Vec::new();
    }
    let sums = polygon.iter().map(|v| v[0] + v[1]);
    let (lo, hi) = sums.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
        (a.min(c), b.max(c))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let lines = (((hi - lo) / HATCH_SPACING_M).floor() as usize).min(MAX_HATCH_LINES);
    let mut out = Vec::new();
    let mut xs = Vec::new();
    for k in 0..lines {
        let c = lo + (k as f64 + 0.5) * HATCH_SPACING_M;
        xs.clear();
        for i in 0..n {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            let (sa, sb) = (a[0] + a[1] - c, b[0] + b[1] - c);
            if (sa > 0.0) != (sb > 0.0) {
                let t = sa / (sa - sb);
                xs.push(a[0] + t * (b[0] - a[0]));
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            out.push([[pair[0], c - pair[0]], [pair[1], c - pair[1]]]);
        }
    }
    out
}

/// The dashes along a polyline.
fn dashes(points: &[[f64; 2]]) -> Vec<[[f64; 2]; 2]> {
    let mut out = Vec::new();
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        if !(len.is_finite() && len > 0.0) {
            continue;
        }
        let at = |d: f64| {
            let t = (d / len).min(1.0);
            [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
        };
        let mut d = 0.0;
        while d < len && out.len() < MAX_HATCH_LINES {
            out.push([at(d), at(d + DASH_M)]);
            d += DASH_M + GAP_M;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_is_hatched_inside_and_outlined() {
        let square = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let lines = hatch(&square);
        assert_eq!(lines.len(), 8);
        for [p, q] in &lines {
            for v in [p, q] {
                assert!(
                    (-1e-9..=1.0 + 1e-9).contains(&v[0]) && (-1e-9..=1.0 + 1e-9).contains(&v[1]),
                    "{v:?}"
                );
            }
        }
        let mut scene = Scene::default();
        let mut legend = Vec::new();
        let zones = [
            Zone {
                id: 1,
                kind: ZoneKind::KeepOut,
                vertices_in_map: square.clone(),
            },
            Zone {
                id: 2,
                kind: ZoneKind::Boundary,
                vertices_in_map: square,
            },
        ];
        draw(&mut scene, &zones, 12.0, &mut legend);
        assert_eq!(legend.len(), 2);
        assert!(scene
            .polylines
            .iter()
            .any(|l| l.colour == KEEP_OUT && l.points_m.len() == 5));
        // 4 m of outline in 0.5 m steps: 8 dashes.
        assert_eq!(
            scene
                .polylines
                .iter()
                .filter(|l| l.colour == BOUNDARY)
                .count(),
            8
        );
        let mut none = Scene::default();
        draw(&mut none, &[], 12.0, &mut legend);
        assert!(none.polylines.is_empty());
    }
}
