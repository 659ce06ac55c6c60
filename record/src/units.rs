//! Units of the acceleration channels in a file.

use std::fmt;
use std::str::FromStr;

use crate::error::{Location, RecordError};

/// Standard gravity, m/s² (the factor for `units = g`).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Units of the ABA columns in a file. Records in memory are always in m/s².
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Units {
    /// m/s² (the default).
    #[default]
    MetresPerSecondSquared,
    /// Multiples of standard gravity, 9.80665 m/s².
    G,
}

impl Units {
    /// Parses `m/s^2`, `m/s2`, `m/s²` or `g` (trimmed, ASCII case-insensitive).
    pub fn parse(text: &str) -> Option<Units> {
        let t = text.trim().to_ascii_lowercase();
        match t.as_str() {
            "m/s^2" | "m/s2" | "m/s²" => Some(Units::MetresPerSecondSquared),
            "g" => Some(Units::G),
            _ => None,
        }
    }

    /// The units as written in a file: `m/s^2` or `g`.
    pub fn as_str(self) -> &'static str {
        match self {
            Units::MetresPerSecondSquared => "m/s^2",
            Units::G => "g",
        }
    }

    /// Multiply a value in these units by this to get m/s².
    pub fn to_mps2(self) -> f64 {
        match self {
            Units::MetresPerSecondSquared => 1.0,
            Units::G => STANDARD_GRAVITY,
        }
    }
}

impl fmt::Display for Units {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Units {
    type Err = RecordError;

    /// As [`Units::parse`]; the error names `units` as its location.
    fn from_str(s: &str) -> Result<Units, RecordError> {
        Units::parse(s).ok_or_else(|| RecordError::Units {
            at: Location::file("units"),
            found: s.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_all_spellings() {
        for s in ["m/s^2", "m/s2", "m/s²", " M/S^2 "] {
            assert_eq!(Units::parse(s), Some(Units::MetresPerSecondSquared), "{s}");
        }
        assert_eq!(Units::parse("g"), Some(Units::G));
        assert_eq!(Units::parse("G"), Some(Units::G));
        assert_eq!(Units::parse("mg"), None);
        assert_eq!(Units::parse(""), None);
        assert!("km/h".parse::<Units>().is_err());
        assert_eq!("g".parse::<Units>().unwrap().to_mps2(), 9.80665);
    }

    #[test]
    fn display_parses_back() {
        for u in [Units::MetresPerSecondSquared, Units::G] {
            assert_eq!(Units::parse(&u.to_string()), Some(u));
        }
    }
}
