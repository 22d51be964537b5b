//! `mission-control generate-world`: an office-like building of a given floor area from a
//! seed, written as a world JSON file (the generator is `drivers::world::generate`).

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use drivers::world::generate::{self, GenerateError, MAX_AREA_M2, MIN_AREA_M2};

use super::UsageError;

#[derive(Debug, Args, Clone)]
pub struct GenerateWorldArgs {
    /// Floor area of the building, square metres (200 to 5000).
    #[arg(long, allow_negative_numbers = true)]
    pub area: f64,
    /// Seed of the building: the same area and seed give the same file, byte for byte.
    #[arg(long)]
    pub seed: u64,
    /// The world JSON file to write.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: &GenerateWorldArgs) -> anyhow::Result<()> {
    let generated = generate::generate(args.area, args.seed).map_err(|e| match e {
        GenerateError::Area(area) => anyhow::Error::new(UsageError(format!(
            "--area: must be a floor area from {MIN_AREA_M2} to {MAX_AREA_M2} m², got {area}"
        ))),
        other => anyhow::Error::new(other),
    })?;
    std::fs::write(&args.out, &generated.json)
        .with_context(|| format!("--out: writing {}", args.out.display()))?;
    let w = &generated.world;
    let (min, max) = w.bounds();
    println!(
        "{}: {} ({:.1} x {:.1} m, {:.0} m² free), {} rooms, {} objects, {} wall segments",
        args.out.display(),
        w.name,
        max[0] - min[0],
        max[1] - min[1],
        w.free_area_m2(0.05),
        w.rooms.len(),
        w.objects.len(),
        w.walls.len()
    );
    Ok(())
}
