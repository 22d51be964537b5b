//! A mission as a client asks for it (`POST /api/mission/start`), checked field by field.

use drivers::World;
use serde::Deserialize;

use super::error::ApiError;
use super::speed::{Speed, SpeedJson};
use crate::runner::MissionSpec;
use engine::{Strategy, Weights};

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
    /// The operator's zones (serve/zones.rs), in place of the world's.
    pub zones: Option<Vec<super::zones::ZoneJson>>,
    /// Drive home when the mission's work is done; default: the server's
    /// (`serve --no-return-home` turns it off).
    pub return_home: Option<bool>,
    /// Start on the map of a saved mission (`GET /api/saved`), not in an unknown building
    /// (serve/known_map.rs).
    pub known_map: Option<super::known_map::KnownMapRequest>,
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

/// The strategy of a start request that names none.
pub const DEFAULT_STRATEGY: Strategy = Strategy::Combined;

/// A checked mission to start.
#[derive(Debug, Clone)]
pub struct MissionSetup {
    pub spec: MissionSpec,
    pub speed: Speed,
    /// The saved mission (its folder in the state directory) this one continues, and saves
    /// into again; `None`: a new mission, saved into a folder of its own.
    pub continues: Option<String>,
}

/// Server-wide defaults a request falls back on.
#[derive(Debug, Clone)]
pub struct Defaults {
    pub world: String,
    pub speed: Speed,
    /// `serve --planner`: every mission's planner (the API does not choose it).
    pub planner: engine::Planner,
    /// `serve --no-return-home` makes it false: missions end where their work ends.
    pub return_home: bool,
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
        let strategy_name = self.strategy.as_deref().unwrap_or(DEFAULT_STRATEGY.name());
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
        spec.engine.planner = defaults.planner;
        if let Some(zones) = &self.zones {
            spec.zones = super::zones::to_zones(zones).map_err(ApiError::bad_request)?;
        }
        spec.engine.return_home = self.return_home.unwrap_or(defaults.return_home);
        Ok(MissionSetup {
            spec,
            speed,
            continues: None,
        })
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

/// Parses a JSON body; an empty one is the default request. Errors name the field.
pub fn parse_body<T: serde::de::DeserializeOwned + Default>(bytes: &[u8]) -> Result<T, ApiError> {
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Ok(T::default());
    }
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if matches!(path.as_str(), "" | "." | "?") {
            ApiError::bad_request(format!("request body: {inner}"))
        } else {
            ApiError::bad_request(format!("request body: {path}: {inner}"))
        }
    })?;
    de.end()
        .map_err(|e| ApiError::bad_request(format!("request body: {e}")))?;
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::serve::speed::{MAX_FACTOR, MIN_FACTOR};

    #[test]
    fn patch_speed_1e_minus_300_froze_the_mission() {
        // Accepted before: ten wall seconds per simulated second at 0.1x, 1e300 at 1e-300.
        let patch: PatchRequest = serde_json::from_str(r#"{"speed": 1e-300}"#).unwrap();
        let e = patch.speed().unwrap_err();
        assert!(
            e.message.starts_with("speed ") && e.message.contains("from 0.1 to 1000"),
            "{e}"
        );
        let start: StartRequest = serde_json::from_str(r#"{"speed": "0.01x"}"#).unwrap();
        let defaults = Defaults {
            world: world_names()[0].to_string(),
            speed: Speed::Factor(1.0),
            planner: engine::Planner::Paper,
            return_home: true,
        };
        assert!(start.to_setup(&defaults, None).is_err());
        for ok in ["0.1", "\"0.1x\"", "1000", "\"max\""] {
            let patch: PatchRequest =
                serde_json::from_str(&format!(r#"{{"speed": {ok}}}"#)).unwrap();
            assert!(patch.speed().is_ok(), "{ok}");
        }
        assert_eq!((MIN_FACTOR, MAX_FACTOR), (0.1, 1000.0));
    }
}

#[cfg(test)]
mod fuzz_tests {
    use drivers::test_support::fuzz;
    use proptest::prelude::*;
    use serde_json::{json, Value};

    use super::{world_names, Defaults, PatchRequest, Speed, StartRequest};
    use crate::serve::speed::{MAX_FACTOR, MIN_FACTOR};

    /// What a client may put in a field: right and wrong types, extremes, NaN-like text.
    fn arb_value() -> impl Strategy<Value = Value> {
        prop_oneof![
            Just(Value::Null),
            Just(json!(true)),
            Just(json!(0)),
            Just(json!(-1)),
            Just(json!(1e-300)),
            Just(json!(1e300)),
            Just(json!(f64::MAX)),
            Just(json!(u64::MAX)),
            Just(json!(0.1)),
            Just(json!(0.09999)),
            Just(json!(1000)),
            Just(json!(1000.0001)),
            Just(json!("max")),
            Just(json!("MAX")),
            Just(json!("10x")),
            Just(json!("1e-300x")),
            Just(json!("NaN")),
            Just(json!("inf")),
            Just(json!("-0x")),
            Just(json!(" 2.5 ")),
            Just(json!("office")),
            Just(json!("../../etc/passwd")),
            Just(json!("combined")),
            Just(json!("nearest-frontier")),
            Just(json!([])),
            Just(json!({})),
            (0.0f64..200.0).prop_map(|x| json!(x)),
            any::<f64>().prop_map(|x| json!(x)),
            "[a-z0-9.x-]{0,8}".prop_map(Value::String),
        ]
    }

    /// A body as a client sends it: known fields and unknown ones, any values.
    fn arb_body() -> impl Strategy<Value = String> {
        let key = prop_oneof![
            Just("world"),
            Just("strategy"),
            Just("lambda_obj"),
            Just("lambda_map"),
            Just("lambda_dist"),
            Just("seed"),
            Just("speed"),
            Just("Speed"),
            Just("extra"),
        ];
        let object = proptest::collection::vec((key, arb_value()), 0..6).prop_map(|fields| {
            Value::Object(fields.into_iter().map(|(k, v)| (k.to_owned(), v)).collect()).to_string()
        });
        prop_oneof![
            8 => object,
            // Raw text: not JSON, truncated, nested, another type.
            1 => any::<String>(),
            1 => (1usize..300).prop_map(|n| "{\"speed\":".repeat(n) + "1" + &"}".repeat(n)),
            1 => Just("[1, 2]".to_string()),
        ]
    }

    /// What the handlers do with a body; a refusal names the body.
    fn body<T: serde::de::DeserializeOwned + Default>(text: &str) -> Result<T, String> {
        super::parse_body(text.as_bytes()).map_err(|e| {
            assert!(e.message.starts_with("request body"), "{}", e.message);
            e.message
        })
    }

    fn check_speed(s: Speed) -> Result<(), TestCaseError> {
        if let Speed::Factor(f) = s {
            prop_assert!(
                (MIN_FACTOR..=MAX_FACTOR).contains(&f),
                "speed {} accepted",
                f
            );
        }
        Ok(())
    }

    fn check_weights(w: engine::Weights) -> Result<(), TestCaseError> {
        for v in [w.lambda_obj, w.lambda_map, w.lambda_dist] {
            prop_assert!(v.is_finite() && v >= 0.0);
        }
        Ok(())
    }

    /// A refusal names the field (or the rule across the weights) it is about.
    fn check_named(message: &str) -> Result<(), TestCaseError> {
        let fields = ["world", "strategy", "lambda_", "speed"];
        prop_assert!(fields.iter().any(|f| message.starts_with(f)), "{}", message);
        Ok(())
    }

    proptest! {
        #![proptest_config(fuzz::config())]

        #[test]
        fn fuzz_start_request_bodies(text in arb_body(), real in any::<bool>()) {
            fuzz::within("start request", move || -> Result<(), TestCaseError> {
                let Ok(request) = body::<StartRequest>(&text) else {
                    return Ok(());
                };
                let defaults = Defaults {
                    world: world_names()[0].to_string(),
                    speed: Speed::Max,
                    planner: engine::Planner::Paper,
                    return_home: true,
                };
                match request.to_setup(&defaults, real.then_some("pioneer")) {
                    Ok(setup) => {
                        check_speed(setup.speed)?;
                        if real {
                            prop_assert_eq!(setup.speed, Speed::Factor(1.0));
                        }
                        check_weights(setup.spec.weights)?;
                    }
                    Err(e) => check_named(&e.message)?,
                }
                Ok(())
            })?;
        }

        #[test]
        fn fuzz_patch_request_bodies(text in arb_body()) {
            fuzz::within("patch request", move || -> Result<(), TestCaseError> {
                let Ok(request) = body::<PatchRequest>(&text) else {
                    return Ok(());
                };
                let current = engine::Strategy::Combined.weights();
                match request.weights(current) {
                    Ok(Some(w)) => check_weights(w)?,
                    Ok(None) => {}
                    Err(e) => check_named(&e.message)?,
                }
                match request.speed() {
                    Ok(Some(s)) => check_speed(s)?,
                    Ok(None) => prop_assert!(request.speed.is_none()),
                    Err(e) => check_named(&e.message)?,
                }
                Ok(())
            })?;
        }
    }
}
