//! Developer tool: runs a mission and writes a picture of the engine's map at the end
//! (grid, view-map, frontiers, blacklist, goals, true trajectory, true walls).
//! `cargo run --release -p engine --example debug_map -- pacom combined 1 out.png`

use drivers::{Pose2, World};
use engine::decision::frontier::find_frontiers;
use engine::{GoalOutcome, Occupancy, Strategy};

mod support;
use support::sim_mission::SimMission;

/// The engine's layers at the end of the mission.
struct Snapshot {
    log_odds: Vec<f32>,
    seen: Vec<bool>,
    geometry: engine::map::geometry::GridGeometry,
    goals: Vec<engine::GoalRecord>,
    blacklist: Vec<engine::planning::blacklist::BlacklistedArea>,
    frontier: Vec<bool>,
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let world_name = args.get(1).map(String::as_str).unwrap_or("pacom");
    let strategy = Strategy::parse(args.get(2).map(String::as_str).unwrap_or("combined"))
        .unwrap_or(Strategy::Combined);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let out = args.get(4).cloned().unwrap_or_else(|| "debug.png".into());
    let world = World::resolve(world_name, None)?;
    let max_sim_time_s: f64 = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(3600.0);
    let mut mission = SimMission::new(world.clone(), strategy, seed)?;
    let mut trajectory: Vec<Pose2> = Vec::new();
    let mut collisions = 0;
    let mut history: Vec<(f64, Pose2, drivers::VelocityCommand)> = Vec::new();
    let mut goals_seen = 0;
    let verbose = std::env::var("VERBOSE").is_ok();
    let last = loop {
        mission.step(|_| {})?;
        let (sim, engine) = (&mission.sim, &mission.engine);
        let p = sim.true_pose();
        if verbose && engine.goals().len() != goals_seen {
            goals_seen = engine.goals().len();
            let g = &engine.goals()[goals_seen - 1];
            println!(
                "t={:.1} robot ({:.2}, {:.2}, {:.2}) new goal ({:.2}, {:.2}) travel {:.1} m, path {:?} m, stats {:?}",
                sim.time_s(), p.x, p.y, p.theta, g.candidate.pose.x, g.candidate.pose.y, g.candidate.travel_m,
                engine.current_path().map(|p| p.length_m()), engine.stats()
            );
        }
        history.push((sim.time_s(), p, sim.velocity()));
        if sim.collisions() > collisions {
            collisions = sim.collisions();
            let g = *engine.grid().geometry();
            for dy in -8..=8 {
                let row: String = (-8..=8)
                    .map(|dx| {
                        let c = g.cell_of(nalgebra::Point2::new(
                            p.x + dx as f64 * 0.05,
                            p.y + dy as f64 * 0.05,
                        ));
                        match engine.grid().state(c) {
                            Occupancy::Occupied => '#',
                            Occupancy::Free => '.',
                            Occupancy::Unknown => '?',
                        }
                    })
                    .collect();
                println!("   {row}");
            }
            for (t, q, v) in history.iter().rev().take(6).rev() {
                println!(
                    "   t={t:.2} pose ({:.3}, {:.3}, {:.3}) v {:.3} w {:.3}",
                    q.x, q.y, q.theta, v.linear_m_s, v.angular_rad_s
                );
            }
            println!(
                "collision at t={:.2} pose {:?} velocity {:?}",
                sim.time_s(),
                p,
                sim.velocity()
            );
        }
        if trajectory.last().is_none_or(|q| q.distance_to(&p) > 0.02) {
            trajectory.push(p);
        }
        let done = engine.outcome().is_some() || sim.time_s() + 0.06 >= max_sim_time_s;
        if done {
            let f = find_frontiers(engine.grid(), 1);
            let snapshot = Snapshot {
                log_odds: engine.grid().log_odds().to_vec(),
                seen: engine.view_map().layer().as_slice().to_vec(),
                geometry: *engine.grid().geometry(),
                goals: engine.goals().to_vec(),
                blacklist: engine.blacklist().areas().to_vec(),
                frontier: f.is_frontier,
            };
            println!(
                "{world_name} {} seed {seed}: {:?} after {:.1} s simulated, path {:.1} m, {} decisions, {} collisions",
                strategy.name(),
                engine.outcome(),
                sim.time_s(),
                sim.distance_travelled_m(),
                engine.stats().decisions,
                sim.collisions()
            );
            break snapshot;
        }
    };
    let Snapshot {
        log_odds,
        seen,
        geometry: g,
        goals,
        blacklist: black,
        frontier,
    } = last;
    let truth = world.truth_grid(g.resolution_m);
    let grid0 = engine::OccupancyGrid::new(Default::default());
    let (mut unknown, mut occupied, mut near_obj) = (0, 0, 0);
    for cell in truth.free_cells() {
        let st = g
            .index(cell)
            .map(|i| grid0.classify(log_odds[i]))
            .unwrap_or(Occupancy::Unknown);
        if st != Occupancy::Free {
            let c = g.center_of(cell);
            let o = world
                .objects
                .iter()
                .any(|o| ((c.x - o.x).powi(2) + (c.y - o.y).powi(2)).sqrt() < o.radius + 0.08);
            if o {
                near_obj += 1
            }
            if st == Occupancy::Unknown {
                unknown += 1
            } else {
                occupied += 1
            }
        }
    }
    println!(
        "truth free {} missed: unknown {unknown} occupied {occupied} (near objects {near_obj})",
        truth.free_count()
    );
    if std::env::var("CHECK_WALLS").is_ok() {
        let mut far = 0;
        let mut total = 0;
        for (i, &l) in log_odds.iter().enumerate() {
            if grid0.classify(l) != Occupancy::Occupied {
                continue;
            }
            total += 1;
            let c = g.center_of(g.cell_at(i));
            let d = world
                .walls
                .iter()
                .map(|w| seg_dist([c.x, c.y], w[0], w[1]))
                .fold(f64::INFINITY, f64::min);
            let d_obj = world
                .objects
                .iter()
                .map(|o| ((c.x - o.x).hypot(c.y - o.y) - o.radius).abs())
                .fold(f64::INFINITY, f64::min);
            if d.min(d_obj) > 0.1 {
                far += 1;
                if far <= 3 {
                    println!(
                        "occupied cell at ({:.2}, {:.2}) is {d:.2} m from the nearest wall",
                        c.x, c.y
                    );
                }
            }
        }
        println!("{far} of {total} occupied cells are more than 10 cm from any wall or object");
    }
    let scale = 3usize;
    let (w, h) = (g.width * scale, g.height * scale);
    let mut img = vec![0u8; w * h * 3];
    let put = |img: &mut Vec<u8>, x: i64, y: i64, c: [u8; 3]| {
        if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
            let row = h - 1 - y as usize;
            let i = (row * w + x as usize) * 3;
            img[i..i + 3].copy_from_slice(&c);
        }
    };
    let grid = engine::OccupancyGrid::new(Default::default());
    for i in 0..g.len() {
        let c = match grid.classify(log_odds[i]) {
            Occupancy::Unknown => [120, 120, 120],
            Occupancy::Occupied => [0, 0, 0],
            Occupancy::Free if frontier[i] => [0, 0, 255],
            Occupancy::Free if seen[i] => [200, 255, 200],
            Occupancy::Free => [255, 255, 255],
        };
        let (cx, cy) = (i % g.width, i / g.width);
        for dy in 0..scale {
            for dx in 0..scale {
                put(
                    &mut img,
                    (cx * scale + dx) as i64,
                    (cy * scale + dy) as i64,
                    c,
                );
            }
        }
    }
    let to_px = |x: f64, y: f64| -> (i64, i64) {
        (
            ((x / g.resolution_m - g.origin[0] as f64) * scale as f64) as i64,
            ((y / g.resolution_m - g.origin[1] as f64) * scale as f64) as i64,
        )
    };
    for seg in &world.walls {
        for k in 0..200 {
            let t = k as f64 / 199.0;
            let (x, y) = to_px(
                seg[0][0] + t * (seg[1][0] - seg[0][0]),
                seg[0][1] + t * (seg[1][1] - seg[0][1]),
            );
            put(&mut img, x, y, [255, 0, 0]);
        }
    }
    for p in &trajectory {
        let (x, y) = to_px(p.x, p.y);
        put(&mut img, x, y, [255, 140, 0]);
    }
    for b in &black {
        for k in 0..100 {
            let a = k as f64 / 100.0 * std::f64::consts::TAU;
            let (x, y) = to_px(b.x + b.radius_m * a.cos(), b.y + b.radius_m * a.sin());
            put(&mut img, x, y, [160, 0, 160]);
        }
    }
    for goal in &goals {
        let p = goal.candidate.pose;
        let c = match goal.outcome {
            GoalOutcome::Reached => [0, 160, 0],
            GoalOutcome::Abandoned => [255, 0, 255],
            _ => [255, 200, 0],
        };
        for k in 0..12 {
            let (x, y) = to_px(
                p.x + 0.02 * k as f64 * p.theta.cos(),
                p.y + 0.02 * k as f64 * p.theta.sin(),
            );
            for d in -1..=1 {
                put(&mut img, x + d, y, c);
                put(&mut img, x, y + d, c);
            }
        }
    }
    // CROP=x0,y0,x1,y1 (metres) keeps only that part of the picture.
    let (mut img, mut w, mut h) = (img, w, h);
    if let Ok(crop) = std::env::var("CROP") {
        let v: Vec<f64> = crop.split(',').filter_map(|t| t.parse().ok()).collect();
        if v.len() == 4 {
            let (x0, y0) = to_px(v[0], v[1]);
            let (x1, y1) = to_px(v[2], v[3]);
            let (x0, x1) = (
                x0.clamp(0, w as i64) as usize,
                x1.clamp(0, w as i64) as usize,
            );
            let (r0, r1) = (
                (h as i64 - y1).clamp(0, h as i64) as usize,
                (h as i64 - y0).clamp(0, h as i64) as usize,
            );
            let mut out = Vec::new();
            for row in r0..r1 {
                out.extend_from_slice(&img[(row * w + x0) * 3..(row * w + x1) * 3]);
            }
            (img, w, h) = (out, x1 - x0, r1 - r0);
        }
    }
    let file = std::fs::File::create(&out)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.write_header()?.write_image_data(&img)?;
    Ok(())
}

fn seg_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let l = abx * abx + aby * aby;
    let t = if l > 0.0 {
        (((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / l).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * abx).hypot(p[1] - a[1] - t * aby)
}
