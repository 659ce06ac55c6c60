//! The crate's one error type. Every message is one line that names the file, the line (where
//! there is one) and what was expected. Input quoted in a message (a field, a column name, a
//! metadata value, a header) is cut to an excerpt of [`EXCERPT_CHARS`] characters, and numbers
//! are shown short, so that a message stays short however large the input.

use std::borrow::Cow;
use std::fmt;
use std::path::{Path, PathBuf};

use crate::limits::MAX_SPEED_KMH;

/// Most characters of input a message quotes (escaped as shown); longer input is cut there,
/// ending in `…` and its full length in bytes.
pub(crate) const EXCERPT_CHARS: usize = 40;
/// Most characters of a message passed on from the CSV layer (its own text, which may quote
/// input).
const PASSED_MESSAGE_CHARS: usize = 160;

/// A name as shown in a message: control characters (a line break in a file name, say) are
/// escaped so that every message stays on one line.
fn shown(name: &str) -> Cow<'_, str> {
    if name.contains(char::is_control) {
        Cow::Owned(name.escape_debug().to_string())
    } else {
        Cow::Borrowed(name)
    }
}

/// What [`RecordError::NoRecords`] adds about a folder's subfolders.
fn subfolders_not_read(n: usize) -> String {
    match n {
        0 => String::new(),
        1 => " (its one subfolder is not read: folders are not searched recursively, name it as a PATH)".into(),
        n => format!(" (its {n} subfolders are not read: folders are not searched recursively, name them as PATHs)"),
    }
}

/// A path as shown in a message (see [`shown`]).
fn shown_path(path: &Path) -> String {
    shown(&path.display().to_string()).into_owned()
}

/// Input cut for a message: control characters escaped (one line), at most
/// `max_chars` characters (cut on a character boundary); true when cut.
fn cut(text: &str, max_chars: usize) -> (String, bool) {
    let mut shown = String::new();
    for (count, c) in text.escape_debug().enumerate() {
        if count == max_chars {
            return (shown, true);
        }
        shown.push(c);
    }
    (shown, false)
}

/// Input as quoted in a message, without quotes: at most [`EXCERPT_CHARS`] characters (see
/// [`cut`]), ending in `…` and the full length when cut:
/// `time_s,aba_left,xxxxxxxxxxxxxxxxxxxxxxxx… (5000016 bytes)`.
pub fn excerpt(text: &str) -> String {
    excerpt_of(text, EXCERPT_CHARS)
}

/// Another layer's message (a CSV or JSON parser's, which may quote the input) as passed on in
/// one of ours: at most 160 characters, ending in `…` and its full length when cut.
pub fn passed_message(message: &str) -> String {
    excerpt_of(message, PASSED_MESSAGE_CHARS)
}

fn excerpt_of(text: &str, max_chars: usize) -> String {
    match cut(text, max_chars) {
        (shown, true) => format!("{shown}… ({} bytes)", text.len()),
        (shown, false) => shown,
    }
}

/// Input as quoted in a message, in double quotes: `"abc"`, or `"abc…" (N bytes)` when cut
/// (see [`cut`]).
pub(crate) fn quoted(text: &str) -> String {
    match cut(text, EXCERPT_CHARS) {
        (shown, true) => format!("\"{shown}…\" ({} bytes)", text.len()),
        (shown, false) => format!("\"{shown}\""),
    }
}

/// A number as shown in a message: `decimals` fixed decimals while that stays short
/// (magnitudes 1e-3 to 1e9, and 0), else 4 significant digits with an exponent, so that
/// `1e308` is not printed with 300 digits.
pub(crate) fn number(value: f64, decimals: usize) -> String {
    let magnitude = value.abs();
    if value == 0.0 || (1e-3..1e9).contains(&magnitude) {
        format!("{value:.decimals$}")
    } else if value.is_finite() {
        format!("{value:.3e}")
    } else {
        value.to_string()
    }
}

/// A number as shown in a message in its shortest exact form (`0.0005`, `300`) while that is
/// short, else as [`number`] with an exponent.
pub(crate) fn short(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 || (1e-3..1e9).contains(&magnitude) {
        value.to_string()
    } else {
        number(value, 0)
    }
}

/// What a speed must be, as every speed error says it.
pub(crate) fn speed_expected() -> String {
    format!(
        "expected a speed > 0 km/h and at most {MAX_SPEED_KMH} km/h (above the 574.8 km/h rail speed record)"
    )
}

/// Where in an input a problem is: the file name as given and, where there is one, the 1-based
/// line number. Displays as `data/x.csv:17` or `data/x.csv`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file name (or the name given to [`crate::parse_record`]).
    pub name: String,
    /// 1-based line number in the file, if the problem belongs to one line.
    pub line: Option<usize>,
}

impl Location {
    /// A whole-file location.
    pub fn file(name: impl Into<String>) -> Location {
        Location {
            name: name.into(),
            line: None,
        }
    }

    /// A location on one line (1-based).
    pub fn line(name: impl Into<String>, line: usize) -> Location {
        Location {
            name: name.into(),
            line: Some(line),
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = shown(&self.name);
        match self.line {
            Some(line) => write!(f, "{name}:{line}"),
            None => write!(f, "{name}"),
        }
    }
}

/// Everything that can go wrong reading, checking, writing or listing records.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The path does not exist.
    #[error("{}: no such file or folder", shown_path(path))]
    NotFound { path: PathBuf },

    /// Any other I/O failure; `action` says what was being done ("read", "write", ...).
    #[error("{}: cannot {action}: {source}", shown_path(path))]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },

    /// A folder was given where a record file was expected.
    #[error("{}: is a folder, expected a record file", shown_path(path))]
    NotAFile { path: PathBuf },

    /// Something other than a regular file or a folder (a FIFO, a device, a socket): refused
    /// without opening it for reading, since a FIFO with no writer would block.
    #[error("{}: is a {kind}, expected a regular record file", shown_path(path))]
    NotARegularFile { path: PathBuf, kind: &'static str },

    /// A folder holds no `*.csv` or `*.parquet` files (`subfolders`: how many subfolders it
    /// has, which are not read).
    #[error("{}: no *.csv record files or *.parquet shards in this folder{}", shown_path(path), subfolders_not_read(*subfolders))]
    NoRecords { path: PathBuf, subfolders: usize },

    /// The input is larger than `ReadOptions::max_bytes` (checked before reading).
    #[error(
        "{}: file is {size} bytes, larger than the limit of {max} bytes (ReadOptions::max_bytes)",
        shown_path(path)
    )]
    TooLarge { path: PathBuf, size: u64, max: u64 },

    /// The bytes are not UTF-8 (the line holds the first invalid byte).
    #[error("{at}: invalid UTF-8, expected a UTF-8 (or ASCII) text file")]
    InvalidUtf8 { at: Location },

    /// Nothing but blank space.
    #[error("{at}: empty file, expected a header line such as `time_s,aba_left,aba_right`")]
    Empty { at: Location },

    /// Only `#` lines: no header line.
    #[error(
        "{at}: no header line after the `#` lines, expected one such as `time_s,aba_left,aba_right`"
    )]
    NoHeader { at: Location },

    /// A header line but no data rows.
    #[error("{at}: header but no data rows, expected at least one row of numbers")]
    NoData { at: Location },

    /// `# weldcheck-record vN` with N other than 1.
    #[error("{at}: unsupported format version {}, expected `weldcheck-record v1`", quoted(found))]
    Version { at: Location, found: String },

    /// A metadata key given twice.
    #[error(
        "{at}: metadata key {} given twice (first on line {first}), expected each key once",
        quoted(key)
    )]
    DuplicateMeta {
        at: Location,
        key: String,
        first: usize,
    },

    /// A metadata key a record could not be written back with (a control character in it, or
    /// a key that reads as the version line).
    #[error("{at}: metadata key {} {problem}, expected a plain key", quoted(key))]
    BadMetaKey {
        at: Location,
        key: String,
        problem: &'static str,
    },

    /// A metadata value holding a carriage return (a CR that does not end the line).
    #[error("{at}: metadata value {} of {} has a line break in it, expected one line", quoted(value), quoted(key))]
    BadMetaValue {
        at: Location,
        key: String,
        value: String,
    },

    /// Fields split by something other than a comma.
    #[error("{at}: expected ',' delimiter, found {found} ({detail})")]
    Delimiter {
        at: Location,
        found: String,
        detail: String,
    },

    /// A required column is absent.
    #[error("{at}: missing column {column}, expected it in the header (found: {})", excerpt(found))]
    MissingColumn {
        at: Location,
        column: String,
        found: String,
    },

    /// Two columns with the same name (compared case-insensitively).
    #[error(
        "{at}: duplicate column {} (columns {first} and {second}), expected each name once",
        quoted(column)
    )]
    DuplicateColumn {
        at: Location,
        column: String,
        first: usize,
        second: usize,
    },

    /// A column name a record could not be written back with: a control character (a quoted
    /// line break, say), a comma or a double quote.
    #[error("{at}: column {index} name {} {problem}, expected a plain name", quoted(found))]
    BadColumnName {
        at: Location,
        index: usize,
        found: String,
        problem: &'static str,
    },

    /// A header field with no name.
    #[error("{at}: column {index} has no name, expected a column name")]
    EmptyColumnName { at: Location, index: usize },

    /// A row with the wrong number of fields.
    #[error("{at}: expected {expected} fields as in the header, found {found}")]
    FieldCount {
        at: Location,
        expected: usize,
        found: usize,
    },

    /// A field that is not a number.
    #[error("{at}: column {}: expected a number, found {}", excerpt(column), quoted(found))]
    NotANumber {
        at: Location,
        column: String,
        found: String,
    },

    /// A field that is NaN or infinite (or overflows to infinity).
    #[error("{at}: column {}: expected a finite number, found {}", excerpt(column), quoted(found))]
    NonFinite {
        at: Location,
        column: String,
        found: String,
    },

    /// Time decreases from one sample to the next.
    #[error(
        "{at}: time runs backwards ({} s after {} s), expected increasing time_s",
        short(*time_s),
        short(*previous_s)
    )]
    TimeBackwards {
        at: Location,
        time_s: f64,
        previous_s: f64,
    },

    /// Two samples at the same time.
    #[error("{at}: time repeats ({} s twice), expected increasing time_s", short(*time_s))]
    TimeRepeats { at: Location, time_s: f64 },

    /// A step more than `MAX_STEP_RATIO` times the median step: samples are missing.
    #[error("{at}: time jumps by {} ms, {}x the median step of {} ms, expected a uniform sample step (a gap in the record?)", number(step_s * 1e3, 4), number(step_s / median_s, 2), number(median_s * 1e3, 4))]
    TimeGap {
        at: Location,
        step_s: f64,
        median_s: f64,
    },

    /// A step that differs from the mean step by more than the tolerance.
    #[error("{at}: sample step {} ms differs from the mean step {} ms by {}%, expected a uniform step (within {} ms)", number(step_s * 1e3, 4), number(mean_s * 1e3, 4), number(100.0 * (step_s - mean_s).abs() / mean_s, 1), number(tolerance_s * 1e3, 4))]
    TimeJitter {
        at: Location,
        step_s: f64,
        mean_s: f64,
        tolerance_s: f64,
    },

    /// Sample rate (from the time column) outside the accepted range.
    #[error(
        "{at}: sample rate {} Hz (from time_s), expected 2 to 50 kHz ({min_hz:.0} to {max_hz:.0} Hz accepted)",
        number(*rate_hz, 1)
    )]
    SampleRate {
        at: Location,
        rate_hz: f64,
        min_hz: f64,
        max_hz: f64,
    },

    /// Too few samples or too short a time span to hold a weld impact.
    #[error("{at}: record too short to hold an event: {samples} samples over {} ms, expected at least {min_samples} samples and {:.0} ms", number(duration_s * 1e3, 2), min_duration_s * 1e3)]
    TooShort {
        at: Location,
        samples: usize,
        duration_s: f64,
        min_samples: usize,
        min_duration_s: f64,
    },

    /// Units other than m/s² or g.
    #[error("{at}: unknown units {}, expected \"m/s^2\" or \"g\"", quoted(found))]
    Units { at: Location, found: String },

    /// A speed that is not a finite number above zero and at most [`MAX_SPEED_KMH`]; `what`
    /// says where it came from.
    #[error("{at}: {what}: {}, found {}", speed_expected(), quoted(found))]
    Speed {
        at: Location,
        what: String,
        found: String,
    },

    /// A `wheel_load_kn` metadata value that is not a wheel's static load.
    #[error("{at}: metadata wheel_load_kn: expected a static wheel load of {} to {} kN, found {}", number(crate::WHEEL_LOAD_RANGE_KN.0, 0), number(crate::WHEEL_LOAD_RANGE_KN.1, 0), quoted(found))]
    WheelLoad { at: Location, found: String },

    /// A `speed_kmh` header and a `speed_kmh` column that disagree by more than the tolerance.
    #[error("{at}: column speed_kmh reads {what}{} km/h where the metadata speed_kmh says {} km/h, expected them within {:.0}% of each other (drop one, or give --speed)", short(*column_kmh), short(*header_kmh), 100.0 * tolerance)]
    SpeedsDisagree {
        at: Location,
        header_kmh: f64,
        column_kmh: f64,
        /// "a mean of " (a whole column), "" (a row).
        what: &'static str,
        tolerance: f64,
    },

    /// A `speed_kmh` column whose values spread more than the tolerance around their mean.
    #[error("{at}: column speed_kmh varies from {} to {} km/h around a mean of {} km/h, expected it within {:.0}% of the mean (give the speed instead)", short(*min_kmh), short(*max_kmh), number(*mean_kmh, 2), 100.0 * tolerance)]
    SpeedVaries {
        at: Location,
        min_kmh: f64,
        max_kmh: f64,
        mean_kmh: f64,
        tolerance: f64,
    },

    /// A sample beyond what its quantity can physically be: an ABA beyond
    /// [`crate::MAX_ABA_G`], a force beyond [`crate::MAX_FORCE_KN`]. `found` and `bound` are
    /// in the file's `unit`; `why` names the bound.
    #[error("{at}: column {}: {} {unit} is beyond the physical bound of ±{} {unit} ({why}), expected a measured value", excerpt(column), short(*found), number(*bound, 0))]
    OutOfRange {
        at: Location,
        column: String,
        found: f64,
        bound: f64,
        unit: &'static str,
        why: &'static str,
    },

    /// Text that the CSV layer could not split into fields.
    #[error("{at}: {}", passed_message(message))]
    Malformed { at: Location, message: String },

    /// An in-memory record that cannot be written as it is.
    #[error("{at}: cannot write this record: {message}")]
    Invalid { at: Location, message: String },

    /// A record not written because its file would not read back.
    #[error("{}: not written, it would not read back: {reason}", shown_path(path))]
    NotWritten {
        path: PathBuf,
        reason: Box<RecordError>,
    },

    /// An entry of a listing that is not a regular file (see [`crate::list_records`]).
    #[error(transparent)]
    Refused(#[from] crate::Refused),
}
