//! The data rows: every field a finite number, every row as wide as the header.

use crate::error::{Location, RecordError};
use crate::header::{Columns, Role, clean, foreign_delimiter};
use crate::line_index::{LineIndex, last_byte_line, offset_in, row_line, text_line};

/// Maps row indexes to file lines without storing one line per row: only the rows where the
/// line numbering stops being consecutive (blank lines, comments, quoted line breaks).
#[derive(Debug, Default)]
pub(crate) struct LineMap {
    breaks: Vec<(usize, usize)>,
}

impl LineMap {
    fn push(&mut self, row: usize, line: usize) {
        match self.breaks.last() {
            Some(&(r, l)) if l + (row - r) == line => {}
            _ => self.breaks.push((row, line)),
        }
    }

    /// The 1-based file line of a row.
    pub fn line(&self, row: usize) -> Option<usize> {
        let i = self.breaks.partition_point(|&(r, _)| r <= row);
        i.checked_sub(1)
            .map(|i| self.breaks[i].1 + (row - self.breaks[i].0))
    }
}

/// The columns, parsed.
pub(crate) struct Table {
    pub columns: Vec<Vec<f64>>,
    pub lines: LineMap,
    /// The finest printed resolution of the time column, s (0 if unknown).
    pub time_resolution_s: f64,
}

impl Table {
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }
}

/// The power of ten of a number's last printed digit: `0.000503` → -6, `5.03e-4` → -6.
pub(crate) fn last_digit_power(text: &str) -> Option<i32> {
    let t = text.trim_start_matches(['+', '-']);
    let (mantissa, exponent) = match t.find(['e', 'E']) {
        Some(i) => (&t[..i], t[i + 1..].parse::<i32>().ok()?),
        None => (t, 0),
    };
    let decimals = mantissa.find('.').map_or(0, |i| mantissa.len() - i - 1);
    exponent.checked_sub(i32::try_from(decimals).ok()?)
}

/// Parses one field as a finite number.
fn number(field: &str, column: &str, at: impl FnOnce() -> Location) -> Result<f64, RecordError> {
    match field.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(RecordError::NonFinite {
            at: at(),
            column: column.to_string(),
            found: field.to_string(),
        }),
        Err(_) => Err(RecordError::NotANumber {
            at: at(),
            column: column.to_string(),
            found: field.to_string(),
        }),
    }
}

/// Reads every row after the header, each named by the line it starts on (and a bad field by
/// the line its text starts on); `read_error` turns an error of the byte source on a line into
/// the record's error.
pub(crate) fn read_rows<R: std::io::Read>(
    reader: &mut csv::Reader<LineIndex<R>>,
    cols: &Columns,
    name: &str,
    read_error: impl Fn(std::io::Error) -> RecordError,
) -> Result<Table, RecordError> {
    let width = cols.names.len();
    let time_col = cols.index_of(Role::Time);
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); width];
    let mut lines = LineMap::default();
    let mut finest_power: Option<i32> = None;
    let mut fields = csv::StringRecord::new();
    let mut row = 0;
    loop {
        match reader.read_record(&mut fields) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                let line = last_byte_line(reader);
                return Err(csv_error(e, name, line, &read_error));
            }
        }
        let line = row_line(reader, fields.as_byte_record());
        let at = || Location::line(name, line);
        if fields.len() == 1 && fields[0].trim().is_empty() {
            continue; // a line of spaces
        }
        if fields.len() != width {
            if fields.len() == 1
                && let Some(found) = foreign_delimiter(&fields[0])
            {
                return Err(RecordError::Delimiter {
                    at: at(),
                    found: found.to_string(),
                    detail: format!("the header has {width} columns, this row one"),
                });
            }
            return Err(RecordError::FieldCount {
                at: at(),
                expected: width,
                found: fields.len(),
            });
        }
        let bytes = fields.as_byte_record().as_slice();
        for (j, field) in fields.iter().enumerate() {
            let text = clean(field);
            // A quoted field may hold line breaks: its text is named by the line it starts on.
            let at = || {
                let start = fields.range(j).map_or(0, |r| r.start) + offset_in(field, text);
                Location::line(name, text_line(line, &bytes[..start]))
            };
            columns[j].push(number(text, &cols.names[j], at)?);
            if Some(j) == time_col
                && let Some(p) = last_digit_power(text)
            {
                finest_power = Some(finest_power.map_or(p, |q| q.min(p)));
            }
        }
        lines.push(row, line);
        row += 1;
    }
    let time_resolution_s = finest_power.map_or(0.0, |p| 10f64.powi(p));
    Ok(Table {
        columns,
        lines,
        time_resolution_s,
    })
}

/// An error of the CSV layer on a line: the byte source's own, else text it could not split.
pub(crate) fn csv_error(
    e: csv::Error,
    name: &str,
    line: usize,
    read_error: impl Fn(std::io::Error) -> RecordError,
) -> RecordError {
    let message = e.to_string();
    match e.into_kind() {
        csv::ErrorKind::Io(source) => read_error(source),
        _ => RecordError::Malformed {
            at: Location::line(name, line),
            message,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digit_powers() {
        assert_eq!(last_digit_power("0.000503"), Some(-6));
        assert_eq!(last_digit_power("-5.03e-4"), Some(-6));
        assert_eq!(last_digit_power("1.5E+2"), Some(1));
        assert_eq!(last_digit_power("12"), Some(0));
        assert_eq!(last_digit_power("1e99999999999"), None);
    }

    #[test]
    fn line_map_follows_breaks() {
        let mut m = LineMap::default();
        for (row, line) in [(0, 5), (1, 6), (2, 9), (3, 10), (4, 12)] {
            m.push(row, line);
        }
        assert_eq!(m.breaks.len(), 3);
        let got: Vec<_> = (0..5).map(|r| m.line(r)).collect();
        assert_eq!(got, [Some(5), Some(6), Some(9), Some(10), Some(12)]);
        assert_eq!(LineMap::default().line(0), None);
    }
}
