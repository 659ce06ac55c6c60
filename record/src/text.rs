//! A record's bytes as checked text, read in pieces: a UTF-8 byte-order mark is dropped, CR
//! line ends become LF (in a file without any LF), CRLF line ends become LF, UTF-8 is checked as
//! the bytes arrive and a size limit is kept, so that a file is read once and never held whole.
//!
//! CRLF becomes LF here so that what reads the text sees one line end: the plain-line splitter
//! and the CSV layer end every row at its LF, and the CSV layer reads no CRLF row's LF with the
//! next row (rust-csv issue 395). Rows are named by lines counted from byte offsets
//! ([`crate::line_index`]), never by the CSV layer's own line numbers.

use std::io::{self, BufRead, Read};

use crate::line_index::count_lf;

/// Why the text stopped early. Travels inside an [`io::Error`] through the CSV layer, which
/// only passes I/O errors on; [`TextError::of`] gets it back.
#[derive(Debug, thiserror::Error)]
pub(crate) enum TextError {
    /// An invalid UTF-8 sequence (or one cut off by the end of the input) on this 1-based line.
    #[error("invalid UTF-8 on line {line}")]
    InvalidUtf8 { line: usize },
    /// More than `max` bytes arrived (`size` so far).
    #[error("{size} bytes, more than the limit of {max}")]
    TooLarge { size: u64, max: u64 },
}

impl TextError {
    /// The text error an I/O error carries, if it carries one.
    pub fn of(e: &io::Error) -> Option<&TextError> {
        e.get_ref()?.downcast_ref()
    }

    fn into_io(self) -> io::Error {
        io::Error::new(io::ErrorKind::InvalidData, self)
    }
}

const BOM: &[u8] = b"\xEF\xBB\xBF";
/// Bytes read from the input at a time.
const PIECE_BYTES: usize = 64 * 1024;
/// Longest UTF-8 sequence; a piece may end inside one, which then waits for the next piece.
const MAX_UTF8_BYTES: usize = 4;

/// Checked text from a byte source (see the module doc). Hands out only whole UTF-8
/// sequences, so any line it yields is valid UTF-8.
pub(crate) struct TextReader<R> {
    inner: R,
    /// Turn every CR into LF (the input has CR line ends and no LF).
    cr_only: bool,
    buf: Box<[u8]>,
    /// `buf[start..valid]`: checked bytes not yet handed out; `buf[valid..end]`: the start
    /// of a UTF-8 sequence that the next piece completes.
    start: usize,
    valid: usize,
    end: usize,
    /// 1-based line of `buf[0]`.
    line: usize,
    /// Bytes read from `inner` so far, and the most allowed.
    total: u64,
    max: u64,
    /// No byte looked at yet (the byte-order mark is still to be dropped).
    at_start: bool,
}

impl<R: Read> TextReader<R> {
    pub fn new(inner: R, cr_only: bool, max_bytes: u64) -> TextReader<R> {
        TextReader {
            inner,
            cr_only,
            buf: vec![0; PIECE_BYTES + MAX_UTF8_BYTES].into_boxed_slice(),
            start: 0,
            valid: 0,
            end: 0,
            line: 1,
            total: 0,
            max: max_bytes,
            at_start: true,
        }
    }

    fn invalid_at(&self, offset: usize) -> io::Error {
        TextError::InvalidUtf8 {
            line: self.line + count_lf(&self.buf[..offset]),
        }
        .into_io()
    }

    /// Reads the next piece: afterwards `start < valid`, or the input has ended.
    fn refill(&mut self) -> io::Result<()> {
        self.line += count_lf(&self.buf[..self.valid]);
        self.buf.copy_within(self.valid..self.end, 0);
        self.end -= self.valid;
        self.start = 0;
        self.valid = 0;
        loop {
            let n = match self.inner.read(&mut self.buf[self.end..]) {
                Ok(n) => n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            if n == 0 {
                // A CR held back for the LF that did not come: a lone CR, handed out as it is.
                if &self.buf[self.valid..self.end] == b"\r" {
                    self.valid = self.end;
                    return Ok(());
                }
                // A sequence cut off by the end of the input.
                return if self.end > self.valid {
                    Err(self.invalid_at(self.valid))
                } else {
                    Ok(())
                };
            }
            self.total += n as u64;
            if self.total > self.max {
                return Err(TextError::TooLarge {
                    size: self.total,
                    max: self.max,
                }
                .into_io());
            }
            if self.cr_only {
                // CR is ASCII: it is never part of a longer UTF-8 sequence.
                for b in &mut self.buf[self.end..self.end + n] {
                    if *b == b'\r' {
                        *b = b'\n';
                    }
                }
            }
            self.end += n;
            if !self.cr_only {
                // Everything in buf[..end] is still to be handed out: CRLF → LF over all of it
                // (a CR held back from the last piece meets its LF here).
                self.end = drop_cr_before_lf(&mut self.buf[..self.end]);
            }
            if self.at_start {
                if self.end < BOM.len() && BOM.starts_with(&self.buf[..self.end]) {
                    continue; // too few bytes yet to tell a byte-order mark
                }
                self.at_start = false;
                if self.buf[..self.end].starts_with(BOM) {
                    self.start = BOM.len();
                }
            }
            match std::str::from_utf8(&self.buf[..self.end]) {
                Ok(_) => self.valid = self.end,
                Err(e) if e.error_len().is_none() => self.valid = e.valid_up_to(),
                Err(e) => return Err(self.invalid_at(e.valid_up_to())),
            }
            // A CR ending the piece waits for the next: it may be half of a CRLF.
            if !self.cr_only && self.valid > self.start && self.buf[self.valid - 1] == b'\r' {
                self.valid -= 1;
            }
            if self.valid > self.start {
                return Ok(());
            }
        }
    }
}

impl<R: Read> BufRead for TextReader<R> {
    fn fill_buf(&mut self) -> io::Result<&[u8]> {
        if self.start == self.valid {
            self.refill()?;
        }
        Ok(&self.buf[self.start..self.valid])
    }

    fn consume(&mut self, amount: usize) {
        self.start = (self.start + amount).min(self.valid);
    }
}

impl<R: Read> Read for TextReader<R> {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        let piece = self.fill_buf()?;
        let n = piece.len().min(out.len());
        out[..n].copy_from_slice(&piece[..n]);
        self.consume(n);
        Ok(n)
    }
}

/// Drops every CR that an LF follows, in place; returns the new length.
fn drop_cr_before_lf(bytes: &mut [u8]) -> usize {
    let Some(first) = memchr::memmem::find(bytes, b"\r\n") else {
        return bytes.len();
    };
    let mut w = first;
    let mut r = first;
    while r < bytes.len() {
        if bytes[r] == b'\r' && bytes.get(r + 1) == Some(&b'\n') {
            r += 1;
            continue;
        }
        bytes[w] = bytes[r];
        w += 1;
        r += 1;
    }
    w
}

/// True when a source holds a CR and no LF (old Mac line ends, still written by some
/// spreadsheet exports), looking at most at `max_bytes` bytes. Stops at the first LF, so for
/// an ordinary file it reads one piece.
pub(crate) fn cr_only(source: impl Read, max_bytes: u64) -> io::Result<bool> {
    let mut source = source.take(max_bytes);
    let mut piece = vec![0; PIECE_BYTES];
    let mut any_cr = false;
    loop {
        let n = match source.read(&mut piece) {
            Ok(0) => return Ok(any_cr),
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if piece[..n].contains(&b'\n') {
            return Ok(false);
        }
        any_cr |= piece[..n].contains(&b'\r');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A source that hands out at most `step` bytes a read, to cut sequences between pieces.
    struct Trickle<'a> {
        bytes: &'a [u8],
        step: usize,
    }

    impl Read for Trickle<'_> {
        fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
            let n = self.step.min(out.len()).min(self.bytes.len());
            out[..n].copy_from_slice(&self.bytes[..n]);
            self.bytes = &self.bytes[n..];
            Ok(n)
        }
    }

    fn text(bytes: &[u8], step: usize, cr_only: bool) -> io::Result<String> {
        let mut out = String::new();
        TextReader::new(Trickle { bytes, step }, cr_only, u64::MAX).read_to_string(&mut out)?;
        Ok(out)
    }

    fn invalid_line(bytes: &[u8], step: usize) -> Option<usize> {
        match text(bytes, step, false) {
            Err(e) => match TextError::of(&e) {
                Some(TextError::InvalidUtf8 { line }) => Some(*line),
                _ => None,
            },
            Ok(_) => None,
        }
    }

    #[test]
    fn multibyte_sequences_split_between_pieces() {
        let s = "\u{feff}a,é\n€,𝄞\nz";
        for step in 1..8 {
            assert_eq!(text(s.as_bytes(), step, false).unwrap(), "a,é\n€,𝄞\nz", "{step}");
        }
    }

    #[test]
    fn invalid_bytes_name_their_line() {
        for step in [1, 2, 3, 64] {
            assert_eq!(invalid_line(b"a\nb\nc\xff\n", step), Some(3), "{step}");
            // Cut off by the end of the input.
            assert_eq!(invalid_line(b"a\nb\xe2\x82", step), Some(2), "{step}");
            assert_eq!(invalid_line(b"\xef\xbb", step), Some(1), "{step}");
            assert_eq!(text(b"\xef\xbb\xbf", step, false).unwrap(), "", "{step}");
        }
    }

    #[test]
    fn crlf_becomes_lf_across_every_piece_boundary_and_a_lone_cr_stays() {
        let bytes = "\u{feff}t,a\r\n1,é\r\n\r\n2,x\ry\r\r\n3,4\r".as_bytes();
        for step in 1..9 {
            assert_eq!(text(bytes, step, false).unwrap(), "t,a\n1,é\n\n2,x\ry\r\n3,4\r", "{step}");
        }
        // Invalid UTF-8 after CRLF lines is still named by its line.
        for step in [1, 2, 3, 64] {
            assert_eq!(invalid_line(b"a\r\nb\r\nc\xff\r\n", step), Some(3), "{step}");
        }
    }

    #[test]
    fn cr_only_line_ends_and_limit() {
        assert_eq!(text(b"a\rb\r", 1, true).unwrap(), "a\nb\n");
        assert!(cr_only(&b"a\rb\r"[..], 100).unwrap());
        assert!(!cr_only(&b"a\r\nb"[..], 100).unwrap());
        assert!(!cr_only(&b"ab"[..], 100).unwrap());
        let mut out = String::new();
        let e = TextReader::new(&b"abcdef"[..], false, 5)
            .read_to_string(&mut out)
            .unwrap_err();
        assert!(matches!(
            TextError::of(&e),
            Some(TextError::TooLarge { max: 5, .. })
        ));
    }
}
