//! Numbers in a record's fields, parsed from the bytes without the general path's steps where
//! a field is plainly a fixed-point number.
//!
//! The general path (`clean`, then `str::parse::<f64>`) trims Unicode white space and one pair
//! of quotes, and names what it refuses. Nearly every field a logger or the solver writes is a
//! fixed-point decimal (`-6.2090`, `44.69988281`), perhaps with spaces around it: for those
//! with at most 15 digits and 22 decimals, [`plain`] reads the digits as an integer m and
//! divides it by 10^d. Both are exact doubles (m < 2⁵³, 10^d ≤ 10²²), so the one rounding of
//! the division gives the correctly rounded value, the one `str::parse` gives, bit for bit
//! (Clinger's fast path, the first step of every correct parser). Every other field
//! (exponents, more digits, quotes, other white space, text, NaN, infinities) is left to the
//! general path and its messages. (fast-float2, tried first, cost the same as `str::parse`
//! here: the time is in the steps around the digits, not in the rounding.)

/// 10^d for d = 0..=22, each exact.
const POW10: [f64; 23] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22];
/// Most digits read as an exact integer: 10¹⁵ < 2⁵³.
const MAX_DIGITS: usize = 15;

/// A field that is plainly a fixed-point number (`[+-]digits[.digits]`, spaces or tabs around
/// it): its value and the power of ten of its last digit (`-6.2090` → -4, as
/// [`crate::rows::last_digit_power`] says); None for anything else.
pub(crate) fn plain(field: &[u8]) -> Option<(f64, i32)> {
    match leading(field)? {
        (v, power, end) if end == field.len() => Some((v, power)),
        _ => None,
    }
}

/// A row's fields (split at commas) when every one is plainly a number (see [`plain`]): their
/// values into `values`, and the last digit's power of field `power_of`; None otherwise
/// (`values` unfinished). One pass over the bytes, splitting and parsing together.
pub(crate) fn plain_row(text: &[u8], values: &mut Vec<f64>, power_of: usize) -> Option<i32> {
    values.clear();
    let mut power = 0;
    let mut at = 0;
    loop {
        let (v, p, end) = leading(&text[at..])?;
        if values.len() == power_of {
            power = p;
        }
        values.push(v);
        at += end;
        if at == text.len() {
            return Some(power);
        }
        at += 1; // the comma
    }
}

/// The plain number at the start of `text` up to a comma or the end: its value, its last
/// digit's power and where it ends (the comma's index, or the length); None when what comes
/// before the comma is not plainly a number.
#[inline(always)]
fn leading(text: &[u8]) -> Option<(f64, i32, usize)> {
    let is_space = |b: u8| b == b' ' || b == b'\t';
    let mut i = 0;
    while i < text.len() && is_space(text[i]) {
        i += 1;
    }
    let negative = text.get(i) == Some(&b'-');
    if matches!(text.get(i), Some(b'-' | b'+')) {
        i += 1;
    }
    // The integer digits, then after a point the decimals: each run a loop of its own, so a
    // digit costs one test.
    let mut mantissa: u64 = 0;
    let mut digits = |i: &mut usize| {
        let from = *i;
        while let Some(digit) = text.get(*i).map(|c| c.wrapping_sub(b'0')).filter(|&d| d < 10) {
            // Past MAX_DIGITS digits the wrapped mantissa is thrown away below.
            mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(digit));
            *i += 1;
        }
        *i - from
    };
    let whole = digits(&mut i);
    let decimals = if text.get(i) == Some(&b'.') {
        i += 1;
        digits(&mut i)
    } else {
        0
    };
    let count = whole + decimals;
    if count == 0 || count > MAX_DIGITS {
        return None;
    }
    while i < text.len() && is_space(text[i]) {
        i += 1;
    }
    if i < text.len() && text[i] != b',' {
        return None;
    }
    // Below 10¹⁵ the mantissa is an i64 (a signed conversion is one instruction, an unsigned
    // one several) and a double, exactly.
    let v = mantissa as i64 as f64 / POW10[decimals];
    Some((if negative { -v } else { v }, -(decimals as i32), i))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rows::last_digit_power;
    use proptest::prelude::*;

    /// The general path, as the readers run it: the value and the last digit's power.
    fn general(field: &str) -> Option<(u64, Option<i32>)> {
        let text = crate::header::clean(field);
        text.parse::<f64>().ok().filter(|v| v.is_finite()).map(|v| (v.to_bits(), last_digit_power(text)))
    }

    fn fast(field: &str) -> Option<(u64, Option<i32>)> {
        plain(field.as_bytes()).map(|(v, p)| (v.to_bits(), Some(p)))
    }

    #[test]
    fn plain_numbers_and_what_is_left_to_the_general_path() {
        for (field, value, power) in [("1.5", 1.5f64, -1), (" -2.25\t", -2.25, -2), ("+7", 7.0, 0), ("1.", 1.0, 0), (".5", 0.5, -1), ("-0", -0.0, 0), ("0.000503", 0.000503, -6), ("123456789012345", 123456789012345.0, 0)] {
            assert_eq!(plain(field.as_bytes()).map(|(v, p)| (v.to_bits(), p)), Some((value.to_bits(), power)), "{field}");
            assert_eq!(fast(field), general(field), "{field}");
        }
        for field in ["", " ", "\"1.5\"", "nan", "inf", "1e5", "1E+2", "1,5", "1.5x", "1.2.3", "--1", "+-1", "\u{a0}1", ".", "+", "-", "0x10", "1_0", "1234567890123456", "0.12345678901234567"] {
            assert!(plain(field.as_bytes()).is_none(), "{field}");
        }
    }

    #[test]
    fn rows_of_plain_numbers_split_and_parse_in_one_pass() {
        let mut values = Vec::new();
        assert_eq!(plain_row(b"0.5000, -1.25 ,+3,\t.5", &mut values, 0), Some(-4));
        assert_eq!(values.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), [0.5f64, -1.25, 3.0, 0.5].map(f64::to_bits));
        assert_eq!(plain_row(b"1,2.50", &mut values, 1), Some(-2));
        for text in [&b"1,,2"[..], b"1,2,", b"1,x", b"1,\"2\"", b"1 2,3", b"", b"1,2\r"] {
            assert_eq!(plain_row(text, &mut values, 0), None, "{}", String::from_utf8_lossy(text));
        }
    }

    proptest! {
        /// Rows of several fields, short and long (the digit loop crosses commas, points and
        /// signs): each field as the general path reads it.
        #[test]
        fn rows_agree_with_the_general_path_field_by_field(fields in proptest::collection::vec("[ +\\-]?[0-9]{0,11}[.]?[0-9]{0,11}[ ]?", 1..6)) {
            let text = fields.join(",");
            let mut values = Vec::new();
            let each: Option<Vec<(u64, Option<i32>)>> = fields.iter().map(|f| fast(f)).collect();
            match plain_row(text.as_bytes(), &mut values, 0) {
                Some(power) => {
                    let each = each.expect("every field plain when the row is");
                    prop_assert_eq!(values.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), each.iter().map(|e| e.0).collect::<Vec<_>>());
                    prop_assert_eq!(Some(power), each[0].1);
                    for f in &fields {
                        prop_assert_eq!(fast(f), general(f), "{:?}", f);
                    }
                }
                None => prop_assert!(each.is_none(), "{:?}", text),
            }
        }

        /// Whatever `plain` takes, the general path takes too, with the same bits and power.
        #[test]
        fn plain_agrees_with_the_general_path(field in "[ \t\"+\\-0-9.eEinfa]{0,24}") {
            if fast(&field).is_some() {
                prop_assert_eq!(fast(&field), general(&field), "{:?}", field);
            }
        }

        /// Fixed-point numbers as loggers print them: every one is plain, with the general
        /// path's bits.
        #[test]
        fn printed_numbers_read_as_the_general_path_reads_them(bits in any::<u64>(), decimals in 0usize..=12, sign in "[+]?") {
            let x = f64::from_bits(bits);
            prop_assume!(x.is_finite() && x.abs() < 1e3);
            let text = if x.is_sign_negative() { format!("{x:.decimals$}") } else { format!("{sign}{x:.decimals$}") };
            prop_assert!(fast(&text).is_some(), "{}", text);
            prop_assert_eq!(fast(&text), general(&text), "{}", text);
        }
    }
}
