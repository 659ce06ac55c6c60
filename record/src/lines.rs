//! The data rows of a record read as lines, without the CSV layer, while every line is
//! *plain*: no quote and no CR except one just before its LF. On such lines the CSV layer
//! (csv, set up as [`crate::read::rows_reader`] sets it up) splits exactly at the commas
//! ([`split`]), skips empty lines and `#` lines, and names each row's line as this module
//! does; the first line that is not plain (a quoted field may run over lines, a lone CR ends a
//! record) is put back ([`Lines::put_back`]) and left for the CSV layer, with everything after
//! it ([`Lines::into_rest`]). A line is only checked when one of its fields is not plainly a
//! number (a line of numbers holds no quote or CR).
//!
//! The line a row is named by is the CSV layer's: the line after the previous row's LF, so a
//! row after a CRLF row (whose LF the layer reads with the next row) or after skipped blank or
//! `#` lines is named by the earlier line, as the whole-file reader names it. (The readers hand
//! it text through [`crate::text::TextReader`], which turns CRLF into LF, so there only the
//! skipped lines' quirk remains.)

use std::io::{self, BufRead, Read};

/// A data line as the splitter hands it out.
pub(crate) enum Line<'a> {
    /// A row: its bytes (without the line end) and the line the CSV layer names it by.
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
    /// The line the CSV layer would name the next row by.
    csv_line: usize,
    /// Line ends the CSV layer has not read before `buf[pos]`: a CRLF row's LF, and those of
    /// the empty and `#` lines skipped since the last row.
    unread_lf: usize,
    /// The source has ended.
    eof: bool,
    /// `(pos, line, csv_line, unread_lf)` before the last row, for [`Lines::put_back`].
    before_row: (usize, usize, usize, usize),
}

impl<R: BufRead> Lines<R> {
    /// Lines from `source`, whose first byte is on file line `line`, after a header line that
    /// ended in CRLF or not.
    pub fn new(source: R, line: usize, header_crlf: bool) -> Lines<R> {
        let (csv_line, unread_lf) = if header_crlf { (line - 1, 1) } else { (line, 0) };
        Lines { source, buf: Vec::new(), pos: 0, line, csv_line, unread_lf, eof: false, before_row: (0, line, csv_line, unread_lf) }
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
            let (body, crlf) = match raw.split_last() {
                Some((b'\r', body)) => (body, true),
                _ => (raw, false),
            };
            if body.is_empty() || body[0] == b'#' {
                // The CSV layer skips an empty line and reads a `#` line to its LF.
                self.pos = next;
                self.line += 1;
                self.unread_lf += 1;
                continue;
            }
            self.before_row = (self.pos, self.line, self.csv_line, self.unread_lf);
            let line = self.csv_line;
            // The CSV layer reads a LF with its row, the LF of a CRLF with the next one.
            (self.csv_line, self.unread_lf) = if crlf { (self.line, 1) } else { (self.line + 1, 0) };
            let start = self.pos;
            self.pos = next;
            self.line += 1;
            return Ok(Line::Row { text: &self.buf[start..start + body.len()], line });
        }
    }

    /// Takes the last row back (a line that is not plain): [`Lines::into_rest`] starts at it.
    pub fn put_back(&mut self) {
        (self.pos, self.line, self.csv_line, self.unread_lf) = self.before_row;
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

    /// What is left for the CSV layer, from where it would stand after the last row: the line
    /// ends it has not read (each skipped line stands as its LF: the layer skips both alike),
    /// the bytes not yet handed out (from the line that was not plain) and the rest of the
    /// source; and the offset of its lines from the file's, so that it names every row as it
    /// would have read from the header on.
    pub fn into_rest(self) -> (io::Chain<io::Cursor<Vec<u8>>, R>, usize) {
        let mut rest = vec![b'\n'; self.unread_lf];
        rest.extend_from_slice(&self.buf[self.pos..]);
        (io::Cursor::new(rest).chain(self.source), self.csv_line - 1)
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
        let mut lines = Lines::new(source, 2, false);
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
    fn splits_at_commas_and_names_lines_as_the_csv_layer() {
        for step in [1, 3, 64] {
            let got = rows("1,2\n\n# c,\"\r\n 3 ,,x\r\n\r\n4\r\n   \n5,6", step);
            assert_eq!(got, [row(2, &["1", "2"]), row(3, &[" 3 ", "", "x"]), row(5, &["4"]), row(7, &["   "]), row(9, &["5", "6"])], "{step}");
            // A quote or a lone CR stops the split there; the CSV layer gets the rest.
            assert_eq!(rows("1,2\n\"3\",4\n", step), [row(2, &["1", "2"]), None]);
            assert_eq!(rows("1,2\n3\r4\n", step), [row(2, &["1", "2"]), None]);
        }
        let mut lines = Lines::new(&b"1,2\r\n\n#\n\"3\n\",4\n"[..], 2, false);
        assert!(matches!(lines.next_row().unwrap(), Line::Row { line: 2, .. }));
        // The quoted row (file line 5) is named after the CRLF row, as the CSV layer names it.
        assert!(matches!(lines.next_row().unwrap(), Line::Row { text: b"\"3", line: 2 }));
        lines.put_back();
        let (mut rest, offset) = lines.into_rest();
        let mut s = String::new();
        rest.read_to_string(&mut s).unwrap();
        assert_eq!((s.as_str(), offset), ("\n\n\n\"3\n\",4\n", 1));
    }
}
