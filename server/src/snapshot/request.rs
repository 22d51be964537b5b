//! A snapshot's parameters, from a query string (`width`, `height`, `layers`, `view`) or the
//! command line, checked with errors that name the parameter and the value.

use super::layers::Layers;

/// Largest side the server renders: 8192² RGBA is 256 MiB while it is encoded.
pub const MAX_SIDE_PX: u32 = 8192;
pub const DEFAULT_WIDTH_PX: u32 = 1024;

#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotRequest {
    pub width_px: u32,
    /// `None`: from the width and the shape of the explored area.
    pub height_px: Option<u32>,
    pub layers: Layers,
    /// A rectangle in metres, `[x_min, y_min]` and `[x_max, y_max]`; `None`: fit the map.
    pub view_m: Option<([f64; 2], [f64; 2])>,
}

impl Default for SnapshotRequest {
    fn default() -> Self {
        Self {
            width_px: DEFAULT_WIDTH_PX,
            height_px: None,
            layers: Layers::default_set(),
            view_m: None,
        }
    }
}

/// A side in pixels, 1 to [`MAX_SIDE_PX`].
pub fn parse_side(name: &str, value: &str) -> Result<u32, String> {
    match value.trim().parse::<u32>() {
        Ok(v) if (1..=MAX_SIDE_PX).contains(&v) => Ok(v),
        _ => Err(format!(
            "{name}: expected a whole number of pixels from 1 to {MAX_SIDE_PX}, got '{}'",
            shown(value)
        )),
    }
}

/// Most characters of a bad value an error repeats: a query string may be kilobytes.
const SHOWN_CHARS: usize = 64;

/// `value`, cut to [`SHOWN_CHARS`] with `...` when longer.
fn shown(value: &str) -> String {
    cut(value, SHOWN_CHARS)
}

/// `text`, cut to `max_chars` with `...` when longer.
fn cut(text: &str, max_chars: usize) -> String {
    let value = text;
    match value.char_indices().nth(max_chars) {
        Some((end, _)) => format!("{}...", &value[..end]),
        None => value.to_owned(),
    }
}

/// Farthest a view's corner may be from the origin: 1000 km, far beyond any building, and
/// small enough that every span (max - min) is finite. `-1e308,-1e308,1e308,1e308` had an
/// infinite span: zero pixels per metre, every point NaN.
pub const MAX_VIEW_M: f64 = 1e6;

/// `x_min,y_min,x_max,y_max` in metres, each within ±[`MAX_VIEW_M`].
pub fn parse_view(value: &str) -> Result<([f64; 2], [f64; 2]), String> {
    let err = || {
        format!(
            "view: expected x_min,y_min,x_max,y_max in metres within ±{MAX_VIEW_M} with min < max, got '{}'",
            shown(value)
        )
    };
    let v: Vec<f64> = value
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| err())?;
    match v[..] {
        [x0, y0, x1, y1] if v.iter().all(|c| c.abs() <= MAX_VIEW_M) && x0 < x1 && y0 < y1 => {
            Ok(([x0, y0], [x1, y1]))
        }
        _ => Err(err()),
    }
}

impl SnapshotRequest {
    /// From query parameters; an unknown parameter is an error (a typo would otherwise be
    /// silently ignored).
    pub fn from_query<'a>(
        pairs: impl IntoIterator<Item = (&'a str, &'a str)>,
    ) -> Result<Self, String> {
        let mut r = Self::default();
        for (key, value) in pairs {
            match key {
                "width" => r.width_px = parse_side("width", value)?,
                "height" => r.height_px = Some(parse_side("height", value)?),
                "layers" => {
                    // The error repeats the unknown name: cut, with the names expected.
                    r.layers =
                        Layers::parse(value).map_err(|e| format!("layers: {}", cut(&e, 320)))?
                }
                "view" => r.view_m = Some(parse_view(value)?),
                _ => {
                    return Err(format!(
                        "unknown parameter '{}' (expected width, height, layers, view)",
                        shown(key)
                    ))
                }
            }
        }
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(pairs: &[(&'static str, &'static str)]) -> Result<SnapshotRequest, String> {
        SnapshotRequest::from_query(pairs.iter().copied())
    }

    #[test]
    fn defaults_and_values() {
        assert_eq!(q(&[]).unwrap(), SnapshotRequest::default());
        let r = q(&[("width", "640"), ("height", "480"), ("view", "-1,-2,3,4.5")]).unwrap();
        assert_eq!((r.width_px, r.height_px), (640, Some(480)));
        assert_eq!(r.view_m, Some(([-1.0, -2.0], [3.0, 4.5])));
    }

    #[test]
    fn bad_values_name_the_parameter_and_the_value() {
        for (pairs, needle) in [
            (
                vec![("width", "0")],
                "width: expected a whole number of pixels from 1 to 8192, got '0'",
            ),
            (vec![("width", "8193")], "got '8193'"),
            (vec![("height", "abc")], "height: "),
            (vec![("width", "-5")], "got '-5'"),
            (vec![("width", "12.5")], "got '12.5'"),
            (vec![("layers", "walls")], "layers: unknown layer 'walls'"),
            (vec![("view", "0,0,1")], "view: "),
            (vec![("view", "2,0,1,1")], "min < max"),
            (vec![("view", "0,0,nan,1")], "view: "),
            (vec![("zoom", "2")], "unknown parameter 'zoom'"),
        ] {
            let e = SnapshotRequest::from_query(pairs.iter().copied()).unwrap_err();
            assert!(e.contains(needle), "{pairs:?}: {e}");
        }
    }

    #[test]
    fn view_of_plus_minus_1e308_gave_an_infinite_span() {
        let e = q(&[("view", "-1e308,-1e308,1e308,1e308")]).unwrap_err();
        assert!(
            e.starts_with("view: ") && e.contains("within ±1000000"),
            "{e}"
        );
        let ok = q(&[("view", "-1e6,-1e6,1e6,1e6")]).unwrap();
        assert_eq!(ok.view_m, Some(([-MAX_VIEW_M; 2], [MAX_VIEW_M; 2])));
    }

    #[test]
    fn long_bad_values_are_shown_cut() {
        let long = "9".repeat(5000);
        let e = SnapshotRequest::from_query([("width", long.as_str())]).unwrap_err();
        assert!(e.len() < 200 && e.contains("99..."), "{e}");
    }
}

#[cfg(test)]
mod fuzz_tests {
    use drivers::test_support::fuzz;
    use proptest::prelude::*;

    use super::*;

    /// Values for each parameter: good, bad, extreme, junk.
    fn arb_value() -> impl Strategy<Value = String> {
        let number = prop_oneof![
            Just("0".to_string()),
            Just("1".to_string()),
            Just("8192".to_string()),
            Just("8193".to_string()),
            Just("-1".to_string()),
            Just("1e308".to_string()),
            Just("-1e308".to_string()),
            Just("NaN".to_string()),
            Just("inf".to_string()),
            Just("4294967296".to_string()),
            Just(" 12 ".to_string()),
            Just("1e-320".to_string()),
            Just("1000000".to_string()),
            Just("1000000.1".to_string()),
            any::<f64>().prop_map(|x| x.to_string()),
            any::<u32>().prop_map(|x| x.to_string()),
        ];
        prop_oneof![
            3 => proptest::collection::vec(number, 0..6).prop_map(|v| v.join(",")),
            2 => proptest::collection::vec(
                prop_oneof![Just("grid"), Just("rooms"), Just("objects"), Just("all"), Just("walls"),
                    Just(""), Just("trajectory"), Just("GRID")], 0..5).prop_map(|v| v.join(",")),
            1 => any::<String>(),
            1 => (0usize..2000).prop_map(|n| "9".repeat(n)),
        ]
    }

    fn arb_key() -> impl Strategy<Value = String> {
        prop_oneof![
            4 => prop_oneof![Just("width"), Just("height"), Just("layers"), Just("view")].prop_map(str::to_owned),
            1 => prop_oneof![Just("Width"), Just(""), Just("token"), Just("zoom")].prop_map(str::to_owned),
            1 => any::<String>(),
        ]
    }

    proptest! {
        #![proptest_config(fuzz::config())]

        #[test]
        fn fuzz_snapshot_query(pairs in proptest::collection::vec((arb_key(), arb_value()), 0..6)) {
            fuzz::within("snapshot query", move || -> Result<(), TestCaseError> {
                match SnapshotRequest::from_query(pairs.iter().map(|(k, v)| (k.as_str(), v.as_str()))) {
                    Ok(r) => {
                        prop_assert!((1..=MAX_SIDE_PX).contains(&r.width_px));
                        prop_assert!(r.height_px.is_none_or(|h| (1..=MAX_SIDE_PX).contains(&h)));
                        if let Some((min, max)) = r.view_m {
                            for k in 0..2 {
                                let span = max[k] - min[k];
                                prop_assert!(span.is_finite() && span > 0.0);
                                prop_assert!(min[k].abs() <= MAX_VIEW_M && max[k].abs() <= MAX_VIEW_M);
                            }
                        }
                    }
                    Err(e) => {
                        // Names the parameter, and repeats at most a bounded part of the input.
                        let named = ["width: ", "height: ", "layers: ", "view: ", "unknown parameter '"]
                            .iter()
                            .any(|p| e.starts_with(p));
                        prop_assert!(named, "{}", e);
                        prop_assert!(e.chars().count() <= 400, "{} chars", e.chars().count());
                    }
                }
                Ok(())
            })?;
        }
    }
}
