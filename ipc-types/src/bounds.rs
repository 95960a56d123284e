//! One validation helper for every numeric argument and configuration value.
//!
//! Every command-line flag of `vctp` and the daemons, and every number read from a
//! configuration file, goes through these checks at the boundary, so that no float
//! reaches [`Duration`], an allocation or a loop bound unchecked. The parsers plug
//! into clap (`#[arg(value_parser = bounds::bounded_f64(0.01, 1e4, "Hz"))]`: any
//! `Fn(&str) -> Result<T, String>` is a clap value parser) and their errors are in
//! words, e.g. `must be between 0.01 and 10000 Hz` (clap prefixes the flag and the
//! value). The ranges themselves are documented where each flag is declared and
//! in `docs/design.md §11.1`.

use std::fmt;
use std::time::Duration;

/// Longest accepted duration of any flag or setting, s (one day): long enough for
/// every real use, short enough that `Duration` arithmetic never overflows.
pub const MAX_DURATION_S: f64 = 86_400.0;

/// Smallest non-zero replay rate (a hundredth of recorded speed).
pub const MIN_REPLAY_RATE: f64 = 0.01;

/// Largest replay rate (10 000 × recorded speed; use 0 for "as fast as possible").
pub const MAX_REPLAY_RATE: f64 = 10_000.0;

/// Largest accepted coordinate magnitude of a pose, goal or map origin, m.
pub const MAX_COORD_M: f64 = 1.0e7;

/// Largest accepted magnitude of a heading given in degrees (two full turns).
pub const MAX_HEADING_DEG: f64 = 720.0;

/// A number outside its documented range (or not a number at all).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct BoundsError {
    /// What the value is (a flag such as `--rate` or a setting such as `w_a`).
    pub name: String,
    /// The value as given.
    pub value: String,
    /// Why it was refused, in words.
    pub reason: String,
}

impl fmt::Display for BoundsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}: {}", self.name, self.value, self.reason)
    }
}

/// A number for a message: plain for ordinary magnitudes, scientific (`1e308`)
/// for very large or very small ones, so that a hostile value does not print as
/// hundreds of digits.
pub fn num(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// The reason text of a range: `must be between {min} and {max} {unit}`.
pub fn range_reason(min: f64, max: f64, unit: &str) -> String {
    format!("must be between {min} and {max}{}", unit_suffix(unit))
}

/// Checks `min <= v <= max` (finite); the error names `name` and the range.
pub fn check_f64(name: &str, v: f64, min: f64, max: f64, unit: &str) -> Result<f64, BoundsError> {
    if v.is_finite() && v >= min && v <= max {
        Ok(v)
    } else {
        Err(BoundsError {
            name: name.to_string(),
            value: num(v),
            reason: range_reason(min, max, unit),
        })
    }
}

/// Parses a finite `f64` in `[min, max]`; the error says why, in words.
pub fn parse_f64_in(s: &str, min: f64, max: f64, unit: &str) -> Result<f64, String> {
    parse_number_in(s, "a number", min, max, unit)
}

/// [`parse_f64_in`] whose parse error says `` `s` is not {what} ``.
fn parse_number_in(s: &str, what: &str, min: f64, max: f64, unit: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not {what}"))?;
    if v.is_finite() && v >= min && v <= max {
        Ok(v)
    } else {
        Err(range_reason(min, max, unit))
    }
}

/// Parses an unsigned integer in `[min, max]`.
pub fn parse_u64_in(s: &str, min: u64, max: u64, unit: &str) -> Result<u64, String> {
    let v: u64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number (0, 1, 2, ...)"))?;
    if (min..=max).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "must be between {min} and {max}{}",
            unit_suffix(unit)
        ))
    }
}

/// A clap value parser for a finite `f64` in `[min, max]`.
pub fn bounded_f64(
    min: f64,
    max: f64,
    unit: &'static str,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |s| parse_f64_in(s, min, max, unit)
}

/// A clap value parser for a `u64` in `[min, max]`.
pub fn bounded_u64(
    min: u64,
    max: u64,
    unit: &'static str,
) -> impl Fn(&str) -> Result<u64, String> + Clone + Send + Sync + 'static {
    move |s| parse_u64_in(s, min, max, unit)
}

/// A clap value parser for a `u32` in `[min, max]`.
pub fn bounded_u32(
    min: u32,
    max: u32,
    unit: &'static str,
) -> impl Fn(&str) -> Result<u32, String> + Clone + Send + Sync + 'static {
    move |s| {
        let v = parse_u64_in(s, u64::from(min), u64::from(max), unit)?;
        u32::try_from(v).map_err(|_| range_reason(f64::from(min), f64::from(max), unit))
    }
}

/// A clap value parser for a `usize` in `[min, max]`.
pub fn bounded_usize(
    min: usize,
    max: usize,
    unit: &'static str,
) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync + 'static {
    move |s| {
        // usize is at least 32 and at most 64 bits on every supported target.
        let v = parse_u64_in(s, min as u64, max as u64, unit)?;
        usize::try_from(v).map_err(|_| range_reason(min as f64, max as f64, unit))
    }
}

/// Smallest accepted duration of a flag, s (1 ns: a budget that is exhausted at
/// once is a valid request; 1e-300 is not).
pub const MIN_DURATION_S: f64 = 1e-9;

/// A clap value parser for a duration in seconds: finite, at least
/// [`MIN_DURATION_S`] and at most `max_s` (at most [`MAX_DURATION_S`]). Returns the
/// seconds; convert with [`duration`].
pub fn duration_s(
    max_s: f64,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    let max_s = max_s.min(MAX_DURATION_S);
    move |s| parse_number_in(s, "a number of seconds", MIN_DURATION_S, max_s, "s")
}

/// A clap value parser for a replay rate: 0 (as fast as possible) or between
/// [`MIN_REPLAY_RATE`] and [`MAX_REPLAY_RATE`] × recorded speed.
pub fn replay_rate(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v == 0.0 || (v.is_finite() && (MIN_REPLAY_RATE..=MAX_REPLAY_RATE).contains(&v)) {
        Ok(v)
    } else {
        Err(format!(
            "must be 0 (as fast as possible) or between {MIN_REPLAY_RATE} and \
             {MAX_REPLAY_RATE} times the recorded speed"
        ))
    }
}

/// Converts seconds to a [`Duration`] without panicking: NaN, negative, infinite
/// or larger than [`MAX_DURATION_S`] values are refused with the name in words.
pub fn duration(name: &str, secs: f64) -> Result<Duration, BoundsError> {
    let s = check_f64(name, secs, 0.0, MAX_DURATION_S, "s")?;
    Ok(Duration::from_secs_f64(s))
}

/// Normalises an angle to (−π, π] rad. Non-finite input is returned unchanged
/// (callers refuse it separately).
pub fn normalize_angle_rad(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let two_pi = std::f64::consts::TAU;
    let mut r = a.rem_euclid(two_pi); // [0, 2π)
    if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

/// Checks a heading in degrees (|ψ| ≤ [`MAX_HEADING_DEG`]) and returns it in
/// radians normalised to (−π, π].
pub fn heading_deg_to_rad(name: &str, deg: f64) -> Result<f64, BoundsError> {
    let d = check_f64(name, deg, -MAX_HEADING_DEG, MAX_HEADING_DEG, "degrees")?;
    Ok(normalize_angle_rad(d.to_radians()))
}

/// Checks a coordinate (|v| ≤ [`MAX_COORD_M`]).
pub fn coord_m(name: &str, v: f64) -> Result<f64, BoundsError> {
    check_f64(name, v, -MAX_COORD_M, MAX_COORD_M, "m")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn ranges_are_refused_in_words() {
        let p = bounded_f64(0.01, 1e4, "Hz");
        assert_eq!(p("50"), Ok(50.0));
        for bad in [
            "0", "-1", "1e-300", "1e20", "NaN", "inf", "-inf", "text", "",
        ] {
            let e = p(bad).unwrap_err();
            assert!(!e.contains("..="), "{e}");
        }
        assert_eq!(
            p("1e-300").unwrap_err(),
            "must be between 0.01 and 10000 Hz"
        );
        assert!(p("abc").unwrap_err().contains("not a number"));
    }

    #[test]
    fn durations_never_panic() {
        let p = duration_s(3600.0);
        assert_eq!(p("45"), Ok(45.0));
        for bad in ["0", "-1", "1e-300", "1e20", "NaN", "inf", "x"] {
            assert!(p(bad).is_err(), "{bad}");
        }
        for bad in [f64::NAN, f64::INFINITY, -1.0, 1e20] {
            let e = duration("--timeout-s", bad).unwrap_err();
            assert!(e.to_string().starts_with("--timeout-s "), "{e}");
        }
        assert_eq!(duration("x", 1.5).ok(), Some(Duration::from_millis(1500)));
    }

    #[test]
    fn rates_allow_zero_only_as_fast() {
        assert_eq!(replay_rate("0"), Ok(0.0));
        assert_eq!(replay_rate("2"), Ok(2.0));
        for bad in ["-1", "1e-300", "1e20", "NaN", "inf", "x", "-0.5"] {
            assert!(replay_rate(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn integers_in_range() {
        let p = bounded_u64(1, 100, "");
        assert_eq!(p("7"), Ok(7));
        for bad in ["0", "-1", "101", "1e20", "NaN", "x", "1.5"] {
            assert!(p(bad).is_err(), "{bad}");
        }
        let q = bounded_usize(0, 10, "");
        assert_eq!(q("0"), Ok(0));
    }

    #[test]
    fn angles_normalise_to_half_open_interval() {
        assert!((normalize_angle_rad(PI) - PI).abs() < 1e-12);
        assert!((normalize_angle_rad(-PI) - PI).abs() < 1e-12);
        assert!((normalize_angle_rad(3.0 * PI) - PI).abs() < 1e-9);
        assert!(normalize_angle_rad(0.0).abs() < 1e-12);
        let r = normalize_angle_rad(-0.5);
        assert!((r + 0.5).abs() < 1e-12);
        assert!(heading_deg_to_rad("--start", 1e38).is_err());
        let h = heading_deg_to_rad("--start", 450.0).unwrap_or(f64::NAN);
        assert!((h - PI / 2.0).abs() < 1e-9);
    }
}
