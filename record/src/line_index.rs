//! File lines of the rows the CSV layer reads, counted from byte offsets.
//!
//! The CSV layer (csv) gives each row the position where it stood before the row: after skipped
//! blank or `#` lines, that is the line after the row before them (a bad value on line 6 after
//! a blank and a `#` line was named line 4). What it counts is right, where it puts a row is
//! not: the line count of a position is the number of LF bytes read before it (csv-core counts
//! every LF it reads, in comments and quoted fields too). So a row is named from where the CSV
//! layer stands *after* it: the line after its last LF, less the LFs that belong to the row
//! (its line end, and those inside its fields, which the fields keep). Whether the row ended at
//! an LF, at a lone CR (a CSV line end too) or at the end of the input is told by the
//! [`LineIndex`] its bytes pass through. Only where the CSV layer read more than one LF with a
//! row (skipped lines, a quoted line break) are its fields' bytes counted; an ordinary row costs
//! a few comparisons.

use std::collections::VecDeque;
use std::io::{self, Read};

/// The CSV layer's read buffer, bytes ([`crate::read::rows_reader`] sets it): it never holds
/// more than this many bytes that it has not parsed, so a row's last byte is at most this far
/// behind the bytes handed out.
pub(crate) const CSV_BUFFER_BYTES: usize = 8 * 1024;

/// A byte source that keeps what the CSV layer's positions do not tell: where the input ended
/// and where its lone CRs are (see the module doc).
pub(crate) struct LineIndex<R> {
    inner: R,
    /// 1-based file line of the first byte handed out.
    first_line: usize,
    /// Bytes handed out so far.
    handed_out: u64,
    /// Offsets of the CRs handed out that a question may still be about, in order. The text
    /// reader turns CRLF into LF, so these are lone CRs: rare.
    cr_offsets: VecDeque<u64>,
    /// The source has ended: a read gave no byte.
    ended: bool,
}

impl<R> LineIndex<R> {
    /// Indexes `inner`, whose first byte is on file line `first_line`.
    pub fn new(inner: R, first_line: usize) -> LineIndex<R> {
        LineIndex { inner, first_line, handed_out: 0, cr_offsets: VecDeque::new(), ended: false }
    }

    /// True when the bytes before `end` (a position the CSV layer reached at the end of a row)
    /// end in a line end of their own, an LF: not at the end of the input, not at a lone CR.
    /// Positions asked about never go back and are at most [`CSV_BUFFER_BYTES`] behind the
    /// bytes handed out.
    fn ends_in_lf(&mut self, end: u64) -> bool {
        if end == 0 || (self.ended && end == self.handed_out) {
            return false;
        }
        self.drop_crs_before(end - 1);
        self.cr_offsets.front() != Some(&(end - 1))
    }

    fn drop_crs_before(&mut self, offset: u64) {
        while self.cr_offsets.front().is_some_and(|&cr| cr < offset) {
            self.cr_offsets.pop_front();
        }
    }
}

impl<R: Read> Read for LineIndex<R> {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(out)?;
        if n == 0 && !out.is_empty() {
            self.ended = true;
        }
        let start = self.handed_out;
        self.cr_offsets.extend(memchr::memchr_iter(b'\r', &out[..n]).map(|i| start + i as u64));
        self.handed_out += n as u64;
        // No row's last byte is further back than the CSV layer's buffer (and one byte).
        self.drop_crs_before(self.handed_out.saturating_sub(CSV_BUFFER_BYTES as u64 + 1));
        Ok(n)
    }
}

/// The 1-based file line a row the CSV layer has just read (`fields`) starts on.
pub(crate) fn row_line<R: Read>(reader: &mut csv::Reader<LineIndex<R>>, fields: &csv::ByteRecord) -> usize {
    let (end, end_line) = (reader.position().byte(), reader.position().line());
    let read_lfs = end_line - fields.position().map_or(1, csv::Position::line);
    let index = reader.get_mut();
    let own_end = u64::from(index.ends_in_lf(end));
    // More LFs than the row's own line end: skipped lines, or line breaks inside its fields.
    let inner_lfs = if read_lfs > own_end { count_lf(fields.as_slice()) as u64 } else { 0 };
    file_line(index.first_line, end_line - own_end - inner_lfs)
}

/// The 1-based file line of the last byte the CSV layer has read (where it stopped on an error).
pub(crate) fn last_byte_line<R: Read>(reader: &mut csv::Reader<LineIndex<R>>) -> usize {
    let (end, end_line) = (reader.position().byte(), reader.position().line());
    let index = reader.get_mut();
    let own_end = u64::from(index.ends_in_lf(end));
    file_line(index.first_line, end_line - own_end)
}

/// The file line of the CSV layer's line `csv_line` (its first line is `first_line`).
fn file_line(first_line: usize, csv_line: u64) -> usize {
    first_line + usize::try_from(csv_line.saturating_sub(1)).unwrap_or(usize::MAX - first_line)
}

/// The line a field's text starts on: `row_line` is the line its row starts on, `before` the
/// row's field bytes before the text.
pub(crate) fn text_line(row_line: usize, before: &[u8]) -> usize {
    row_line + count_lf(before)
}

/// Where `part` (a slice of `whole`) starts in `whole`, bytes.
pub(crate) fn offset_in(whole: &str, part: &str) -> usize {
    (part.as_ptr() as usize).saturating_sub(whole.as_ptr() as usize).min(whole.len())
}

/// The LF bytes in `bytes`.
pub(crate) fn count_lf(bytes: &[u8]) -> usize {
    // memchr counts with vector instructions (the plain filter-count is a byte at a time).
    memchr::memchr_iter(b'\n', bytes).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every row's first line as the index names it.
    fn lines(text: &str) -> Vec<usize> {
        let mut reader = crate::read::rows_reader(text.as_bytes(), 1);
        let mut fields = csv::ByteRecord::new();
        let mut out = vec![];
        while reader.read_byte_record(&mut fields).unwrap() {
            out.push(row_line(&mut reader, &fields));
        }
        out
    }

    #[test]
    fn rows_after_blank_comment_and_quoted_lines_are_named_by_their_own_line() {
        assert_eq!(lines("a\n\n# c\nb\n"), [1, 4]);
        assert_eq!(lines("\n\n#x\n#\"y\n a\n\"b\nc\",d\ne"), [5, 6, 8]);
        // A lone CR ends a row too; the next row is on the same file line.
        assert_eq!(lines("a\rb\n\nc"), [1, 1, 3]);
        // A `#` inside a quoted field is no comment.
        assert_eq!(lines("\"a\n#b\"\nc\n"), [1, 3]);
    }

    #[test]
    fn long_comments_and_fields_and_many_lone_crs_keep_memory_bounded() {
        let comments = "# a note\r\n".repeat(100_000);
        let field = "\"".to_string() + &"x\r\n".repeat(100_000) + "\"";
        let crs = "0\r".repeat(100_000);
        let text = format!("a\n{comments}b\n{field},c\n{crs}d\n\"e\n");
        let mut reader = crate::read::rows_reader(text.as_bytes(), 1);
        let mut fields = csv::ByteRecord::new();
        let mut got = vec![];
        while reader.read_byte_record(&mut fields).unwrap() {
            got.push(row_line(&mut reader, &fields));
            assert!(reader.get_ref().cr_offsets.len() <= CSV_BUFFER_BYTES + 1);
        }
        // A line of lone-CR rows, then `d`; a quote left open runs to the end of the input.
        let mut expected = vec![1, 100_002, 100_003];
        expected.extend([200_004; 100_001]);
        expected.push(200_005);
        assert_eq!(got, expected);
    }

    #[test]
    fn rows_at_the_end_of_the_input_and_after_lone_crs() {
        assert_eq!(lines("a\n\nb"), [1, 3]);
        assert_eq!(lines("a\n\n\"b\n"), [1, 3]);
        assert_eq!(lines("\r\ra\r\r\nb\n"), [1, 2]);
        assert_eq!(lines("a"), [1]);
    }

    #[test]
    fn offsets_of_parts() {
        let s = "  \"x\" ";
        assert_eq!(offset_in(s, crate::header::clean(s)), 3);
        assert_eq!(text_line(7, b"a\n\nb"), 9);
    }
}
