//! weldcheck-record: the record of one wheelset over one stretch of track (axle box
//! acceleration, optionally contact force, at a uniform sample rate), its CSV reader and
//! writer, and the atomic file writing every output of the tool goes through.
//!
//! The format (see `shared/design/pipeline.md`, "The record"):
//!
//! ```text
//! # weldcheck-record v1
//! # speed_kmh = 300
//! # units = m/s^2
//! time_s,aba_left,aba_right,force_left_kn,force_right_kn
//! 0.00000000,0.5100,-0.2200,44.9000,45.1000
//! ```
//!
//! Reading rules, each with its own one-line error ([`RecordError`]) naming the file and line:
//! - `#` lines before the header: `# weldcheck-record v1` (another version is an error),
//!   `# key = value` metadata (a key given twice is an error), anything else ignored.
//! - Columns by name (case-insensitive, trimmed, any order): `time_s` and `aba_left` and/or
//!   `aba_right` required; `force_left_kn`, `force_right_kn`, `speed_kmh` optional; any other
//!   column goes to [`Record::extra`] and must be numeric too (a text column is an error
//!   naming it: nothing is silently dropped). A duplicate or unnamed column is an error.
//! - Fields are split by commas; a header of one field holding `;`, a tab, `|` or spaces is a
//!   wrong-delimiter error. CRLF, a UTF-8 BOM, quoted fields, spaces around fields and blank
//!   lines are read as usual. Every row has as many fields as the header, each a finite
//!   number (NaN, Inf and overflow are errors).
//! - Time strictly increasing; no step above [`MAX_STEP_RATIO`] × the median (a gap); every
//!   step within [`STEP_TOLERANCE`] (2 %) of the mean step plus one unit of the time
//!   column's printed resolution; rate within 2–50 kHz ± [`SAMPLE_RATE_TOLERANCE`]
//!   (1900 Hz – 52.5 kHz); at least [`MIN_SAMPLES`] (16) samples spanning [`MIN_DURATION_S`]
//!   (5 ms).
//! - ABA in m/s² unless `units = g` (header) or [`ReadOptions::units`] (wins); converted
//!   with g = 9.80665 m/s². [`ReadOptions::flip_sign`] negates ABA.
//! - Physical bounds: an ABA sample beyond ±[`MAX_ABA_G`] (5000 g, 49,033 m/s², past any
//!   axle-box accelerometer's range) or a force beyond ±[`MAX_FORCE_KN`] (5000 kN, 25 times
//!   the heaviest static wheel load) is an error naming its line and column.
//! - Speed, km/h: [`ReadOptions::speed_kmh`], else `speed_kmh` in the header, else the mean
//!   of a `speed_kmh` column (within [`SPEED_TOLERANCE`], 5 %); it must be above 0 and at most
//!   [`MAX_SPEED_KMH`] (600 km/h, above the 574.8 km/h rail record), see [`check_speed_kmh`].
//! - Files above [`ReadOptions::max_bytes`] (default 512 MiB) are refused before reading; a
//!   path that is not a regular file (a FIFO, a device, a socket) is refused without being
//!   opened for reading.
//!
//! A file is read in one streaming pass (UTF-8 checked piece by piece), so a record costs
//! about its parsed columns in memory; every lookup (metadata keys, column names) is by map,
//! so reading is linear in the file. Messages quote at most 40 characters of input (then `…`
//! and its length) and show numbers short (`1.000e308`), so a message stays one short line.

mod atomic;
mod columns;
mod error;
mod header;
mod limits;
mod line_index;
mod lines;
mod list;
mod number;
mod read;
mod record;
mod rows;
mod side;
mod speed;
mod stream;
mod text;
mod timebase;
mod units;
mod write;

pub use atomic::{AtomicFile, remove_unfinished, temp_target, write_atomic};
pub use columns::record_from_columns;
pub use error::{excerpt, passed_message, Location, RecordError};
pub use limits::{
    DEFAULT_MAX_BYTES, MAX_ABA_G, MAX_ABA_MPS2, MAX_ACCEPTED_SAMPLE_RATE_HZ, MAX_FORCE_KN,
    MAX_SAMPLE_RATE_HZ, MAX_SPEED_KMH, MAX_STEP_RATIO, MIN_ACCEPTED_SAMPLE_RATE_HZ,
    MIN_DURATION_S, MIN_SAMPLE_RATE_HZ, MIN_SAMPLES, SAMPLE_RATE_TOLERANCE, SPEED_TOLERANCE,
    STEP_TOLERANCE, WHEEL_LOAD_RANGE_KN,
};
pub use list::{Listing, NotRegular, Refused, list_records};
pub use read::{ReadOptions, parse_record, parse_record_bytes, read_record};
pub use record::Record;
pub use side::Side;
pub use speed::{SpeedOutOfRange, check_speed_kmh};
pub use stream::{Block, NOMINAL_STEPS, RecordStream};
pub use units::{STANDARD_GRAVITY, Units};
pub use write::{TIME_DECIMALS, VALUE_DECIMALS, push_row, record_to_string, write_record};
