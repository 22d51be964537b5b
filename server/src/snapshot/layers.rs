//! What a snapshot shows: a set of named layers (`?layers=occupancy,objects`).

use std::fmt;

/// One thing a snapshot can show.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layer {
    /// The laser occupancy grid: free, occupied, unknown.
    Occupancy,
    /// Floor the camera has seen, tinted.
    Viewmap,
    /// Free cells next to unknown ones.
    Frontiers,
    /// Room outlines, names and doors.
    Rooms,
    Trajectory,
    /// The path being followed.
    Path,
    /// The last decision's sampled candidates, coloured by the criterion that dominated.
    Candidates,
    /// Goals reached so far, coloured by the criterion that dominated (and improvement visits).
    Goals,
    Robot,
    /// Objects with their 95 % uncertainty ellipses.
    Objects,
    /// Object labels.
    Labels,
    Scale,
    Legend,
    /// The operator's keep-out zones (hatched red) and exploration boundary (dashed blue).
    Zones,
}

impl Layer {
    pub const ALL: [Layer; 14] = [
        Layer::Occupancy,
        Layer::Viewmap,
        Layer::Frontiers,
        Layer::Rooms,
        Layer::Trajectory,
        Layer::Path,
        Layer::Candidates,
        Layer::Goals,
        Layer::Robot,
        Layer::Objects,
        Layer::Labels,
        Layer::Scale,
        Layer::Legend,
        Layer::Zones,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Layer::Occupancy => "occupancy",
            Layer::Viewmap => "viewmap",
            Layer::Frontiers => "frontiers",
            Layer::Rooms => "rooms",
            Layer::Trajectory => "trajectory",
            Layer::Path => "path",
            Layer::Candidates => "candidates",
            Layer::Goals => "goals",
            Layer::Robot => "robot",
            Layer::Objects => "objects",
            Layer::Labels => "labels",
            Layer::Scale => "scale",
            Layer::Legend => "legend",
            Layer::Zones => "zones",
        }
    }
}

/// A set of layers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layers(u32);

impl Layers {
    pub const NONE: Layers = Layers(0);

    /// Everything but the rooms, whose outlines crowd a figure about exploration.
    pub fn default_set() -> Self {
        Layer::ALL
            .into_iter()
            .filter(|l| *l != Layer::Rooms)
            .fold(Self::NONE, Self::with)
    }

    pub fn all() -> Self {
        Layer::ALL.into_iter().fold(Self::NONE, Self::with)
    }

    pub fn with(self, layer: Layer) -> Self {
        Self(self.0 | 1 << layer as u32)
    }

    pub fn has(self, layer: Layer) -> bool {
        self.0 & (1 << layer as u32) != 0
    }

    /// Comma-separated layer names, or `default` or `all` (which may be combined:
    /// `default,rooms`).
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut set = Self::NONE;
        for name in text.split(',').map(str::trim) {
            set = match name {
                "all" => Self(set.0 | Self::all().0),
                "default" => Self(set.0 | Self::default_set().0),
                _ => match Layer::ALL.into_iter().find(|l| l.name() == name) {
                    Some(l) => set.with(l),
                    None => {
                        let names: Vec<_> = Layer::ALL.iter().map(|l| l.name()).collect();
                        return Err(format!(
                            "unknown layer '{name}' (expected {}, default or all, comma-separated)",
                            names.join(", ")
                        ));
                    }
                },
            };
        }
        Ok(set)
    }
}

impl fmt::Display for Layers {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<_> = Layer::ALL
            .into_iter()
            .filter(|l| self.has(*l))
            .map(Layer::name)
            .collect();
        write!(f, "{}", names.join(","))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_names_and_sets() {
        let l = Layers::parse("occupancy, objects").unwrap();
        assert!(l.has(Layer::Occupancy) && l.has(Layer::Objects) && !l.has(Layer::Robot));
        assert_eq!(Layers::parse("all").unwrap(), Layers::all());
        let d = Layers::parse("default,rooms").unwrap();
        assert_eq!(d, Layers::all());
        assert!(!Layers::default_set().has(Layer::Rooms));
        assert_eq!(
            Layers::parse(&Layers::all().to_string()).unwrap(),
            Layers::all()
        );
    }

    #[test]
    fn unknown_and_empty_names_are_errors() {
        let e = Layers::parse("occupancy,chairs").unwrap_err();
        assert!(e.contains("'chairs'") && e.contains("viewmap"), "{e}");
        assert!(Layers::parse("").unwrap_err().contains("''"));
        assert!(Layers::parse("objects,").is_err());
    }
}
