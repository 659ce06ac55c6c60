//! Reading a long record as a stream of blocks: the whole run a recording car logs (minutes
//! or hours), held a block at a time, so memory does not grow with the record and no file size
//! cap applies.
//!
//! The same format and rules as [`crate::read_record`], checked row by row instead of on the
//! whole: every field a finite number, ABA and force within their physical bounds, time
//! strictly increasing with every step within [`STEP_TOLERANCE`] of the nominal step (the
//! median of the first [`NOMINAL_STEPS`] steps, plus the printed resolution) and no gap (a
//! step above [`MAX_STEP_RATIO`] × it). Two things differ, as a long run needs:
//! - a `speed_kmh` column may vary along the record (a train accelerates): each sample keeps
//!   its own speed, checked in range, and the distance is its integral;
//! - a `position_m` or `position_km` column (an odometer, as field recordings have) gives each
//!   sample's distance from the record's first sample, m (its change from the first value).

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

use crate::error::{Location, RecordError};
use crate::header::{Preamble, Role, clean, scan_preamble};
use crate::line_index::{last_byte_line, offset_in, row_line, text_line};
use crate::lines::{Line, Lines};
use crate::limits::{MAX_ABA_MPS2, MAX_STEP_RATIO, STEP_TOLERANCE};
use crate::read::ReadOptions;
use crate::record::META_SPEED;
use crate::rows::last_digit_power;
use crate::side::Side;
use crate::speed::{check_option, check_speed_kmh, resolve_speed};
use crate::text::{TextError, TextReader};
use crate::units::Units;

/// Steps whose median sets the nominal step a stream's time is checked against.
pub const NOMINAL_STEPS: usize = 256;

/// Names of an odometer column and its unit in metres.
const POSITION_COLUMNS: [(&str, f64); 2] = [("position_m", 1.0), ("position_km", 1000.0)];

/// One block of a record stream: consecutive samples, each channel as long as `time_s`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Block {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// ABA per side [left, right], m/s², upward positive (units converted, sign flipped).
    pub aba: [Option<Vec<f64>>; 2],
    /// Each sample's train speed, km/h, from a `speed_kmh` column.
    pub speed_kmh: Option<Vec<f64>>,
    /// Each sample's odometer reading, m (from `position_m` or `position_km`), as written.
    pub odometer_m: Option<Vec<f64>>,
}

impl Block {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when the block holds no sample.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }
}

/// The CSV layer over a record's rows (from the header, or from the first line that is not
/// plain).
type CsvRows = crate::read::RowsFromHeader<TextReader<ChainFile>>;

/// Where the rows come from: split as plain lines while they are ([`Lines`]), else by the CSV
/// layer to the end of the file.
enum Rows {
    Plain(Lines<TextReader<ChainFile>>),
    Csv { reader: Box<CsvRows>, fields: csv::ByteRecord },
    /// Only while a block is read (the rows are taken out) or the plain lines are handed over.
    Switching,
}

/// A record file read block by block (see the module doc).
pub struct RecordStream {
    name: String,
    rows: Rows,
    /// Byte ranges of the current row's fields.
    bounds: Vec<(usize, usize)>,
    /// The current row's values, in column order.
    values: Vec<f64>,
    width: usize,
    /// Column names as written.
    names: Vec<String>,
    /// Column index of time, ABA left/right, speed, odometer (with its metres per unit).
    time: usize,
    aba: [Option<usize>; 2],
    speed: Option<usize>,
    odometer: Option<(usize, f64)>,
    /// Units factor (with the sign flip) from the file's ABA to m/s², and the bound in its units.
    aba_factor: f64,
    aba_bound: f64,
    units: Units,
    force: [Option<usize>; 2],
    metadata: Vec<(String, String)>,
    speed_kmh: Option<f64>,
    /// Checks on the time column: the last time, the first steps, the nominal step once known,
    /// the finest printed resolution (and its power of ten).
    last_time_s: Option<f64>,
    /// The first sample's time, s.
    first_time_s: Option<f64>,
    first_steps: Vec<f64>,
    nominal_step_s: Option<f64>,
    resolution_s: f64,
    finest_power: Option<i32>,
    /// Samples handed out so far.
    samples: usize,
    /// Steps seen before the nominal step was known, checked when it is.
    pending: Vec<(f64, usize)>,
}

impl RecordStream {
    /// Opens a record file and reads its preamble and header. A path that is not a regular
    /// file is refused as [`crate::read_record`] refuses it; the size is not limited.
    ///
    /// # Errors
    /// A missing or unreadable file, and what the preamble and header rules refuse.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<RecordStream, RecordError> {
        Self::open_split(path, opts, true)
    }

    /// [`RecordStream::open`]; `split_plain`: split plain lines without the CSV layer (false
    /// only to test that the two give the same).
    fn open_split(path: &Path, opts: &ReadOptions, split_plain: bool) -> Result<RecordStream, RecordError> {
        let name = path.display().to_string();
        let io_error = |action, source: io::Error| {
            if source.kind() == io::ErrorKind::NotFound {
                RecordError::NotFound { path: path.to_path_buf() }
            } else {
                RecordError::Io { path: path.to_path_buf(), action, source }
            }
        };
        let meta = std::fs::metadata(path).map_err(|e| io_error("read", e))?;
        crate::read::check_regular(path, &meta)?;
        let mut file = crate::read::open_regular(path).map_err(|e| io_error("open", e))?;
        crate::read::check_regular(path, &file.metadata().map_err(|e| io_error("read", e))?)?;
        // CR-only line ends are told from the first piece: a long record is LF or CRLF text.
        let mut head = vec![0u8; 64 * 1024];
        let n = read_full(&mut file, &mut head).map_err(|e| io_error("read", e))?;
        head.truncate(n);
        let cr_only = !head.contains(&b'\n') && head.contains(&b'\r');
        let source = io::Cursor::new(head).chain(file);
        check_option(opts.speed_kmh, &name)?;
        // The chain's first part is the piece already read; TextReader wants one source.
        let mut text = TextReader::new(ChainFile(source), cr_only, u64::MAX);
        let read_error = |e: io::Error| text_error(e, &name);
        let mut pre = scan_preamble(&mut text, &name, read_error)?;
        Self::from_preamble(name, text, &mut pre, opts, split_plain)
    }

    fn from_preamble(name: String, text: TextReader<ChainFile>, pre: &mut Preamble, opts: &ReadOptions, split_plain: bool) -> Result<RecordStream, RecordError> {
        let header_line = pre.header_line;
        let header = pre.header.as_bytes();
        let body = header.strip_suffix(b"\n").unwrap_or(header);
        let body = body.strip_suffix(b"\r").unwrap_or(body);
        let plain_header = split_plain && memchr::memchr2(b'"', b'\r', body).is_none();
        let (rows, cols) = if plain_header {
            // The header alone gives the columns; the rows after it are split as plain lines.
            let (_, cols) = crate::read::header_reader(io::empty(), pre, &name, |e| text_error(e, &name))?;
            (Rows::Plain(Lines::new(text, header_line + 1)), cols)
        } else {
            let (reader, cols) = crate::read::header_reader(text, pre, &name, |e| text_error(e, &name))?;
            (Rows::Csv { reader: Box::new(reader), fields: csv::ByteRecord::new() }, cols)
        };
        let units = crate::read::units_of(opts, pre, &name)?;
        let speed_kmh = resolve_speed(opts.speed_kmh, pre.find(META_SPEED), None, &name)?;
        crate::speed::check_wheel_load(pre.find(crate::record::META_WHEEL_LOAD), &name)?;
        let odometer = cols.names.iter().enumerate().find_map(|(j, n)| {
            POSITION_COLUMNS.iter().find(|(c, _)| n.eq_ignore_ascii_case(c)).map(|&(_, unit)| (j, unit))
        });
        let to_mps2 = units.to_mps2();
        Ok(RecordStream {
            width: cols.names.len(),
            names: cols.names.clone(),
            time: cols.index_of(Role::Time).unwrap_or(0),
            aba: Side::BOTH.map(|s| cols.index_of(Role::Aba(s))),
            force: Side::BOTH.map(|s| cols.index_of(Role::Force(s))),
            speed: if opts.speed_kmh.is_some() { None } else { cols.index_of(Role::Speed) },
            odometer,
            aba_factor: to_mps2 * if opts.flip_sign { -1.0 } else { 1.0 },
            aba_bound: MAX_ABA_MPS2 / to_mps2,
            units,
            metadata: std::mem::take(&mut pre.metadata),
            speed_kmh,
            name,
            rows,
            bounds: Vec::new(),
            values: Vec::new(),
            last_time_s: None,
            first_time_s: None,
            first_steps: Vec::with_capacity(NOMINAL_STEPS),
            nominal_step_s: None,
            resolution_s: f64::INFINITY,
            finest_power: None,
            samples: 0,
            pending: Vec::new(),
        })
    }

    /// The record's name for messages: the path as given.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The `# key = value` lines, in file order.
    pub fn metadata(&self) -> &[(String, String)] {
        &self.metadata
    }

    /// The speed the options or the header give for the whole record, km/h (a `speed_kmh`
    /// column gives one per sample instead, in each [`Block`]).
    pub fn speed_kmh(&self) -> Option<f64> {
        self.speed_kmh
    }

    /// The nominal sample step, s, once the first [`NOMINAL_STEPS`] steps (or the whole
    /// record, when shorter) have been read.
    pub fn step_s(&self) -> Option<f64> {
        self.nominal_step_s
    }

    /// Samples handed out so far.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The next block of at most `max_rows` samples; None at the end of the record.
    ///
    /// # Errors
    /// A row that breaks a rule (see the module doc), naming its line and column.
    pub fn next_block(&mut self, max_rows: usize) -> Result<Option<Block>, RecordError> {
        let mut block = Block {
            time_s: Vec::with_capacity(max_rows),
            aba: self.aba.map(|c| c.map(|_| Vec::with_capacity(max_rows))),
            speed_kmh: self.speed.map(|_| Vec::with_capacity(max_rows)),
            odometer_m: self.odometer.map(|_| Vec::with_capacity(max_rows)),
        };
        let mut bounds = std::mem::take(&mut self.bounds);
        let read = self.fill(&mut block, max_rows, &mut bounds);
        self.bounds = bounds;
        read?;
        if block.is_empty() {
            if self.nominal_step_s.is_none() {
                self.settle_step()?;
            }
            if self.samples == 0 {
                return Err(RecordError::NoData { at: Location::file(&self.name) });
            }
            // The rate over the whole record, as a record read whole is judged (its first
            // steps' mean was known only to the resolution over their count).
            if let (Some(t0), Some(t1)) = (self.first_time_s, self.last_time_s)
                && self.samples >= 2
            {
                let steps = (self.samples - 1) as f64;
                crate::timebase::check_rate((t1 - t0) / steps, self.printed_resolution_s() / steps, &self.name)?;
            }
            // As long as a record read whole must be.
            let span_s = self.first_time_s.zip(self.last_time_s).map_or(0.0, |(t0, t1)| t1 - t0);
            crate::timebase::check_length(self.samples, span_s, &self.name)?;
            return Ok(None);
        }
        Ok(Some(block))
    }

    /// Reads rows into `block` until it holds `max_rows` or the record ends; `bounds` holds each
    /// row's fields' byte ranges.
    fn fill(&mut self, block: &mut Block, max_rows: usize, bounds: &mut Vec<(usize, usize)>) -> Result<(), RecordError> {
        // Taken out for the block (not for each row: the CSV layer's reader is large to move).
        let mut rows = std::mem::replace(&mut self.rows, Rows::Switching);
        let read = self.fill_from(&mut rows, block, max_rows, bounds);
        self.rows = rows;
        read
    }

    fn fill_from(&mut self, rows: &mut Rows, block: &mut Block, max_rows: usize, bounds: &mut Vec<(usize, usize)>) -> Result<(), RecordError> {
        while block.len() < max_rows {
            match rows {
                Rows::Plain(lines) => match lines.next_row() {
                    Ok(Line::Row { text, line }) => {
                        // A row of plain numbers, split and parsed in one pass; else the general
                        // path on its fields, or the CSV layer from this line on.
                        if let Some(power) = crate::number::plain_row(text, &mut self.values, self.time)
                            && self.values.len() == self.width
                        {
                            self.checked(line, Some(power), block)?;
                        } else if crate::lines::split(text, bounds) {
                            self.row(line, text, bounds, block)?;
                        } else {
                            lines.put_back();
                            let Rows::Plain(lines) = std::mem::replace(rows, Rows::Switching) else { unreachable!("matched as plain") };
                            let (rest, line) = lines.into_rest();
                            *rows = Rows::Csv { reader: Box::new(crate::read::rows_reader(rest, line)), fields: csv::ByteRecord::new() };
                        }
                    }
                    Ok(Line::End) => break,
                    Err(e) => return Err(text_error(e, &self.name)),
                },
                Rows::Csv { reader, fields } => match reader.read_byte_record(fields) {
                    Ok(true) => {
                        let line = row_line(reader, fields);
                        bounds.clear();
                        bounds.extend((0..fields.len()).filter_map(|j| fields.range(j)).map(|r| (r.start, r.end)));
                        self.row(line, fields.as_slice(), bounds, block)?;
                    }
                    Ok(false) => break,
                    Err(e) => {
                        let line = last_byte_line(reader);
                        let name = self.name.clone();
                        return Err(crate::rows::csv_error(e, &name, line, |e| text_error(e, &name)));
                    }
                },
                Rows::Switching => unreachable!("rows are put back after every block"),
            }
        }
        Ok(())
    }

    /// Parses and checks one row into `block`: its fields are `text[lo..hi]` for each `(lo, hi)`
    /// of `bounds`; it starts on file line `line`. A row of one blank field (a line of spaces) is
    /// skipped.
    fn row(&mut self, line: usize, text: &[u8], bounds: &[(usize, usize)], block: &mut Block) -> Result<(), RecordError> {
        if let [(lo, hi)] = *bounds
            && text[lo..hi].iter().all(u8::is_ascii_whitespace)
        {
            return Ok(());
        }
        let at = |name: &str| Location::line(name, line);
        if bounds.len() != self.width {
            return Err(RecordError::FieldCount { at: at(&self.name), expected: self.width, found: bounds.len() });
        }
        // Every field must be a number, extra columns included (nothing is silently dropped).
        self.values.clear();
        let mut time_power = None;
        for (j, &field) in bounds.iter().enumerate() {
            let (v, power) = self.value(j, text, field, line)?;
            self.values.push(v);
            if j == self.time {
                time_power = power;
            }
        }
        self.checked(line, time_power, block)
    }

    /// Checks the row whose values `values` holds and puts it in `block`; `time_power`: the power
    /// of ten of the time field's last digit.
    fn checked(&mut self, line: usize, time_power: Option<i32>, block: &mut Block) -> Result<(), RecordError> {
        let at = |name: &str| Location::line(name, line);
        if let Some(p) = time_power
            && self.finest_power.is_none_or(|q| p < q)
        {
            // 10^p grows with p: only a finer power can lower the resolution.
            self.finest_power = Some(p);
            self.resolution_s = self.resolution_s.min(10f64.powi(p));
        }
        for (k, col) in self.aba.iter().enumerate() {
            if let Some(j) = *col {
                let v = self.values[j];
                if !(v.abs() <= self.aba_bound) {
                    return Err(self.out_of_range(j, v, line, self.aba_bound, self.units.as_str(), "MAX_ABA_G = 5000 g, past any axle-box accelerometer's range"));
                }
                block.aba[k].as_mut().expect("a channel per column").push(v * self.aba_factor);
            }
        }
        for &j in self.force.iter().flatten() {
            let v = self.values[j];
            if !(v.abs() <= crate::limits::MAX_FORCE_KN) {
                return Err(self.out_of_range(j, v, line, crate::limits::MAX_FORCE_KN, "kN", "MAX_FORCE_KN, 25 times the heaviest static wheel load"));
            }
        }
        if let Some(j) = self.speed {
            let v = self.values[j];
            if check_speed_kmh(v).is_err() {
                return Err(RecordError::Speed { at: at(&self.name), what: "column speed_kmh".into(), found: crate::error::short(v) });
            }
            let tolerance = 2.0 * crate::limits::SPEED_TOLERANCE;
            if let Some(header_kmh) = self.speed_kmh.filter(|&h| !crate::speed::agrees(v, h, tolerance)) {
                return Err(RecordError::SpeedsDisagree { at: at(&self.name), header_kmh, column_kmh: v, what: "", tolerance });
            }
            block.speed_kmh.as_mut().expect("a speed per column").push(v);
        }
        if let Some((j, unit)) = self.odometer {
            block.odometer_m.as_mut().expect("an odometer per column").push(self.values[j] * unit);
        }
        let t = self.values[self.time];
        self.check_time(t, line)?;
        block.time_s.push(t);
        self.samples += 1;
        Ok(())
    }

    /// The value of field `j` of a row, `row[lo..hi]`, a finite number, and its last digit's power
    /// of ten where it is the time field; else the error naming its column and the line its text
    /// starts on (a quoted field may hold line breaks; the row starts on `line`).
    fn value(&self, j: usize, row: &[u8], (lo, hi): (usize, usize), line: usize) -> Result<(f64, Option<i32>), RecordError> {
        let field = &row[lo..hi];
        if let Some((v, power)) = crate::number::plain(field) {
            return Ok((v, Some(power)));
        }
        let at_byte = |i: usize| Location::line(&self.name, text_line(line, &row[..i]));
        let raw = std::str::from_utf8(field).map_err(|e| RecordError::InvalidUtf8 { at: at_byte(lo + e.valid_up_to()) })?;
        let text = clean(raw);
        let at = || at_byte(lo + offset_in(raw, text));
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok((v, if j == self.time { last_digit_power(text) } else { None })),
            Ok(_) => Err(RecordError::NonFinite { at: at(), column: self.column_name(j), found: text.to_string() }),
            Err(_) => Err(RecordError::NotANumber { at: at(), column: self.column_name(j), found: text.to_string() }),
        }
    }

    fn column_name(&self, j: usize) -> String {
        self.names[j].clone()
    }

    fn out_of_range(&self, j: usize, found: f64, line: usize, bound: f64, unit: &'static str, why: &'static str) -> RecordError {
        RecordError::OutOfRange { at: Location::line(&self.name, line), column: self.column_name(j), found, bound, unit, why }
    }

    /// Time strictly increasing; once the nominal step is known, every step near it.
    fn check_time(&mut self, t: f64, line: usize) -> Result<(), RecordError> {
        // The location is made only for an error (it copies the name).
        let at = || Location::line(&self.name, line);
        if let Some(previous_s) = self.last_time_s {
            if t < previous_s {
                return Err(RecordError::TimeBackwards { at: at(), time_s: t, previous_s });
            }
            if t == previous_s {
                return Err(RecordError::TimeRepeats { at: at(), time_s: t });
            }
            let step = t - previous_s;
            match self.nominal_step_s {
                Some(nominal) => self.check_step(step, nominal, line)?,
                None => {
                    self.first_steps.push(step);
                    self.pending.push((step, line));
                    if self.first_steps.len() == NOMINAL_STEPS {
                        self.settle_step()?;
                    }
                }
            }
        }
        self.first_time_s.get_or_insert(t);
        self.last_time_s = Some(t);
        Ok(())
    }

    /// Sets the nominal step from the first steps and checks them against it.
    fn settle_step(&mut self) -> Result<(), RecordError> {
        if self.first_steps.is_empty() {
            return Ok(());
        }
        let mut steps = std::mem::take(&mut self.first_steps);
        let n = steps.len();
        let mean = steps.iter().sum::<f64>() / n as f64;
        let nominal = *steps.select_nth_unstable_by(n / 2, f64::total_cmp).1;
        self.nominal_step_s = Some(nominal);
        // Gaps and jitter first (a gap among these steps is named as one, not as a rate).
        for (step, line) in std::mem::take(&mut self.pending) {
            self.check_step(step, nominal, line)?;
        }
        // The rate as a record read whole is judged: the mean step of printed times spanning
        // these steps, known to ± their resolution over the steps' count (a 1900 Hz record
        // written to 10 ns has single steps of 526.32 µs, 1899.99 Hz, and reads as 1900).
        crate::timebase::check_rate(mean, self.printed_resolution_s() / n as f64, &self.name)
    }

    /// The time column's finest printed resolution so far, s (0 before any time is read).
    fn printed_resolution_s(&self) -> f64 {
        if self.resolution_s.is_finite() { self.resolution_s } else { 0.0 }
    }

    fn check_step(&self, step_s: f64, nominal_s: f64, line: usize) -> Result<(), RecordError> {
        let at = || Location::line(&self.name, line);
        if step_s > MAX_STEP_RATIO * nominal_s {
            return Err(RecordError::TimeGap { at: at(), step_s, median_s: nominal_s });
        }
        let tolerance_s = STEP_TOLERANCE * nominal_s + self.printed_resolution_s();
        if (step_s - nominal_s).abs() > tolerance_s {
            return Err(RecordError::TimeJitter { at: at(), step_s, mean_s: nominal_s, tolerance_s });
        }
        Ok(())
    }
}

/// Reads until `buf` is full or the input ends; the bytes read.
fn read_full(file: &mut File, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match file.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// The file's first piece (already read) and the rest of it, as one source.
struct ChainFile(io::Chain<io::Cursor<Vec<u8>>, File>);

impl Read for ChainFile {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        self.0.read(out)
    }
}

/// The record's error for an error of its byte source.
fn text_error(e: io::Error, name: &str) -> RecordError {
    match TextError::of(&e) {
        Some(&TextError::InvalidUtf8 { line }) => RecordError::InvalidUtf8 { at: Location::line(name, line) },
        _ => RecordError::Io { path: std::path::PathBuf::from(name), action: "read", source: e },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.csv");
        std::fs::write(&p, text).unwrap();
        (dir, p)
    }

    fn rows(n: usize, dt: f64, row: impl Fn(usize, f64) -> String) -> String {
        (0..n).map(|i| row(i, i as f64 * dt) + "\n").collect()
    }

    fn read_all(p: &Path, opts: &ReadOptions, max_rows: usize) -> Result<Vec<Block>, RecordError> {
        let mut s = RecordStream::open(p, opts)?;
        let mut out = vec![];
        while let Some(b) = s.next_block(max_rows)? {
            out.push(b);
        }
        Ok(out)
    }

    #[test]
    fn blocks_hold_every_row_converted_with_the_speed_and_odometer_columns() {
        let text = format!(
            "# weldcheck-record v1\n# units = g\ntime_s,aba_left,aba_right,speed_kmh,position_km\n{}",
            rows(1000, 1e-4, |i, t| format!("{t:.4},{},{},{},{}", i, -(i as f64), 200.0 + i as f64 * 0.1, 10.0 + i as f64 * 1e-6))
        );
        let (_d, p) = file(&text);
        let blocks = read_all(&p, &ReadOptions { flip_sign: true, ..ReadOptions::default() }, 300).unwrap();
        assert_eq!(blocks.iter().map(Block::len).collect::<Vec<_>>(), [300, 300, 300, 100]);
        let b = &blocks[1];
        assert_eq!(b.time_s[0], 0.03);
        // g to m/s², sign flipped.
        assert!((b.aba[0].as_ref().unwrap()[0] + 300.0 * crate::STANDARD_GRAVITY).abs() < 1e-9);
        // The speed varies by 50 %: each sample keeps its own.
        assert!((b.speed_kmh.as_ref().unwrap()[0] - 230.0).abs() < 1e-9);
        assert!((b.odometer_m.as_ref().unwrap()[0] - 10_000.3).abs() < 1e-6);
    }

    /// A stream must be as long as a record read whole: 5 ms (a 4 ms clip at 25.6 kHz is
    /// refused at its end, 5 ms read).
    #[test]
    fn a_stream_shorter_than_5_ms_is_refused_at_its_end() {
        for (n, short) in [(100, true), (129, false)] {
            let text = format!("time_s,aba_left\n{}", rows(n, 1.0 / 25_600.0, |i, t| format!("{t:.8},{}", i % 7)));
            let (_d, p) = file(&text);
            let got = read_all(&p, &ReadOptions::default(), 64);
            assert_eq!(matches!(got, Err(RecordError::TooShort { .. })), short, "{n} samples: {got:?}");
        }
    }

    #[test]
    fn a_bad_row_is_one_error_naming_its_line() {
        let head = "time_s,aba_left\n";
        let good = rows(2000, 1e-4, |i, t| format!("{t:.4},{i}"));
        let mut lines: Vec<String> = good.lines().map(String::from).collect();
        lines[1500] = "0.1500,x".into();
        let (_d, p) = file(&(head.to_string() + &lines.join("\n") + "\n"));
        let e = read_all(&p, &ReadOptions::default(), 256).unwrap_err().to_string();
        assert!(e.contains("r.csv:1502") && e.contains("aba_left"), "{e}");
        // A time step off the nominal one (the first 256 steps' median), late in the file.
        lines[1500] = "0.15004,1".into();
        let (_d, p) = file(&(head.to_string() + &lines.join("\n") + "\n"));
        let e = read_all(&p, &ReadOptions::default(), 256).unwrap_err();
        assert!(matches!(e, RecordError::TimeJitter { .. }), "{e}");
        // Time running backwards.
        lines[1500] = "0.1400,1".into();
        let (_d, p) = file(&(head.to_string() + &lines.join("\n") + "\n"));
        assert!(matches!(read_all(&p, &ReadOptions::default(), 256).unwrap_err(), RecordError::TimeBackwards { .. }));
        // A speed out of range in a column.
        let (_d, p) = file(&format!("time_s,aba_left,speed_kmh\n{}", rows(100, 1e-4, |i, t| format!("{t:.4},1,{}", if i == 50 { 700 } else { 300 }))));
        let e = read_all(&p, &ReadOptions::default(), 256).unwrap_err().to_string();
        assert!(e.contains("r.csv:52") && e.contains("speed_kmh"), "{e}");
        // A speed column that leaves the header's speed (300 km/h) from row 50 on (by over 10 %: a
        // row, read before the column's mean is known, may lie twice the 5 % from it).
        let (_d, p) = file(&format!("# speed_kmh = 300\ntime_s,aba_left,speed_kmh\n{}", rows(100, 1e-4, |i, t| format!("{t:.4},1,{}", if i >= 50 { 150 } else { 300 }))));
        let e = read_all(&p, &ReadOptions::default(), 256).unwrap_err().to_string();
        assert!(e.contains("r.csv:53") && e.contains("reads 150 km/h where the metadata speed_kmh says 300 km/h"), "{e}");
        // Header only.
        let (_d, p) = file(head);
        assert!(matches!(read_all(&p, &ReadOptions::default(), 256).unwrap_err(), RecordError::NoData { .. }));
    }

    /// A record's text with the quirks other tools write, drawn from `seed`: LF, CRLF or mixed
    /// line ends, spaces and tabs around numbers, exponents, '+' signs, blank, blank-looking and
    /// `#` lines among the rows, now and then a quoted field (the CSV layer reads from there on,
    /// one over two lines among them) and, in some files, a field that is not a finite number.
    fn odd_text(seed: u64) -> String {
        let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407) | 1;
        let mut draw = move |n: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state % n
        };
        let ends = draw(3);
        let mut text = String::from("# weldcheck-record v1\n# speed_kmh = 200\n");
        let end = |draw: &mut dyn FnMut(u64) -> u64| match ends {
            0 => "\n",
            1 => "\r\n",
            _ if draw(2) == 0 => "\n",
            _ => "\r\n",
        };
        let header = ["time_s,aba_left,aba_right", " time_s , aba_left,aba_right "][draw(2) as usize];
        text += header;
        text += end(&mut draw);
        let bad_row = if draw(2) == 0 { Some(300 + draw(400)) } else { None };
        for i in 0..800u64 {
            let t = i as f64 * 1e-4;
            let time = match draw(6) {
                0 => format!(" {t:.6}"),
                1 => format!("+{t:.6}"),
                2 => format!("{t:.7e}"),
                _ => format!("{t:.6}"),
            };
            let value = |k: u64, draw: &mut dyn FnMut(u64) -> u64| {
                let x = ((i * 7 + k * 13) % 97) as f64 * 0.37 - 17.0;
                match draw(9) {
                    0 => format!("{x:e}"),
                    1 => format!("{x:+.4}"),
                    2 => format!("  {x:.4}\t"),
                    3 => format!("{:.3E}", x * 1e3),
                    4 if draw(20) == 0 => format!(" \"{x:.4}\""),
                    5 if draw(40) == 0 => format!("\"{x:.2}\n\""),
                    _ => format!("{x:.4}"),
                }
            };
            let mut row = format!("{time},{},{}", value(0, &mut draw), value(1, &mut draw));
            if Some(i) == bad_row {
                row = format!("{time},{},{}", ["x", "nan", "inf", "-1e400", "1.2.3", "NaN", " "][draw(7) as usize], value(1, &mut draw));
            }
            text += &row;
            text += end(&mut draw);
            match draw(40) {
                0 => text += "",
                1 => text += "   ",
                2 => text += "# a note, \"quoted\"",
                _ => continue,
            }
            text += end(&mut draw);
        }
        text
    }

    /// Every sample's bits, or the error as shown.
    fn samples(p: &Path, split_plain: bool) -> Result<Vec<[u64; 3]>, String> {
        let mut s = RecordStream::open_split(p, &ReadOptions::default(), split_plain).map_err(|e| e.to_string())?;
        let mut out = vec![];
        while let Some(b) = s.next_block(97).map_err(|e| e.to_string())? {
            let [l, r] = &b.aba;
            for i in 0..b.len() {
                out.push([b.time_s[i].to_bits(), l.as_ref().unwrap()[i].to_bits(), r.as_ref().unwrap()[i].to_bits()]);
            }
        }
        Ok(out)
    }

    #[test]
    fn plain_lines_split_without_the_csv_layer_read_as_it_and_as_the_whole_file_reader() {
        let (mut read, mut refused) = (0, 0);
        for seed in 0..60 {
            let text = odd_text(seed);
            let (_d, p) = file(&text);
            let fast = samples(&p, true);
            assert_eq!(fast, samples(&p, false), "seed {seed}");
            let whole = crate::read_record(&p, &ReadOptions::default());
            match (&fast, whole) {
                (Ok(fast), Ok(whole)) => {
                    read += 1;
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(fast.iter().map(|s| s[0]).collect::<Vec<_>>(), bits(&whole.time_s), "seed {seed}");
                    assert_eq!(fast.iter().map(|s| s[1]).collect::<Vec<_>>(), bits(whole.aba_left.as_ref().unwrap()), "seed {seed}");
                    assert_eq!(fast.iter().map(|s| s[2]).collect::<Vec<_>>(), bits(whole.aba_right.as_ref().unwrap()), "seed {seed}");
                }
                (Err(fast), Err(whole)) => {
                    refused += 1;
                    assert_eq!(fast, &whole.to_string(), "seed {seed}");
                }
                (fast, whole) => panic!("seed {seed}: the stream gives {fast:?}, the whole-file reader {whole:?}"),
            }
        }
        // Both kinds were drawn.
        assert!(read > 10 && refused > 10, "{read} read, {refused} refused");
    }
}
