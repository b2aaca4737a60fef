//! Value parsers for command lines: the `sped` command's and the
//! validation examples'. Each is a plain `fn(&str) -> Result<_, String>`,
//! the form clap's `value_parser = …` takes, so a bad value is refused
//! (clap: exit code 2) before any work, naming the flag's own value.

/// A finite number `> 0`.
pub fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("`{s}` is not a positive number")),
    }
}

/// A finite number `≥ 0`.
pub fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("`{s}` is not a number ≥ 0")),
    }
}

/// An impact speed in m/s: finite, `> 0` and at most 100 km/s (faster
/// than any impact in the solar system; at 1e300 m/s the placement of the
/// bodies by back-integration cannot even start).
pub fn impact_speed(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 && x <= 1e5 => Ok(x),
        _ => Err(format!("`{s}` is not an impact speed in m/s above 0 and at most 1e5")),
    }
}

/// An impact angle in degrees: finite, `0 ≤ θ < 90` (0 head-on, 90 a
/// graze that never touches).
pub fn impact_angle(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && (0.0..90.0).contains(&x) => Ok(x),
        _ => Err(format!("`{s}` is not an angle in degrees from 0 (head-on) up to 90")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parsers_refuse_what_no_run_can_use() {
        assert_eq!(positive("1.5"), Ok(1.5));
        assert_eq!(non_negative("0"), Ok(0.0));
        for bad in ["0", "-1", "nan", "inf", "abc", ""] {
            assert!(positive(bad).is_err(), "{bad}");
        }
        for bad in ["-1e-9", "NaN", "-inf", "x"] {
            assert!(non_negative(bad).is_err(), "{bad}");
        }
        assert_eq!(impact_angle("0"), Ok(0.0));
        assert_eq!(impact_angle("45"), Ok(45.0));
        for bad in ["90", "-5", "nan", "100"] {
            assert!(impact_angle(bad).is_err(), "{bad}");
        }
        assert_eq!(impact_speed("200"), Ok(200.0));
        for bad in ["0", "-200", "1e300", "1.5e5", "inf"] {
            assert!(impact_speed(bad).is_err(), "{bad}");
        }
    }
}
