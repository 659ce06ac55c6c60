//! Numbers in a record's fields, parsed from the bytes without the general path's steps where
//! a field is plainly a number.
//!
//! The general path (`clean`, then `str::parse::<f64>`) trims Unicode white space and one pair
//! of quotes, and names what it refuses. Most fields are a bare decimal number, perhaps with
//! spaces around it: for those [`plain`] gives the same value, bit for bit (both parsers round
//! correctly), from a faster parser, and leaves every other field (quotes, other white space,
//! text, NaN, an infinity or an overflow) to the general path and its messages.

/// A field that is plainly a finite number: its value and its text as the general path would
/// quote it (`clean`'s result); None for anything else.
pub(crate) fn plain(field: &[u8]) -> Option<(f64, &str)> {
    let text = trim_spaces(field);
    // Ends that are visible ASCII and not a quote: `clean` trims nothing more and strips no quotes.
    let (&first, &last) = (text.first()?, text.last()?);
    if !(plain_end(first) && plain_end(last)) {
        return None;
    }
    let v: f64 = fast_float2::parse(text).ok()?;
    if !v.is_finite() {
        return None;
    }
    // A number the parser took is ASCII.
    Some((v, std::str::from_utf8(text).ok()?))
}

fn plain_end(b: u8) -> bool {
    b.is_ascii_graphic() && b != b'"'
}

/// Spaces and tabs trimmed from both ends.
fn trim_spaces(field: &[u8]) -> &[u8] {
    let is_space = |b: &u8| *b == b' ' || *b == b'\t';
    let start = field.iter().position(|b| !is_space(b)).unwrap_or(field.len());
    let end = field.iter().rposition(|b| !is_space(b)).map_or(start, |i| i + 1);
    &field[start..end]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The general path, as the readers run it.
    fn general(field: &str) -> Option<f64> {
        crate::header::clean(field).parse::<f64>().ok().filter(|v| v.is_finite())
    }

    #[test]
    fn plain_numbers_and_what_is_left_to_the_general_path() {
        for (field, value) in [("1.5", 1.5f64), (" -2.25e-3\t", -2.25e-3), ("+7", 7.0), ("1.", 1.0), (".5", 0.5), ("1E+2", 100.0), ("-0", -0.0)] {
            let (v, text) = plain(field.as_bytes()).unwrap();
            assert_eq!(v.to_bits(), value.to_bits(), "{field}");
            assert_eq!(text, crate::header::clean(field), "{field}");
        }
        for field in ["", " ", "\"1.5\"", "nan", "NaN", "inf", "-infinity", "1e400", "1,5", "1.5x", "\u{a0}1", "1e", "e5", ".", "+", "0x10", "1_0", "１"] {
            assert!(plain(field.as_bytes()).is_none(), "{field}");
        }
    }

    proptest! {
        /// Whatever `plain` takes, the general path takes too, with the same bits and text.
        #[test]
        fn plain_agrees_with_the_general_path(field in "[ \t\"+\\-0-9.eEinfaINF]{0,14}") {
            if let Some((v, text)) = plain(field.as_bytes()) {
                let g = general(&field);
                prop_assert_eq!(g.map(f64::to_bits), Some(v.to_bits()), "{:?}", field);
                prop_assert_eq!(text, crate::header::clean(&field));
            }
        }

        /// Every finite double, printed the ways a logger prints it, reads back the same.
        #[test]
        fn printed_doubles_read_back_as_the_general_path_reads_them(bits in any::<u64>(), decimals in 0usize..12) {
            let x = f64::from_bits(bits);
            prop_assume!(x.is_finite());
            for text in [format!("{x}"), format!("{x:e}"), format!("{x:.decimals$}"), format!("{:.decimals$e}", x), format!("{:+.4}", x / 1e300)] {
                let (v, _) = plain(text.as_bytes()).expect("a plain number");
                prop_assert_eq!(Some(v.to_bits()), general(&text).map(f64::to_bits), "{}", text);
            }
        }
    }
}
