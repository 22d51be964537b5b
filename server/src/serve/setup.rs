//! A mission as a client asks for it (`POST /api/mission/start`), checked field by field.

use drivers::World;
use serde::Deserialize;

use super::error::ApiError;
use super::speed::{Speed, SpeedJson};
use crate::engine::{Strategy, Weights};
use crate::mission::MissionSpec;

/// The body of `POST /api/mission/start`; every field optional.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartRequest {
    pub world: Option<String>,
    pub strategy: Option<String>,
    pub lambda_obj: Option<f64>,
    pub lambda_map: Option<f64>,
    pub lambda_dist: Option<f64>,
    pub seed: Option<u64>,
    pub speed: Option<SpeedJson>,
}

/// The body of `PATCH /api/mission`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatchRequest {
    pub lambda_obj: Option<f64>,
    pub lambda_map: Option<f64>,
    pub lambda_dist: Option<f64>,
    pub speed: Option<SpeedJson>,
}

/// A checked mission to start.
#[derive(Debug, Clone)]
pub struct MissionSetup {
    pub spec: MissionSpec,
    pub speed: Speed,
}

/// Server-wide defaults a request falls back on.
#[derive(Debug, Clone)]
pub struct Defaults {
    pub world: String,
    pub speed: Speed,
}

pub fn world_names() -> &'static [&'static str] {
    World::builtin_names()
}

impl StartRequest {
    /// Only built-in worlds are accepted over the network: a path would let a client read the
    /// server's files.
    ///
    /// With a real robot (`robot`, its name), there is no world to choose and time is real.
    pub fn to_setup(
        &self,
        defaults: &Defaults,
        robot: Option<&str>,
    ) -> Result<MissionSetup, ApiError> {
        if let Some(name) = robot {
            if self.world.is_some() {
                return Err(ApiError::bad_request(format!(
                    "world: this server drives the real robot {name:?}; worlds are for the simulator"
                )));
            }
            if let Some(s) = &self.speed {
                let speed = s.to_speed().map_err(ApiError::bad_request)?;
                if speed != Speed::Factor(1.0) {
                    return Err(ApiError::bad_request(
                        "speed: a real robot runs in real time (1x only)",
                    ));
                }
            }
        }
        let world_name = self.world.clone().unwrap_or_else(|| defaults.world.clone());
        let world = match World::builtin(&world_name) {
            Some(Ok(w)) => w,
            Some(Err(e)) => return Err(ApiError::internal(e.to_string())),
            None => {
                return Err(ApiError::bad_request(format!(
                    "world: unknown world {world_name:?} (expected one of {})",
                    world_names().join(", ")
                )))
            }
        };
        let strategy_name = self.strategy.as_deref().unwrap_or("combined");
        let strategy = Strategy::parse(strategy_name).ok_or_else(|| {
            ApiError::bad_request(format!(
                "strategy: unknown strategy {strategy_name:?} (expected vision, frontier, combined, custom, nearest-frontier or explore-lite)"
            ))
        })?;
        let preset = strategy.weights();
        let overridden =
            self.lambda_obj.is_some() || self.lambda_map.is_some() || self.lambda_dist.is_some();
        if strategy.selection().is_baseline() && overridden {
            return Err(ApiError::bad_request(format!(
                "lambda_*: {} does not use the score's weights",
                strategy.name()
            )));
        }
        let weights = Weights {
            lambda_obj: self.lambda_obj.unwrap_or(preset.lambda_obj),
            lambda_map: self.lambda_map.unwrap_or(preset.lambda_map),
            lambda_dist: self.lambda_dist.unwrap_or(preset.lambda_dist),
        };
        weights.validate().map_err(ApiError::bad_request)?;
        let speed = match &self.speed {
            Some(s) => s.to_speed().map_err(ApiError::bad_request)?,
            None if robot.is_some() => Speed::Factor(1.0),
            None => defaults.speed,
        };
        // With a real robot the world stays unused: only the simulator reads it.
        let mut spec = MissionSpec::new(world, strategy, self.seed.unwrap_or(1));
        spec.weights = weights;
        if weights != preset {
            spec.strategy_name = Strategy::Custom.name().to_string();
        }
        // A served mission runs until the operator stops it.
        spec.max_sim_time_s = f64::MAX;
        Ok(MissionSetup { spec, speed })
    }
}

impl PatchRequest {
    pub fn weights(&self, current: Weights) -> Result<Option<Weights>, ApiError> {
        if self.lambda_obj.is_none() && self.lambda_map.is_none() && self.lambda_dist.is_none() {
            return Ok(None);
        }
        let w = Weights {
            lambda_obj: self.lambda_obj.unwrap_or(current.lambda_obj),
            lambda_map: self.lambda_map.unwrap_or(current.lambda_map),
            lambda_dist: self.lambda_dist.unwrap_or(current.lambda_dist),
        };
        w.validate().map_err(ApiError::bad_request)?;
        Ok(Some(w))
    }

    pub fn speed(&self) -> Result<Option<Speed>, ApiError> {
        self.speed
            .as_ref()
            .map(|s| s.to_speed().map_err(ApiError::bad_request))
            .transpose()
    }
}
