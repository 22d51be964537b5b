//! How the report writes its numbers: fixed decimals, a dash for what is not known.

/// "—" for a figure that is not known.
pub const NONE: &str = "\u{2014}";

/// `x` with `decimals` decimals and `unit` ("12.3 m"); a dash for `None` or a non-finite
/// value.
pub fn num(x: Option<f64>, decimals: usize, unit: &str) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.decimals$}{unit}"),
        _ => NONE.to_string(),
    }
}

/// A share in [0, 1] as a percentage ("95.3 %").
pub fn pct(x: Option<f64>) -> String {
    num(x.map(|v| 100.0 * v), 1, "\u{202f}%")
}

/// Seconds as "1 h 02 min", "12 min 05 s" or "42.0 s".
pub fn duration(t_s: f64) -> String {
    if !t_s.is_finite() || t_s < 0.0 {
        return NONE.to_string();
    }
    if t_s < 60.0 {
        return format!("{t_s:.1} s");
    }
    let total = t_s.round() as u64;
    let (h, m, s) = (total / 3600, total / 60 % 60, total % 60);
    if h > 0 {
        format!("{h} h {m:02} min")
    } else {
        format!("{m} min {s:02} s")
    }
}

/// Mission time as "mm:ss" (or "h:mm:ss") for the events table.
pub fn clock(t_s: f64) -> String {
    if !t_s.is_finite() || t_s < 0.0 {
        return NONE.to_string();
    }
    let total = t_s.floor() as u64;
    let (h, m, s) = (total / 3600, total / 60 % 60, total % 60);
    if h > 0 {
        format!("{h}:{m:02}:{s:02}")
    } else {
        format!("{m:02}:{s:02}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_read_as_people_write_them() {
        assert_eq!(num(Some(12.345), 1, " m"), "12.3 m");
        assert_eq!(num(Some(f64::NAN), 1, " m"), NONE);
        assert_eq!(num(None, 1, " m"), NONE);
        assert_eq!(pct(Some(0.9532)), "95.3\u{202f}%");
        assert_eq!(duration(42.04), "42.0 s");
        assert_eq!(duration(725.0), "12 min 05 s");
        assert_eq!(duration(3725.0), "1 h 02 min");
        assert_eq!(clock(65.9), "01:05");
        assert_eq!(clock(3661.0), "1:01:01");
        assert_eq!(clock(-1.0), NONE);
    }
}
