//! File lines of the rows the CSV layer reads, counted from byte offsets.
//!
//! The CSV layer (csv) gives each row the position where it stood before the row: after skipped
//! blank or `#` lines, that is the line of the row before them (a bad value on line 6 after a
//! blank and a `#` line was named line 4). So the readers count lines themselves: the bytes the
//! CSV layer reads pass through a [`LineIndex`], which keeps the offsets of the line ends it
//! may still be asked about, and a row's line is the line of its last byte (the CSV layer's
//! position after the row) less the line breaks inside its fields (a quoted field may hold
//! some). Memory stays bounded: only the line ends in the last [`CSV_BUFFER_BYTES`] bytes
//! handed out, and those after the last row asked about, are kept.

use std::collections::VecDeque;
use std::io::{self, Read};

/// The CSV layer's read buffer, bytes ([`crate::read::rows_reader`] sets it): it never holds
/// more than this many bytes that it has not parsed, so a row's last byte is at most this far
/// behind the bytes handed out.
pub(crate) const CSV_BUFFER_BYTES: usize = 64 * 1024;

/// A byte source that counts the lines of what it hands out (see the module doc).
pub(crate) struct LineIndex<R> {
    inner: R,
    /// 1-based file line of the first byte handed out.
    first_line: usize,
    /// Bytes handed out so far.
    handed_out: u64,
    /// Offsets of the LFs handed out that a question may still be about, in order.
    lf_offsets: VecDeque<u64>,
    /// LFs handed out before the first kept one.
    lfs_dropped: usize,
}

impl<R> LineIndex<R> {
    /// Counts the lines of `inner`, whose first byte is on file line `first_line`.
    pub fn new(inner: R, first_line: usize) -> LineIndex<R> {
        LineIndex { inner, first_line, handed_out: 0, lf_offsets: VecDeque::new(), lfs_dropped: 0 }
    }

    /// The 1-based file line of the byte at `offset` (counted from the first byte handed out).
    /// Offsets asked about never go back, and are at most [`CSV_BUFFER_BYTES`] behind the bytes
    /// handed out: the line ends before `offset` are dropped.
    pub fn line_of(&mut self, offset: u64) -> usize {
        self.drop_before(offset);
        self.first_line + self.lfs_dropped
    }

    fn drop_before(&mut self, offset: u64) {
        while self.lf_offsets.front().is_some_and(|&lf| lf < offset) {
            self.lf_offsets.pop_front();
            self.lfs_dropped += 1;
        }
    }
}

impl<R: Read> Read for LineIndex<R> {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(out)?;
        let start = self.handed_out;
        self.lf_offsets.extend(memchr::memchr_iter(b'\n', &out[..n]).map(|i| start + i as u64));
        self.handed_out += n as u64;
        // No row's last byte is further back than the CSV layer's buffer (and one byte).
        self.drop_before(self.handed_out.saturating_sub(CSV_BUFFER_BYTES as u64 + 1));
        Ok(n)
    }
}

/// The 1-based file line a row the CSV layer has just read (`fields`) starts on.
pub(crate) fn row_line<R: Read>(reader: &mut csv::Reader<LineIndex<R>>, fields: &csv::ByteRecord) -> usize {
    // A row ends at its line end, a lone CR or the end of the input: its last byte is on its
    // last line, and every line break before it is inside a field (fields keep their breaks).
    let last_line = last_byte_line(reader);
    last_line.saturating_sub(count_lf(fields.as_slice()))
}

/// The 1-based file line of the last byte the CSV layer has read (where it stopped on an error).
pub(crate) fn last_byte_line<R: Read>(reader: &mut csv::Reader<LineIndex<R>>) -> usize {
    let end = reader.position().byte();
    reader.get_mut().line_of(end.saturating_sub(1))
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
    fn memory_stays_bounded_over_long_comments_and_fields() {
        let comments = "# a note\n".repeat(100_000);
        let field = "\"".to_string() + &"x\n".repeat(100_000) + "\"";
        let text = format!("a\n{comments}b\n{field},c\nd\n");
        let mut reader = crate::read::rows_reader(text.as_bytes(), 1);
        let mut fields = csv::ByteRecord::new();
        let mut got = vec![];
        while reader.read_byte_record(&mut fields).unwrap() {
            got.push(row_line(&mut reader, &fields));
            assert!(reader.get_ref().lf_offsets.len() <= CSV_BUFFER_BYTES + 1);
        }
        assert_eq!(got, [1, 100_002, 100_003, 200_004]);
    }

    #[test]
    fn offsets_of_parts() {
        let s = "  \"x\" ";
        assert_eq!(offset_in(s, crate::header::clean(s)), 3);
        assert_eq!(text_line(7, b"a\n\nb"), 9);
    }
}
