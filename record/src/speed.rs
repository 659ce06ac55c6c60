//! The train speed of a record: from the options, else the header, else a column.

use crate::error::{Location, RecordError, short, speed_expected};
use crate::header::clean;
use crate::limits::{MAX_SPEED_KMH, SPEED_TOLERANCE};

/// A speed no train runs at: not above 0 km/h, above [`MAX_SPEED_KMH`], or not a number.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("{}, found {}", speed_expected(), short(*found_kmh))]
pub struct SpeedOutOfRange {
    /// The speed refused, km/h.
    pub found_kmh: f64,
}

/// Checks a train speed, km/h: above 0 and at most [`MAX_SPEED_KMH`] (600 km/h, above the
/// rail speed record). The reader checks every speed it uses with this (options, header,
/// column); a caller that takes a speed from a user (the CLI's `--speed`) checks it up front
/// with the same rule.
///
/// # Errors
/// [`SpeedOutOfRange`], saying what was expected.
pub fn check_speed_kmh(speed_kmh: f64) -> Result<f64, SpeedOutOfRange> {
    if speed_kmh > 0.0 && speed_kmh <= MAX_SPEED_KMH {
        Ok(speed_kmh)
    } else {
        Err(SpeedOutOfRange {
            found_kmh: speed_kmh,
        })
    }
}

/// Whether a column's speed `v` agrees with the metadata's `header` (km/h) within `tolerance`
/// of it: a whole column's mean within [`SPEED_TOLERANCE`], the spread a column may have about
/// its own mean; a streamed row, read before the mean is known, within twice that.
pub(crate) fn agrees(v: f64, header_kmh: f64, tolerance: f64) -> bool {
    (v - header_kmh).abs() <= tolerance * header_kmh
}

fn valid(speed_kmh: f64) -> bool {
    check_speed_kmh(speed_kmh).is_ok()
}

/// Checks a speed given in the options, km/h.
pub(crate) fn check_option(speed_kmh: Option<f64>, name: &str) -> Result<(), RecordError> {
    match speed_kmh {
        Some(v) if !valid(v) => Err(RecordError::Speed {
            at: Location::file(name),
            what: "speed from the options".into(),
            found: short(v),
        }),
        _ => Ok(()),
    }
}

/// A `speed_kmh` metadata value, km/h, checked as every speed the reader uses; `at` locates it
/// (its line in a file, the record of a Parquet row).
pub(crate) fn header_speed(text: &str, at: Location) -> Result<f64, RecordError> {
    match clean(text).parse::<f64>() {
        Ok(v) if valid(v) => Ok(v),
        _ => Err(RecordError::Speed {
            at,
            what: "metadata speed_kmh".into(),
            found: text.to_string(),
        }),
    }
}

/// The record's speed, km/h. `header` is the `speed_kmh` metadata value and its line;
/// `column` the `speed_kmh` column. Each source is checked only when it is the one used.
pub(crate) fn resolve_speed(
    option: Option<f64>,
    header: Option<(&str, usize)>,
    column: Option<&[f64]>,
    name: &str,
) -> Result<Option<f64>, RecordError> {
    check_option(option, name)?;
    if option.is_some() {
        return Ok(option);
    }
    if let Some((text, line)) = header {
        let speed = header_speed(text, Location::line(name, line))?;
        // A column beside it says the same (its mean), or the record says two things.
        if let Some(values) = column.filter(|v| !v.is_empty()) {
            let mean_kmh = values.iter().sum::<f64>() / values.len() as f64;
            if !agrees(mean_kmh, speed, SPEED_TOLERANCE) {
                return Err(RecordError::SpeedsDisagree { at: Location::file(name), header_kmh: speed, column_kmh: mean_kmh, what: "a mean of ", tolerance: SPEED_TOLERANCE });
            }
        }
        return Ok(Some(speed));
    }
    let Some(values) = column.filter(|v| !v.is_empty()) else {
        return Ok(None);
    };
    let mean_kmh = values.iter().sum::<f64>() / values.len() as f64;
    if !valid(mean_kmh) {
        return Err(RecordError::Speed {
            at: Location::file(name),
            what: "mean of column speed_kmh".into(),
            found: short(mean_kmh),
        });
    }
    let min_kmh = values.iter().copied().fold(f64::INFINITY, f64::min);
    let max_kmh = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if (max_kmh - mean_kmh).max(mean_kmh - min_kmh) > SPEED_TOLERANCE * mean_kmh {
        return Err(RecordError::SpeedVaries {
            at: Location::file(name),
            min_kmh,
            max_kmh,
            mean_kmh,
            tolerance: SPEED_TOLERANCE,
        });
    }
    Ok(Some(mean_kmh))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precedence_option_header_column() {
        let col = [60.0, 62.0];
        assert_eq!(
            resolve_speed(Some(80.0), Some(("67", 3)), Some(&col), "x").unwrap(),
            Some(80.0)
        );
        // A header and a column that disagree (61 against 67 km/h) are an error; within 5 %,
        // the header's.
        let e = resolve_speed(None, Some(("67", 3)), Some(&col), "x").unwrap_err().to_string();
        assert!(e.contains("reads a mean of 61 km/h where the metadata speed_kmh says 67 km/h"), "{e}");
        assert_eq!(
            resolve_speed(None, Some(("61", 3)), Some(&col), "x").unwrap(),
            Some(61.0)
        );
        assert_eq!(
            resolve_speed(None, None, Some(&col), "x").unwrap(),
            Some(61.0)
        );
        assert_eq!(resolve_speed(None, None, None, "x").unwrap(), None);
        // An option overrides a header that would not parse.
        assert_eq!(
            resolve_speed(Some(80.0), Some(("fast", 3)), None, "x").unwrap(),
            Some(80.0)
        );
    }

    #[test]
    fn rejects_bad_speeds() {
        for bad in [0.0, -5.0, f64::NAN, f64::INFINITY, 600.001, 1e308] {
            assert!(resolve_speed(Some(bad), None, None, "x").is_err(), "{bad}");
            assert!(check_speed_kmh(bad).is_err(), "{bad}");
        }
        assert_eq!(check_speed_kmh(600.0), Ok(600.0));
        assert_eq!(check_speed_kmh(1e-3), Ok(1e-3));
        for bad in ["0", "-3", "fast", "inf", "", "601", "1e308"] {
            let e = resolve_speed(None, Some((bad, 3)), None, "x").unwrap_err();
            assert!(e.to_string().starts_with("x:3: metadata speed_kmh"), "{e}");
        }
        assert!(matches!(
            resolve_speed(None, None, Some(&[100.0, 111.0]), "x"),
            Err(RecordError::SpeedVaries { .. })
        ));
        resolve_speed(None, None, Some(&[100.0, 109.0]), "x").unwrap();
        for bad in [[-1.0, -1.0], [700.0, 700.0], [1e308, 1e308]] {
            assert!(matches!(
                resolve_speed(None, None, Some(&bad), "x"),
                Err(RecordError::Speed { .. })
            ));
        }
    }
}

/// Checks a `wheel_load_kn` metadata value and its line, if the record has one: a number of kN
/// within [`crate::WHEEL_LOAD_RANGE_KN`] (the assessment reads it; the reader names its line).
pub(crate) fn check_wheel_load(header: Option<(&str, usize)>, name: &str) -> Result<(), RecordError> {
    match header {
        Some((text, line)) => check_wheel_load_at(text, Location::line(name, line)),
        None => Ok(()),
    }
}

/// Checks a `wheel_load_kn` metadata value as [`check_wheel_load`] does; `at` locates it.
pub(crate) fn check_wheel_load_at(text: &str, at: Location) -> Result<(), RecordError> {
    let (lo, hi) = crate::WHEEL_LOAD_RANGE_KN;
    match clean(text).parse::<f64>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(()),
        _ => Err(RecordError::WheelLoad { at, found: text.to_string() }),
    }
}
