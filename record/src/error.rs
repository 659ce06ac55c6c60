//! The crate's one error type. Every message is one line that names the file, the line (where
//! there is one) and what was expected.

use std::borrow::Cow;
use std::fmt;
use std::path::{Path, PathBuf};

/// A name as shown in a message: control characters (a line break in a file name, say) are
/// escaped so that every message stays on one line.
fn shown(name: &str) -> Cow<'_, str> {
    if name.contains(char::is_control) {
        Cow::Owned(name.escape_debug().to_string())
    } else {
        Cow::Borrowed(name)
    }
}

/// A path as shown in a message (see [`shown`]).
fn shown_path(path: &Path) -> String {
    shown(&path.display().to_string()).into_owned()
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

    /// A folder holds no `*.csv` or `*.parquet` files.
    #[error("{}: no *.csv record files or *.parquet shards in this folder", shown_path(path))]
    NoRecords { path: PathBuf },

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
    #[error("{at}: unsupported format version {found:?}, expected `weldcheck-record v1`")]
    Version { at: Location, found: String },

    /// A metadata key given twice.
    #[error(
        "{at}: metadata key {key:?} given twice (first on line {first}), expected each key once"
    )]
    DuplicateMeta {
        at: Location,
        key: String,
        first: usize,
    },

    /// Fields split by something other than a comma.
    #[error("{at}: expected ',' delimiter, found {found} ({detail})")]
    Delimiter {
        at: Location,
        found: String,
        detail: String,
    },

    /// A required column is absent.
    #[error("{at}: missing column {column}, expected it in the header (found: {found})")]
    MissingColumn {
        at: Location,
        column: String,
        found: String,
    },

    /// Two columns with the same name (compared case-insensitively).
    #[error(
        "{at}: duplicate column {column:?} (columns {first} and {second}), expected each name once"
    )]
    DuplicateColumn {
        at: Location,
        column: String,
        first: usize,
        second: usize,
    },

    /// A column name holding a control character (a quoted line break, say).
    #[error("{at}: column {index} name {found:?} has a control character, expected a plain name")]
    BadColumnName {
        at: Location,
        index: usize,
        found: String,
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
    #[error("{at}: column {column}: expected a number, found {found:?}")]
    NotANumber {
        at: Location,
        column: String,
        found: String,
    },

    /// A field that is NaN or infinite (or overflows to infinity).
    #[error("{at}: column {column}: expected a finite number, found {found:?}")]
    NonFinite {
        at: Location,
        column: String,
        found: String,
    },

    /// Time decreases from one sample to the next.
    #[error(
        "{at}: time runs backwards ({time_s} s after {previous_s} s), expected increasing time_s"
    )]
    TimeBackwards {
        at: Location,
        time_s: f64,
        previous_s: f64,
    },

    /// Two samples at the same time.
    #[error("{at}: time repeats ({time_s} s twice), expected increasing time_s")]
    TimeRepeats { at: Location, time_s: f64 },

    /// A step more than `MAX_STEP_RATIO` times the median step: samples are missing.
    #[error("{at}: time jumps by {:.4} ms, {:.2}x the median step of {:.4} ms, expected a uniform sample step (a gap in the record?)", step_s * 1e3, step_s / median_s, median_s * 1e3)]
    TimeGap {
        at: Location,
        step_s: f64,
        median_s: f64,
    },

    /// A step that differs from the mean step by more than the tolerance.
    #[error("{at}: sample step {:.4} ms differs from the mean step {:.4} ms by {:.1}%, expected a uniform step (within {:.4} ms)", step_s * 1e3, mean_s * 1e3, 100.0 * (step_s - mean_s).abs() / mean_s, tolerance_s * 1e3)]
    TimeJitter {
        at: Location,
        step_s: f64,
        mean_s: f64,
        tolerance_s: f64,
    },

    /// Sample rate (from the time column) outside the accepted range.
    #[error(
        "{at}: sample rate {rate_hz:.1} Hz (from time_s), expected 2 to 50 kHz ({min_hz:.0} to {max_hz:.0} Hz accepted)"
    )]
    SampleRate {
        at: Location,
        rate_hz: f64,
        min_hz: f64,
        max_hz: f64,
    },

    /// Too few samples or too short a time span to hold a weld impact.
    #[error("{at}: record too short to hold an event: {samples} samples over {:.2} ms, expected at least {min_samples} samples and {:.0} ms", duration_s * 1e3, min_duration_s * 1e3)]
    TooShort {
        at: Location,
        samples: usize,
        duration_s: f64,
        min_samples: usize,
        min_duration_s: f64,
    },

    /// Units other than m/s² or g.
    #[error("{at}: unknown units {found:?}, expected \"m/s^2\" or \"g\"")]
    Units { at: Location, found: String },

    /// A speed that is not a finite number above zero; `what` says where it came from.
    #[error("{at}: {what}: expected a speed > 0 km/h, found {found:?}")]
    Speed {
        at: Location,
        what: String,
        found: String,
    },

    /// A `speed_kmh` column whose values spread more than the tolerance around their mean.
    #[error("{at}: column speed_kmh varies from {min_kmh} to {max_kmh} km/h around a mean of {mean_kmh:.2} km/h, expected it within {:.0}% of the mean (give the speed instead)", 100.0 * tolerance)]
    SpeedVaries {
        at: Location,
        min_kmh: f64,
        max_kmh: f64,
        mean_kmh: f64,
        tolerance: f64,
    },

    /// Text that the CSV layer could not split into fields.
    #[error("{at}: {message}")]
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
}
