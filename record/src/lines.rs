//! The data rows of a record read as lines, without the CSV layer, while every line is
//! *plain*: no quote and no CR except one just before its LF. On such lines the CSV layer
//! (csv, set up as [`crate::read::rows_reader`] sets it up) splits exactly at the commas
//! ([`split`]) and skips empty lines and `#` lines; the first line that is not plain (a quoted
//! field may run over lines, a lone CR ends a record) is put back ([`Lines::put_back`]) and left
//! for the CSV layer, with everything after it ([`Lines::into_rest`]). A line is only checked
//! when one of its fields is not plainly a number (a line of numbers holds no quote or CR).
//!
//! Each row is named by its own file line, whatever blank, `#` or CRLF lines come before it,
//! as the CSV layer's rows are ([`crate::line_index`]).

use std::io::{self, BufRead, Read};

/// A data line as the splitter hands it out.
pub(crate) enum Line<'a> {
    /// A row: its bytes (without the line end) and its 1-based file line.
    Row { text: &'a [u8], line: usize },
    /// The end of the input.
    End,
}

/// Plain data lines from a byte source (see the module doc).
pub(crate) struct Lines<R> {
    source: R,
    /// Bytes read and not yet split: `buf[pos..]`.
    buf: Vec<u8>,
    pos: usize,
    /// 1-based file line of `buf[pos]`.
    line: usize,
    /// The source has ended.
    eof: bool,
    /// `(pos, line)` before the last row, for [`Lines::put_back`].
    before_row: (usize, usize),
}

impl<R: BufRead> Lines<R> {
    /// Lines from `source`, whose first byte is on file line `line`.
    pub fn new(source: R, line: usize) -> Lines<R> {
        Lines { source, buf: Vec::new(), pos: 0, line, eof: false, before_row: (0, line) }
    }

    /// The next row; skips what the CSV layer skips (empty lines, `#` lines).
    ///
    /// # Errors
    /// The source's own (bad text, I/O), as the CSV layer would pass them on.
    pub fn next_row(&mut self) -> io::Result<Line<'_>> {
        loop {
            let (end, next) = match memchr::memchr(b'\n', &self.buf[self.pos..]) {
                Some(i) => (self.pos + i, self.pos + i + 1),
                None if !self.eof => {
                    self.refill()?;
                    continue;
                }
                None if self.pos == self.buf.len() => return Ok(Line::End),
                None => (self.buf.len(), self.buf.len()),
            };
            let raw = &self.buf[self.pos..end];
            let body = raw.strip_suffix(b"\r").unwrap_or(raw);
            let start = self.pos;
            let line = self.line;
            self.pos = next;
            self.line += 1;
            if body.is_empty() || body[0] == b'#' {
                continue; // the CSV layer skips an empty line and reads a `#` line to its LF
            }
            self.before_row = (start, line);
            return Ok(Line::Row { text: &self.buf[start..start + body.len()], line });
        }
    }

    /// Takes the last row back (a line that is not plain): [`Lines::into_rest`] starts at it.
    pub fn put_back(&mut self) {
        (self.pos, self.line) = self.before_row;
    }

    /// Moves the unsplit bytes to the front and appends the source's next piece.
    fn refill(&mut self) -> io::Result<()> {
        self.buf.drain(..self.pos);
        self.pos = 0;
        let piece = self.source.fill_buf()?;
        if piece.is_empty() {
            self.eof = true;
            return Ok(());
        }
        let n = piece.len();
        self.buf.extend_from_slice(piece);
        self.source.consume(n);
        Ok(())
    }

    /// What is left for the CSV layer, from the start of the first line not split (the bytes not
    /// yet handed out, then the rest of the source), and the file line it starts on.
    pub fn into_rest(mut self) -> (io::Chain<io::Cursor<Vec<u8>>, R>, usize) {
        self.buf.drain(..self.pos);
        (io::Cursor::new(self.buf).chain(self.source), self.line)
    }
}

/// Splits a plain line's fields at its commas into `fields` (byte ranges); false (and
/// `fields` unfinished) when the line is not plain.
pub(crate) fn split(text: &[u8], fields: &mut Vec<(usize, usize)>) -> bool {
    fields.clear();
    let mut lo = 0;
    for (i, &b) in text.iter().enumerate() {
        match b {
            b',' => {
                fields.push((lo, i));
                lo = i + 1;
            }
            b'"' | b'\r' => return false,
            _ => {}
        }
    }
    fields.push((lo, text.len()));
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every row of `text` as (line, fields), until a line that is not plain (`None` last).
    fn rows(text: &str, step: usize) -> Vec<Option<(usize, Vec<String>)>> {
        let source = io::BufReader::with_capacity(step, text.as_bytes());
        let mut lines = Lines::new(source, 2);
        let mut fields = Vec::new();
        let mut out = Vec::new();
        loop {
            match lines.next_row().unwrap() {
                Line::Row { text, line } if split(text, &mut fields) => out.push(Some((line, fields.iter().map(|&(a, b)| String::from_utf8(text[a..b].to_vec()).unwrap()).collect()))),
                Line::Row { .. } => {
                    out.push(None);
                    return out;
                }
                Line::End => return out,
            }
        }
    }

    fn row(line: usize, fields: &[&str]) -> Option<(usize, Vec<String>)> {
        Some((line, fields.iter().map(|s| s.to_string()).collect()))
    }

    #[test]
    fn splits_at_commas_and_names_rows_by_their_own_line() {
        for step in [1, 3, 64] {
            let got = rows("1,2\n\n# c,\"\r\n 3 ,,x\r\n\r\n4\r\n   \n5,6", step);
            assert_eq!(got, [row(2, &["1", "2"]), row(5, &[" 3 ", "", "x"]), row(7, &["4"]), row(8, &["   "]), row(9, &["5", "6"])], "{step}");
            // A quote or a lone CR stops the split there; the CSV layer gets the rest.
            assert_eq!(rows("1,2\n\"3\",4\n", step), [row(2, &["1", "2"]), None]);
            assert_eq!(rows("1,2\n3\r4\n", step), [row(2, &["1", "2"]), None]);
        }
        let mut lines = Lines::new(&b"1,2\r\n\n#\n\"3\n\",4\n"[..], 2);
        assert!(matches!(lines.next_row().unwrap(), Line::Row { line: 2, .. }));
        // The quoted row is on file line 5, after a blank and a `#` line.
        assert!(matches!(lines.next_row().unwrap(), Line::Row { text: b"\"3", line: 5 }));
        lines.put_back();
        let (mut rest, line) = lines.into_rest();
        let mut s = String::new();
        rest.read_to_string(&mut s).unwrap();
        assert_eq!((s.as_str(), line), ("\"3\n\",4\n", 5));
    }
}
