//! clap value parsers for whole-number flags: a negative or fractional value gets a one-line
//! error naming the flag (clap adds it) and the accepted range, instead of clap's "unexpected
//! argument '-1'" or "invalid digit found in string".

/// A whole number from 0 to `u64::MAX`.
pub fn whole_u64(s: &str) -> Result<u64, String> {
    s.parse().map_err(|_| format!("expected a whole number from 0 to {}", u64::MAX))
}

/// A whole number from 0 to `usize::MAX`.
pub fn whole_usize(s: &str) -> Result<usize, String> {
    s.parse().map_err(|_| format!("expected a whole number from 0 to {}", usize::MAX))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_and_fractional_counts_name_the_range() {
        assert_eq!(whole_u64("7"), Ok(7));
        assert_eq!(whole_usize("0"), Ok(0));
        for bad in ["-1", "1.5", "", "1e3"] {
            assert!(whole_u64(bad).unwrap_err().contains("whole number from 0 to"), "{bad}");
            assert!(whole_usize(bad).is_err(), "{bad}");
        }
    }
}
