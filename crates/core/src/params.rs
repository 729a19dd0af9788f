//! Range checks of configuration values, with messages that start with the key's full path (the
//! configuration loader adds the file and line).

use std::ops::RangeInclusive;

/// `value` of `key` must be a number within `range`; `what` says what the range means.
pub fn check_range(
    key: &str,
    value: f64,
    range: RangeInclusive<f64>,
    what: &str,
) -> anyhow::Result<()> {
    if value.is_nan() || !range.contains(&value) {
        anyhow::bail!(
            "{key}: {value} is outside {}-{} ({what})",
            range.start(),
            range.end()
        );
    }
    Ok(())
}

/// `value` of `key` must be more than 0 and at most `max`.
pub fn check_positive(key: &str, value: f64, max: f64, what: &str) -> anyhow::Result<()> {
    if !(value > 0.0 && value <= max) {
        anyhow::bail!("{key}: {value} is not more than 0 and at most {max} ({what})");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_reject_nan_and_outside_values() {
        assert!(check_range("a.b", 1.0, 0.0..=2.0, "x").is_ok());
        for v in [f64::NAN, -0.1, 2.5, f64::INFINITY] {
            let e = check_range("a.b", v, 0.0..=2.0, "x")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("a.b: "), "{e}");
        }
        assert!(check_positive("k", 0.0, 1.0, "x").is_err());
        assert!(check_positive("k", f64::NAN, 1.0, "x").is_err());
        assert!(check_positive("k", 1.0, 1.0, "x").is_ok());
    }
}
