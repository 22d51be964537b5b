//! What a replay compares at the end of a mission, besides every command: the engine's
//! figures and a digest of its final maps, as the `mission_end` metadata's strings.

use std::collections::BTreeMap;

use engine::Engine;

/// FNV-1a, 64 bits: stable across platforms and releases, unlike `std`'s hasher.
#[derive(Debug, Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
}

/// The grid's geometry and every cell's log-odds, bit for bit.
pub fn grid_digest(engine: &Engine) -> String {
    let grid = engine.grid();
    let g = grid.geometry();
    let mut h = Fnv::new();
    h.u64(g.resolution_m.to_bits());
    h.u64(g.origin[0] as u64);
    h.u64(g.origin[1] as u64);
    h.u64(g.width as u64);
    h.u64(g.height as u64);
    for v in grid.log_odds() {
        h.bytes(&v.to_bits().to_le_bytes());
    }
    format!("{:016x}", h.0)
}

/// The view-map's seen cells.
pub fn view_digest(engine: &Engine) -> String {
    let mut h = Fnv::new();
    for seen in engine.view_map().layer().as_slice() {
        h.bytes(&[u8::from(*seen)]);
    }
    format!("{:016x}", h.0)
}

/// The figures a replay must reproduce (the keys of `mission_end` it compares).
pub fn engine_figures(engine: &Engine) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    let stats = engine.stats();
    m.insert("engine.decisions".into(), stats.decisions.to_string());
    m.insert("engine.goals".into(), engine.goals().len().to_string());
    m.insert(
        "engine.tracks".into(),
        engine.objects().tracks().len().to_string(),
    );
    m.insert(
        "engine.outcome".into(),
        engine
            .outcome()
            .map_or_else(|| "none".into(), |o| format!("{o:?}")),
    );
    m.insert("engine.phase".into(), format!("{:?}", engine.phase()));
    let (seen, free) = engine.camera_coverage_counts();
    m.insert("engine.camera_seen_cells".into(), seen.to_string());
    m.insert("engine.known_free_cells".into(), free.to_string());
    m.insert("engine.grid_digest".into(), grid_digest(engine));
    m.insert("engine.view_digest".into(), view_digest(engine));
    if let Some(p) = engine.pose() {
        m.insert(
            "engine.final_pose".into(),
            format!("{:?},{:?},{:?}", p.x, p.y, p.theta),
        );
    }
    m
}
