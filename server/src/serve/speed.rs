//! How fast simulated time runs against wall time.

use serde::{Deserialize, Serialize, Serializer};

/// The fastest real-time factor accepted; beyond it, `max` is the honest name.
pub const MAX_FACTOR: f64 = 1000.0;
/// The slowest: ten wall seconds per simulated second, slow enough to watch every step.
/// A smaller factor (`1e-300`) would leave the mission frozen with no way to tell.
pub const MIN_FACTOR: f64 = 0.1;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Speed {
    /// Simulated seconds per wall second.
    Factor(f64),
    /// As fast as the machine allows.
    Max,
}

impl Speed {
    /// `1x`, `10x`, `2.5`, `max`.
    pub fn parse(text: &str) -> Result<Speed, String> {
        let t = text.trim();
        if t.eq_ignore_ascii_case("max") {
            return Ok(Speed::Max);
        }
        let number = t.strip_suffix(['x', 'X']).unwrap_or(t);
        let factor: f64 = number.parse().map_err(|_| {
            format!("speed {text:?}: expected a factor such as 1x, 10x or 2.5, or max")
        })?;
        Self::factor(factor)
    }

    /// A factor from [`MIN_FACTOR`] to [`MAX_FACTOR`].
    pub fn factor(factor: f64) -> Result<Speed, String> {
        if (MIN_FACTOR..=MAX_FACTOR).contains(&factor) {
            Ok(Speed::Factor(factor))
        } else {
            Err(format!(
                "speed {factor}: must be a factor from {MIN_FACTOR} to {MAX_FACTOR}, or max"
            ))
        }
    }

    /// The factor, `None` for as fast as possible.
    pub fn as_factor(self) -> Option<f64> {
        match self {
            Speed::Factor(f) => Some(f),
            Speed::Max => None,
        }
    }
}

impl Serialize for Speed {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.as_factor().serialize(s)
    }
}

/// A speed in a JSON request: a number (factor) or a string (`10x`, `max`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum SpeedJson {
    Number(f64),
    Text(String),
}

impl SpeedJson {
    pub fn to_speed(&self) -> Result<Speed, String> {
        match self {
            SpeedJson::Number(f) => Speed::factor(*f),
            SpeedJson::Text(t) => Speed::parse(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speeds_parse_and_bad_ones_say_why() {
        assert_eq!(Speed::parse("1x"), Ok(Speed::Factor(1.0)));
        assert_eq!(Speed::parse("10X"), Ok(Speed::Factor(10.0)));
        assert_eq!(Speed::parse("2.5"), Ok(Speed::Factor(2.5)));
        assert_eq!(Speed::parse("MAX"), Ok(Speed::Max));
        assert!(Speed::parse("fast").unwrap_err().contains("fast"));
        assert!(Speed::parse("0x").is_err());
        assert!(Speed::parse("-1").is_err());
        assert!(Speed::parse("NaN").is_err());
        assert!(Speed::parse("1e9").is_err());
        assert_eq!(Speed::parse("0.1x"), Ok(Speed::Factor(MIN_FACTOR)));
        assert_eq!(Speed::parse("1000"), Ok(Speed::Factor(MAX_FACTOR)));
        assert!(Speed::parse("0.09x")
            .unwrap_err()
            .contains("from 0.1 to 1000"));
        assert_eq!(SpeedJson::Number(5.0).to_speed(), Ok(Speed::Factor(5.0)));
        assert_eq!(SpeedJson::Text("max".into()).to_speed(), Ok(Speed::Max));
    }
}
