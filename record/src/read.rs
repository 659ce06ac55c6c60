//! Reading a record: file → checked text, in pieces → preamble, header, rows → checked
//! [`Record`].

use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use crate::error::{Location, RecordError};
use crate::header::{Columns, Preamble, Role, map_columns, scan_preamble};
use crate::limits::{DEFAULT_MAX_BYTES, MAX_ABA_MPS2, MAX_FORCE_KN};
use crate::line_index::{CSV_BUFFER_BYTES, LineIndex};
use crate::record::{META_SPEED, META_UNITS, META_WHEEL_LOAD, Record};
use crate::rows::{Table, csv_error, read_rows};
use crate::side::Side;
use crate::speed::{check_option, check_wheel_load, resolve_speed};
use crate::text::{self, TextError, TextReader};
use crate::timebase::check_timebase;
use crate::units::Units;

/// How to read a record. The defaults read a file as it says.
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// Units of the ABA columns; overrides the header's `units` (default m/s²).
    pub units: Option<Units>,
    /// Negate the ABA channels (a sensor mounted upside down). Never guessed.
    pub flip_sign: bool,
    /// Train speed, km/h; overrides the header and any `speed_kmh` column.
    pub speed_kmh: Option<f64>,
    /// Largest input accepted, bytes (default [`DEFAULT_MAX_BYTES`], 512 MiB); a file's size is
    /// checked before it is read.
    pub max_bytes: Option<u64>,
}

impl ReadOptions {
    fn byte_limit(&self) -> u64 {
        self.max_bytes.unwrap_or(DEFAULT_MAX_BYTES)
    }
}

/// Reads and checks a record file, streaming: the file is read once, in pieces, so a record
/// costs about its parsed columns in memory, not its text as well. Errors name the path as
/// given.
///
/// Only a regular file (or a link to one) is read: a folder, a FIFO, a device or a socket is
/// refused before it is opened for reading, so a FIFO with no writer cannot block.
///
/// # Errors
/// A missing or unreadable file, one that is not a regular file, one above `max_bytes`, and
/// everything [`parse_record`] refuses.
pub fn read_record(path: &Path, opts: &ReadOptions) -> Result<Record, RecordError> {
    let io = |action, source: io::Error| {
        if source.kind() == io::ErrorKind::NotFound {
            RecordError::NotFound {
                path: path.to_path_buf(),
            }
        } else {
            RecordError::Io {
                path: path.to_path_buf(),
                action,
                source,
            }
        }
    };
    let meta = std::fs::metadata(path).map_err(|e| io("read", e))?;
    check_regular(path, &meta)?;
    let max = opts.byte_limit();
    if meta.len() > max {
        return Err(RecordError::TooLarge {
            path: path.to_path_buf(),
            size: meta.len(),
            max,
        });
    }
    let mut file = open_regular(path).map_err(|e| io("open", e))?;
    // A file swapped for something else since the check above is refused all the same.
    check_regular(path, &file.metadata().map_err(|e| io("read", e))?)?;
    let cr_only = text::cr_only(&mut file, max.saturating_add(1)).map_err(|e| io("read", e))?;
    file.seek(SeekFrom::Start(0)).map_err(|e| io("read", e))?;
    let name = path.display().to_string();
    let mut record = parse_text(file, cr_only, &name, opts, |e| text_error(e, &name))?;
    record.source = Some(path.to_path_buf());
    Ok(record)
}

/// Refuses what is not a regular file: a folder, a FIFO, a device, a socket.
pub(crate) fn check_regular(path: &Path, meta: &std::fs::Metadata) -> Result<(), RecordError> {
    let kind = meta.file_type();
    if kind.is_file() {
        return Ok(());
    }
    let path = path.to_path_buf();
    if kind.is_dir() {
        return Err(RecordError::NotAFile { path });
    }
    Err(RecordError::NotARegularFile {
        path,
        kind: special_kind(&kind),
    })
}

/// What a special file is, in words (`FIFO (named pipe)`, `character device` …).
#[cfg(unix)]
pub(crate) fn special_kind(kind: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_fifo() {
        "FIFO (named pipe)"
    } else if kind.is_char_device() {
        "character device"
    } else if kind.is_block_device() {
        "block device"
    } else if kind.is_socket() {
        "socket"
    } else {
        "special file"
    }
}

#[cfg(not(unix))]
pub(crate) fn special_kind(_: &std::fs::FileType) -> &'static str {
    "special file"
}

/// Opens a file to read. On unix without blocking: a regular file reads as usual, and
/// something swapped in for it since it was checked (a FIFO) cannot hang the open.
pub(crate) fn open_regular(path: &Path) -> io::Result<File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    options.open(path)
}

/// The record's error for an error of its byte source: bad text, too many bytes, or I/O.
fn text_error(e: io::Error, name: &str) -> RecordError {
    match TextError::of(&e) {
        Some(&TextError::InvalidUtf8 { line }) => RecordError::InvalidUtf8 {
            at: Location::line(name, line),
        },
        Some(&TextError::TooLarge { size, max }) => RecordError::TooLarge {
            path: PathBuf::from(name),
            size,
            max,
        },
        None => RecordError::Io {
            path: PathBuf::from(name),
            action: "read",
            source: e,
        },
    }
}

/// Parses a record from bytes that should be UTF-8 text; `name` is used in errors.
///
/// # Errors
/// Invalid UTF-8 (naming the line), and everything [`parse_record`] refuses.
pub fn parse_record_bytes(
    bytes: &[u8],
    name: &str,
    opts: &ReadOptions,
) -> Result<Record, RecordError> {
    check_size(bytes.len(), name, opts)?;
    let cr_only = !bytes.contains(&b'\n') && bytes.contains(&b'\r');
    parse_text(bytes, cr_only, name, opts, |e| text_error(e, name))
}

fn check_size(len: usize, name: &str, opts: &ReadOptions) -> Result<(), RecordError> {
    let max = opts.byte_limit();
    if len as u64 > max {
        return Err(RecordError::TooLarge {
            path: PathBuf::from(name),
            size: len as u64,
            max,
        });
    }
    Ok(())
}

/// Parses and checks a record from text; `name` is used in errors and as the record's
/// `source` (unless empty).
///
/// Every field must be a finite number, including extra columns (a text column is an error
/// naming it). Blank lines and `#` lines among the rows are skipped. Line ends may be LF,
/// CRLF or (in a file without any LF) CR.
///
/// # Errors
/// Every rule of the format (see the crate documentation), each with its own
/// [`RecordError`] variant.
pub fn parse_record(text: &str, name: &str, opts: &ReadOptions) -> Result<Record, RecordError> {
    parse_record_bytes(text.as_bytes(), name, opts)
}

/// Reads a record from a byte source: preamble, header, rows (see [`TextReader`] for the
/// byte-level rules), then the checks on the whole. `cr_only`: the source has CR line ends
/// and no LF. `read_error` names an error of the source.
fn parse_text(
    source: impl io::Read,
    cr_only: bool,
    name: &str,
    opts: &ReadOptions,
    read_error: impl Fn(io::Error) -> RecordError,
) -> Result<Record, RecordError> {
    check_option(opts.speed_kmh, name)?;
    let mut text = TextReader::new(source, cr_only, opts.byte_limit());
    let mut pre = scan_preamble(&mut text, name, &read_error)?;
    let header_at = Location::line(name, pre.header_line);
    let (mut reader, cols) = header_reader(text, &mut pre, name, &read_error)?;
    let table = read_rows(&mut reader, &cols, name, &read_error)?;
    if table.rows() == 0 {
        return Err(RecordError::NoData { at: header_at });
    }
    let time_col = cols.index_of(Role::Time).unwrap_or(0);
    check_timebase(
        &table.columns[time_col],
        table.time_resolution_s,
        |i| Location {
            name: name.to_string(),
            line: table.lines.line(i),
        },
        name,
    )?;

    let units = units_of(opts, &pre, name)?;
    let speed_col = cols
        .index_of(Role::Speed)
        .map(|j| table.columns[j].as_slice());
    let speed_kmh = resolve_speed(opts.speed_kmh, pre.find(META_SPEED), speed_col, name)?;
    check_wheel_load(pre.find(META_WHEEL_LOAD), name)?;
    let mut record = assemble(cols, table, units, opts.flip_sign, name)?;
    record.metadata = pre.metadata;
    record.speed_kmh = speed_kmh;
    // The metadata describe the data as held: m/s², at the speed used.
    if record.meta(META_UNITS).is_some() {
        record.set_meta(META_UNITS, Units::MetresPerSecondSquared);
    }
    if let Some(speed) = speed_kmh {
        record.set_meta(META_SPEED, speed);
    }
    Ok(record)
}

/// The CSV layer over a record's rows from its header line (held) on, then `R`.
pub(crate) type RowsFromHeader<R> = csv::Reader<LineIndex<io::Chain<io::Cursor<Vec<u8>>, R>>>;

/// The csv reader over a record's rows, its header line (kept by the preamble scan) read and
/// mapped to columns: the same for a record read whole and one read as a stream.
pub(crate) fn header_reader<R: io::Read>(
    text: R,
    pre: &mut Preamble,
    name: &str,
    read_error: impl Fn(io::Error) -> RecordError,
) -> Result<(RowsFromHeader<R>, Columns), RecordError> {
    let header_at = Location::line(name, pre.header_line);
    let header_line = std::mem::take(&mut pre.header).into_bytes();
    let mut reader = rows_reader(io::Cursor::new(header_line).chain(text), pre.header_line);
    let mut header = csv::StringRecord::new();
    match reader.read_record(&mut header) {
        Ok(true) => {}
        Ok(false) => return Err(RecordError::NoHeader { at: Location::file(name) }),
        Err(e) => return Err(csv_error(e, name, pre.header_line, read_error)),
    }
    let cols = map_columns(&header, &header_at)?;
    Ok((reader, cols))
}

/// The CSV layer as every reader of rows sets it up: no header row (the preamble scan finds it),
/// rows of any width (a row's width is checked with its line), `#` lines skipped, its bytes
/// passed through a [`LineIndex`] (`source`'s first byte is on file line `first_line`) that
/// names each row's line.
pub(crate) fn rows_reader<R: io::Read>(source: R, first_line: usize) -> csv::Reader<LineIndex<R>> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        // No csv-level trimming: every field goes through `clean`, which trims without reallocating.
        .comment(Some(b'#'))
        .buffer_capacity(CSV_BUFFER_BYTES)
        .from_reader(LineIndex::new(source, first_line))
}

/// The record's units: the option, else its `units` metadata, else m/s².
pub(crate) fn units_of(opts: &ReadOptions, pre: &Preamble, name: &str) -> Result<Units, RecordError> {
    if let Some(units) = opts.units {
        return Ok(units);
    }
    match pre.find(META_UNITS) {
        Some((text, line)) => Units::parse(text).ok_or_else(|| RecordError::Units {
            at: Location::line(name, line),
            found: text.to_string(),
        }),
        None => Ok(Units::default()),
    }
}

/// Puts the parsed columns in a record: ABA converted to m/s², upward positive. ABA and force
/// samples beyond their physical bounds ([`MAX_ABA_MPS2`], [`MAX_FORCE_KN`]) are refused.
fn assemble(
    cols: Columns,
    table: Table,
    units: Units,
    flip_sign: bool,
    name: &str,
) -> Result<Record, RecordError> {
    let to_mps2 = units.to_mps2();
    let factor = to_mps2 * if flip_sign { -1.0 } else { 1.0 };
    let mut record = Record {
        source: (!name.is_empty()).then(|| PathBuf::from(name)),
        ..Record::default()
    };
    for ((role, col_name), mut values) in cols.roles.iter().zip(cols.names).zip(table.columns) {
        let beyond = |values: &[f64], bound: Bound| {
            check_bound(values, &bound, &col_name, |i| Location {
                name: name.to_string(),
                line: table.lines.line(i),
            })
        };
        match role {
            Role::Time => record.time_s = values,
            Role::Aba(side) => {
                beyond(&values, Bound::aba(units, to_mps2))?;
                for v in &mut values {
                    *v *= factor;
                }
                match side {
                    Side::Left => record.aba_left = Some(values),
                    Side::Right => record.aba_right = Some(values),
                }
            }
            Role::Force(side) => {
                beyond(&values, Bound::FORCE)?;
                match side {
                    Side::Left => record.force_left_kn = Some(values),
                    Side::Right => record.force_right_kn = Some(values),
                }
            }
            Role::Speed => {}
            Role::Extra => record.extra.push((col_name, values)),
        }
    }
    Ok(record)
}

/// A physical bound on a column's magnitude, in the file's units.
pub(crate) struct Bound {
    /// Largest magnitude accepted, in `unit`.
    max: f64,
    unit: &'static str,
    /// Where the bound comes from, for the message.
    why: &'static str,
}

impl Bound {
    pub(crate) const FORCE: Bound = Bound {
        max: MAX_FORCE_KN,
        unit: "kN",
        why: "MAX_FORCE_KN, 25 times the heaviest static wheel load",
    };

    /// [`MAX_ABA_MPS2`] in `units` (`to_mps2` per unit).
    pub(crate) fn aba(units: Units, to_mps2: f64) -> Bound {
        Bound {
            max: MAX_ABA_MPS2 / to_mps2,
            unit: units.as_str(),
            why: "MAX_ABA_G = 5000 g, past any axle-box accelerometer's range",
        }
    }
}

/// Refuses the first value whose magnitude is above the bound; `at(i)` locates value `i`.
pub(crate) fn check_bound(
    values: &[f64],
    bound: &Bound,
    column: &str,
    at: impl Fn(usize) -> Location,
) -> Result<(), RecordError> {
    match values.iter().position(|v| !(v.abs() <= bound.max)) {
        Some(i) => Err(RecordError::OutOfRange {
            at: at(i),
            column: column.to_string(),
            found: values[i],
            bound: bound.max,
            unit: bound.unit,
            why: bound.why,
        }),
        None => Ok(()),
    }
}
