//! A shard of a training set as one Parquet file: one row per record, the labels as typed
//! columns, the samples as `list<double>` columns and the record's metadata as a
//! `map<string, string>`; the shard's identity ([`ShardInfo`]) and `set.json` as the file's
//! key-value metadata. The schema is [`SCHEMA`] (documented in `docs/training-sets.md`).
//!
//! Written through [`ShardWriter`] a row group at a time (so a shard never needs all its
//! records in memory), into a temporary file renamed into place at the end; same records,
//! same bytes. Read through [`ShardReader`] a row group at a time; each row becomes the
//! [`Record`] its CSV file would read as ([`record_from_columns`]).

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::Compression;
use parquet::column::reader::ColumnReader;
use parquet::column::writer::ColumnWriter;
use parquet::data_type::{ByteArray, ByteArrayType, DataType, DoubleType, Int64Type};
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, RowGroupReader};
use parquet::file::serialized_reader::SerializedFileReader;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::parser::parse_message_type;
use parquet::schema::types::SchemaDescriptor;
use weldcheck_record::{AtomicFile, ReadOptions, Record, record_from_columns};

use crate::error::SetFileError;
use crate::labels::Labels;
use crate::shard::ShardInfo;

/// Records a row group holds: a few MB of samples, the unit a reader decodes at once.
pub const ROW_GROUP_RECORDS: usize = 256;

/// The layout of a shard, in Parquet's message syntax.
pub const SCHEMA: &str = "message weldcheck_record {
  required binary name (STRING);
  required int64 index;
  required binary class (STRING);
  required binary side (STRING);
  required double left_delta_mm;
  required double right_delta_mm;
  required double left_lambda_m;
  required double right_lambda_m;
  required double speed_kmh;
  required double max_force_left_kn;
  required double max_force_right_kn;
  required double noise_rms_mps2;
  required double load_factor;
  required double sample_rate_hz;
  required group time_s (LIST) { repeated group list { required double element; } }
  optional group aba_left (LIST) { repeated group list { required double element; } }
  optional group aba_right (LIST) { repeated group list { required double element; } }
  optional group force_left_kn (LIST) { repeated group list { required double element; } }
  optional group force_right_kn (LIST) { repeated group list { required double element; } }
  required group metadata (MAP) { repeated group key_value { required binary key (STRING); required binary value (STRING); } }
}";

/// The file's key-value metadata names its layout with this key and value.
pub const FORMAT_KEY: &str = "weldcheck.format";
pub const FORMAT: &str = "weldcheck-set-parquet v1";
/// Prefix of the [`ShardInfo`] keys (`weldcheck.seed`, …).
pub const INFO_PREFIX: &str = "weldcheck.";
/// Key of the `set.json` text.
pub const SET_KEY: &str = "weldcheck.set";

/// The label columns of type double, in schema order, with their values.
fn label_doubles(l: &Labels) -> [f64; 10] {
    [
        l.delta_mm[0],
        l.delta_mm[1],
        l.lambda_m[0],
        l.lambda_m[1],
        l.speed_kmh,
        l.max_force_kn[0],
        l.max_force_kn[1],
        l.noise_rms_mps2,
        l.load_factor,
        l.sample_rate_hz,
    ]
}

/// Leaf columns before the label doubles (name, index, class, side).
const FIRST_DOUBLE: usize = 4;
/// The first sample column (time_s), after the label doubles.
const FIRST_CHANNEL: usize = FIRST_DOUBLE + 10;
/// The metadata key column, after the five channels; the value column follows.
const META_KEY: usize = FIRST_CHANNEL + 5;

fn schema() -> Arc<parquet::schema::types::Type> {
    Arc::new(parse_message_type(SCHEMA).expect("SCHEMA is valid Parquet message syntax"))
}

/// The channels of a record, in schema order.
fn channels(r: &Record) -> [Option<&[f64]>; 5] {
    [Some(&r.time_s[..]), r.aba_left.as_deref(), r.aba_right.as_deref(), r.force_left_kn.as_deref(), r.force_right_kn.as_deref()]
}

/// Writes one shard file, a row group at a time, whole or not at all.
pub struct ShardWriter {
    path: PathBuf,
    writer: SerializedFileWriter<AtomicFile>,
    rows: u64,
}

impl ShardWriter {
    /// Starts the shard at `path` (a temporary file until [`ShardWriter::finish`]).
    ///
    /// # Errors
    /// The folder is not writable.
    pub fn create(path: &Path, info: &ShardInfo, set_json: &str) -> Result<ShardWriter, SetFileError> {
        let mut kv = vec![KeyValue::new(FORMAT_KEY.into(), FORMAT.to_string())];
        kv.extend(info.pairs().into_iter().map(|(k, v)| KeyValue::new(format!("{INFO_PREFIX}{k}"), v)));
        kv.push(KeyValue::new(SET_KEY.into(), set_json.to_string()));
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata(Some(kv))
            .build();
        let file = AtomicFile::create(path)?;
        let writer = SerializedFileWriter::new(file, schema(), Arc::new(props)).map_err(|e| write_error(path, e))?;
        Ok(ShardWriter { path: path.to_path_buf(), writer, rows: 0 })
    }

    /// Writes `rows` as one row group. Each record should be as read back from its CSV text
    /// (the generator's records are), so both forms give the same record.
    ///
    /// # Errors
    /// The disk is full, or a record has no ABA channel.
    pub fn write_group(&mut self, rows: &[(Record, Labels)]) -> Result<(), SetFileError> {
        let fail = |e| write_error(&self.path, e);
        let mut group = self.writer.next_row_group().map_err(fail)?;
        let mut leaf = 0;
        while let Some(mut column) = group.next_column().map_err(fail)? {
            write_leaf(column.untyped(), leaf, rows).map_err(fail)?;
            column.close().map_err(fail)?;
            leaf += 1;
        }
        group.close().map_err(fail)?;
        self.rows += rows.len() as u64;
        Ok(())
    }

    /// Writes the footer and renames the file into place; returns the rows written.
    ///
    /// # Errors
    /// The disk is full.
    pub fn finish(self) -> Result<u64, SetFileError> {
        let file = self.writer.into_inner().map_err(|e| write_error(&self.path, e))?;
        file.commit()?;
        Ok(self.rows)
    }
}

fn write_error(path: &Path, source: ParquetError) -> SetFileError {
    SetFileError::Write { path: path.to_path_buf(), source }
}

fn strings<'a>(values: impl Iterator<Item = &'a str>) -> Vec<ByteArray> {
    values.map(ByteArray::from).collect()
}

/// Writes leaf column `leaf` (schema order) of `rows`.
fn write_leaf(column: &mut ColumnWriter<'_>, leaf: usize, rows: &[(Record, Labels)]) -> Result<usize, ParquetError> {
    match (leaf, column) {
        (0, ColumnWriter::ByteArrayColumnWriter(w)) => w.write_batch(&strings(rows.iter().map(|(_, l)| l.name.as_str())), None, None),
        (1, ColumnWriter::Int64ColumnWriter(w)) => {
            let v: Vec<i64> = rows.iter().map(|(_, l)| l.index as i64).collect();
            w.write_batch(&v, None, None)
        }
        (2, ColumnWriter::ByteArrayColumnWriter(w)) => w.write_batch(&strings(rows.iter().map(|(_, l)| l.class.as_str())), None, None),
        (3, ColumnWriter::ByteArrayColumnWriter(w)) => w.write_batch(&strings(rows.iter().map(|(_, l)| l.side.as_str())), None, None),
        (FIRST_DOUBLE..FIRST_CHANNEL, ColumnWriter::DoubleColumnWriter(w)) => {
            let v: Vec<f64> = rows.iter().map(|(_, l)| label_doubles(l)[leaf - FIRST_DOUBLE]).collect();
            w.write_batch(&v, None, None)
        }
        (FIRST_CHANNEL..META_KEY, ColumnWriter::DoubleColumnWriter(w)) => {
            let k = leaf - FIRST_CHANNEL;
            let lists: Vec<Option<&[f64]>> = rows.iter().map(|(r, _)| channels(r)[k]).collect();
            let (values, def, rep) = list_levels(&lists, k > 0);
            w.write_batch(&values, Some(&def), Some(&rep))
        }
        (META_KEY | 20, ColumnWriter::ByteArrayColumnWriter(w)) => {
            let lists: Vec<Vec<ByteArray>> = rows
                .iter()
                .map(|(r, _)| strings(r.metadata.iter().map(|(k, v)| if leaf == META_KEY { k.as_str() } else { v.as_str() })))
                .collect();
            let (values, def, rep) = list_levels(&lists.iter().map(|l| Some(&l[..])).collect::<Vec<_>>(), false);
            w.write_batch(&values, Some(&def), Some(&rep))
        }
        _ => Err(ParquetError::General(format!("leaf column {leaf} of an unexpected type"))),
    }
}

/// The values and the definition and repetition levels of a list column with required
/// elements: definition 0 is a null list (`optional` columns only), one below the top an empty
/// list, the top an element; repetition 0 starts a row.
fn list_levels<T: Clone>(lists: &[Option<&[T]>], optional: bool) -> (Vec<T>, Vec<i16>, Vec<i16>) {
    let top = if optional { 2 } else { 1 };
    let (mut values, mut def, mut rep) = (Vec::new(), Vec::new(), Vec::new());
    for list in lists {
        match list {
            None => {
                def.push(0);
                rep.push(0);
            }
            Some([]) => {
                def.push(top - 1);
                rep.push(0);
            }
            Some(items) => {
                values.extend_from_slice(items);
                def.extend(std::iter::repeat_n(top, items.len()));
                rep.push(0);
                rep.extend(std::iter::repeat_n(1, items.len() - 1));
            }
        }
    }
    (values, def, rep)
}

/// A file read at explicit offsets (`pread`), so that row groups can be read from several
/// threads at once: parquet's own reader for `File` seeks a shared file position, and two
/// threads reading one shard would read each other's bytes.
struct Positional(Arc<File>);

/// A reader of a [`Positional`] file from an offset on.
struct PositionalRead {
    file: Arc<File>,
    offset: u64,
}

#[cfg(unix)]
fn read_at(file: &File, buf: &mut [u8], offset: u64) -> std::io::Result<usize> {
    std::os::unix::fs::FileExt::read_at(file, buf, offset)
}

#[cfg(windows)]
fn read_at(file: &File, buf: &mut [u8], offset: u64) -> std::io::Result<usize> {
    std::os::windows::fs::FileExt::seek_read(file, buf, offset)
}

impl std::io::Read for PositionalRead {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = read_at(&self.file, buf, self.offset)?;
        self.offset += n as u64;
        Ok(n)
    }
}

impl parquet::file::reader::Length for Positional {
    fn len(&self) -> u64 {
        self.0.metadata().map_or(0, |m| m.len())
    }
}

impl parquet::file::reader::ChunkReader for Positional {
    type T = PositionalRead;

    fn get_read(&self, start: u64) -> Result<PositionalRead, ParquetError> {
        Ok(PositionalRead { file: self.0.clone(), offset: start })
    }

    fn get_bytes(&self, start: u64, length: usize) -> Result<bytes::Bytes, ParquetError> {
        let mut buffer = Vec::with_capacity(length);
        let read = std::io::Read::read_to_end(&mut std::io::Read::take(self.get_read(start)?, length as u64), &mut buffer)?;
        if read != length {
            return Err(ParquetError::EOF(format!("expected to read {length} bytes at {start}, read only {read}")));
        }
        Ok(buffer.into())
    }
}

/// Reads a shard file a row group at a time (row groups from several threads at once).
pub struct ShardReader {
    path: PathBuf,
    reader: SerializedFileReader<Positional>,
    info: ShardInfo,
    set_json: Option<String>,
}

impl ShardReader {
    /// Opens a shard and reads its footer: its layout must be [`SCHEMA`] and its key-value
    /// metadata must name [`FORMAT`] and the shard.
    ///
    /// # Errors
    /// An unreadable file, one that is not Parquet or is damaged (truncated, say), or a
    /// Parquet file of another layout; each names the file.
    pub fn open(path: &Path) -> Result<ShardReader, SetFileError> {
        let file = File::open(path).map_err(|source| SetFileError::Io { path: path.to_path_buf(), action: "open", source })?;
        let reader = SerializedFileReader::new(Positional(Arc::new(file))).map_err(|source| SetFileError::Parquet { path: path.to_path_buf(), source })?;
        let not_shard = |what: String| SetFileError::NotAShard { path: path.to_path_buf(), what };
        let meta = reader.metadata().file_metadata();
        let kv = meta.key_value_metadata().map(Vec::as_slice).unwrap_or(&[]);
        let get = |key: &str| kv.iter().find(|p| p.key == key).and_then(|p| p.value.as_deref());
        if get(FORMAT_KEY) != Some(FORMAT) {
            return Err(not_shard(format!("key-value metadata {FORMAT_KEY} is {:?}, expected {FORMAT:?}", get(FORMAT_KEY).unwrap_or(""))));
        }
        if let Some(what) = layout_difference(meta.schema_descr()) {
            return Err(not_shard(what));
        }
        let info = ShardInfo::from_pairs(|k| get(&format!("{INFO_PREFIX}{k}")))
            .map_err(&not_shard)?
            .ok_or_else(|| not_shard("no seed, shard, shards, count or generator in its key-value metadata".into()))?;
        let set_json = get(SET_KEY).map(str::to_string);
        Ok(ShardReader { path: path.to_path_buf(), reader, info, set_json })
    }

    /// What the shard says of itself.
    pub fn info(&self) -> &ShardInfo {
        &self.info
    }

    /// The `set.json` text the shard was made with.
    pub fn set_json(&self) -> Option<&str> {
        self.set_json.as_deref()
    }

    /// Row groups in the file.
    /// The shard's file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn groups(&self) -> usize {
        self.reader.num_row_groups()
    }

    /// Records in the file.
    pub fn rows(&self) -> u64 {
        self.reader.metadata().file_metadata().num_rows().max(0) as u64
    }

    /// The name of a row in messages: `FILE.parquet#rec_000123`.
    pub fn row_name(&self, labels: &Labels) -> String {
        format!("{}#{}", self.path.display(), labels.name)
    }

    /// Reads row group `group`: each row as the record and labels it holds, or the reason it
    /// is not a record (named `FILE.parquet#rec_000123`); `opts` as for a CSV record.
    ///
    /// # Errors
    /// A damaged row group, naming the file.
    pub fn read_group(&self, group: usize, opts: &ReadOptions) -> Result<Vec<Result<(Record, Labels), SetFileError>>, SetFileError> {
        let damaged = |source| SetFileError::Parquet { path: self.path.clone(), source };
        let rg = self.reader.get_row_group(group).map_err(damaged)?;
        let n = rg.metadata().num_rows().max(0) as usize;
        let text = |leaf| read_plain::<ByteArrayType>(&*rg, leaf, n).map_err(damaged);
        let (names, classes, sides) = (text(0)?, text(2)?, text(3)?);
        let index = read_plain::<Int64Type>(&*rg, 1, n).map_err(damaged)?;
        let mut doubles = Vec::with_capacity(10);
        for leaf in FIRST_DOUBLE..FIRST_CHANNEL {
            doubles.push(read_plain::<DoubleType>(&*rg, leaf, n).map_err(damaged)?);
        }
        let mut lists = Vec::with_capacity(5);
        for (k, leaf) in (FIRST_CHANNEL..META_KEY).enumerate() {
            lists.push(read_lists::<DoubleType>(&*rg, leaf, n, k > 0).map_err(damaged)?);
        }
        let keys = read_lists::<ByteArrayType>(&*rg, META_KEY, n, false).map_err(damaged)?;
        let values = read_lists::<ByteArrayType>(&*rg, META_KEY + 1, n, false).map_err(damaged)?;
        let mut channels: Vec<_> = lists.into_iter().map(Vec::into_iter).collect();
        let mut meta = keys.into_iter().zip(values);
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let name = names[i].as_utf8().unwrap_or("<not UTF-8>").to_string();
            let labels = Labels {
                name,
                index: index[i].max(0) as u64,
                class: classes[i].as_utf8().unwrap_or("").to_string(),
                side: sides[i].as_utf8().unwrap_or("").to_string(),
                delta_mm: [doubles[0][i], doubles[1][i]],
                lambda_m: [doubles[2][i], doubles[3][i]],
                speed_kmh: doubles[4][i],
                max_force_kn: [doubles[5][i], doubles[6][i]],
                noise_rms_mps2: doubles[7][i],
                load_factor: doubles[8][i],
                sample_rate_hz: doubles[9][i],
            };
            let mut next = || channels.iter_mut().map(|c| c.next().flatten()).collect::<Vec<_>>();
            let [time_s, aba_left, aba_right, force_left_kn, force_right_kn]: [Option<Vec<f64>>; 5] =
                next().try_into().expect("five channels");
            let (k, v) = meta.next().unwrap_or_default();
            out.push(self.row(labels, time_s, [aba_left, aba_right, force_left_kn, force_right_kn], (k, v), opts));
        }
        Ok(out)
    }

    fn row(
        &self,
        labels: Labels,
        time_s: Option<Vec<f64>>,
        [aba_left, aba_right, force_left_kn, force_right_kn]: [Option<Vec<f64>>; 4],
        (keys, values): (Option<Vec<ByteArray>>, Option<Vec<ByteArray>>),
        opts: &ReadOptions,
    ) -> Result<(Record, Labels), SetFileError> {
        let name = self.row_name(&labels);
        let bad = |what: &str| SetFileError::BadRow { name: name.clone(), what: what.to_string() };
        let text = |b: &ByteArray| b.as_utf8().map(str::to_string).map_err(|_| bad("metadata not UTF-8"));
        let (keys, values) = (keys.unwrap_or_default(), values.unwrap_or_default());
        if keys.len() != values.len() {
            return Err(bad("metadata keys and values of different lengths"));
        }
        let metadata = keys.iter().zip(&values).map(|(k, v)| Ok((text(k)?, text(v)?))).collect::<Result<Vec<_>, SetFileError>>()?;
        let raw = Record {
            metadata,
            time_s: time_s.ok_or_else(|| bad("no time_s"))?,
            aba_left,
            aba_right,
            force_left_kn,
            force_right_kn,
            ..Record::default()
        };
        let record = record_from_columns(raw, &name, opts)?;
        Ok((record, labels))
    }
}

/// The first way a file's layout differs from [`SCHEMA`], if any.
fn layout_difference(found: &SchemaDescriptor) -> Option<String> {
    let expected = SchemaDescriptor::new(schema());
    if found.num_columns() != expected.num_columns() {
        return Some(format!("{} leaf columns, expected {}", found.num_columns(), expected.num_columns()));
    }
    (0..expected.num_columns()).find_map(|i| {
        let (f, e) = (found.column(i), expected.column(i));
        let same = f.path() == e.path()
            && f.physical_type() == e.physical_type()
            && f.max_def_level() == e.max_def_level()
            && f.max_rep_level() == e.max_rep_level();
        (!same).then(|| format!("column {} is {} {:?}, expected {} {:?}", i + 1, f.path(), f.physical_type(), e.path(), e.physical_type()))
    })
}

fn typed<T: DataType>(rg: &dyn RowGroupReader, leaf: usize) -> Result<parquet::column::reader::ColumnReaderImpl<T>, ParquetError> {
    let column: ColumnReader = rg.get_column_reader(leaf)?;
    T::get_column_reader(column).ok_or_else(|| ParquetError::General(format!("leaf column {leaf} of an unexpected type")))
}

/// The `rows` values of a required, not repeated column.
fn read_plain<T: DataType>(rg: &dyn RowGroupReader, leaf: usize, rows: usize) -> Result<Vec<T::T>, ParquetError> {
    let mut reader = typed::<T>(rg, leaf)?;
    let mut values = Vec::with_capacity(rows);
    while values.len() < rows {
        let (read, _, _) = reader.read_records(rows - values.len(), None, None, &mut values)?;
        if read == 0 {
            break;
        }
    }
    if values.len() != rows {
        return Err(ParquetError::General(format!("leaf column {leaf} holds {} values for {rows} rows", values.len())));
    }
    Ok(values)
}

/// The `rows` lists of a list column with required elements (see [`list_levels`]).
fn read_lists<T: DataType>(rg: &dyn RowGroupReader, leaf: usize, rows: usize, optional: bool) -> Result<Vec<Option<Vec<T::T>>>, ParquetError>
where
    T::T: Clone,
{
    let mut reader = typed::<T>(rg, leaf)?;
    let (mut values, mut def, mut rep) = (Vec::new(), Vec::new(), Vec::new());
    let mut read = 0;
    while read < rows {
        let (records, _, _) = reader.read_records(rows - read, Some(&mut def), Some(&mut rep), &mut values)?;
        if records == 0 {
            break;
        }
        read += records;
    }
    let top = if optional { 2 } else { 1 };
    let mismatch = || ParquetError::General(format!("leaf column {leaf}: levels and values do not match"));
    if def.len() != rep.len() {
        return Err(mismatch());
    }
    let mut out: Vec<Option<Vec<T::T>>> = Vec::with_capacity(rows);
    let mut items = values.into_iter();
    for (&d, &r) in def.iter().zip(&rep) {
        if r == 0 {
            out.push(match d {
                0 if optional => None,
                d if d == top - 1 => Some(Vec::new()),
                _ => Some(Vec::with_capacity(1024)),
            });
        }
        if d == top {
            let list = out.last_mut().and_then(Option::as_mut).ok_or_else(mismatch)?;
            list.push(items.next().ok_or_else(mismatch)?);
        }
    }
    if out.len() != rows || items.next().is_some() {
        return Err(mismatch());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use weldcheck_record::{Units, parse_record};

    /// A record as its CSV text reads: 600 samples (30 ms) at 20 kHz, both ABA channels, a force.
    fn csv_text() -> String {
        let mut text = "# weldcheck-record v1\n# speed_kmh = 300\n# units = m/s^2\n# label.class = smooth\ntime_s,aba_left,aba_right,force_left_kn\n".to_string();
        for i in 0..600 {
            let t = i as f64 / 20_000.0;
            text.push_str(&format!("{t:.8},{:.4},{:.4},{:.4}\n", (i as f64 * 0.3).sin() * 50.0, -1.25 * i as f64, 80.0 + 0.01 * i as f64));
        }
        text
    }

    fn labels(index: u64) -> Labels {
        Labels {
            name: Labels::name_of(index),
            index,
            class: "smooth".into(),
            side: "none".into(),
            delta_mm: [0.0, -0.1],
            lambda_m: [0.5, 0.6],
            speed_kmh: 300.0,
            max_force_kn: [90.0, 91.0],
            noise_rms_mps2: 2.0,
            load_factor: 1.1,
            sample_rate_hz: 20_000.0,
        }
    }

    #[test]
    fn a_record_reads_back_as_its_csv_file_reads() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("set.parquet");
        let info = ShardInfo { generator: "weldcheck test".into(), seed: 3, shard: 0, shards: 1, count: 3 };
        let text = csv_text();
        let rec = parse_record(&text, "", &ReadOptions::default()).unwrap();
        let mut writer = ShardWriter::create(&path, &info, "{}").unwrap();
        writer.write_group(&[(rec.clone(), labels(0)), (rec.clone(), labels(1))]).unwrap();
        writer.write_group(&[(rec.clone(), labels(2))]).unwrap();
        assert_eq!(writer.finish().unwrap(), 3);
        let reader = ShardReader::open(&path).unwrap();
        assert_eq!((reader.info(), reader.set_json(), reader.groups(), reader.rows()), (&info, Some("{}"), 2, 3));
        // With and without options, the same record as the CSV text gives.
        let flipped = ReadOptions { flip_sign: true, units: Some(Units::G), speed_kmh: Some(250.0), ..ReadOptions::default() };
        for opts in [ReadOptions::default(), flipped] {
            let expected = parse_record(&text, "", &opts).unwrap();
            let rows: Vec<_> = (0..2).flat_map(|g| reader.read_group(g, &opts).unwrap()).map(Result::unwrap).collect();
            for (i, (mut back, l)) in rows.into_iter().enumerate() {
                assert_eq!(l, labels(i as u64));
                assert_eq!(back.name(), format!("{}#rec_00000{i}", path.display()));
                back.source = None;
                assert_eq!(back, expected);
            }
        }
    }

    /// Row groups read from several threads at once each read their own bytes.
    #[test]
    fn row_groups_read_at_once_from_threads() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("set.parquet");
        let info = ShardInfo { generator: "weldcheck test".into(), seed: 3, shard: 0, shards: 1, count: 64 };
        let rec = parse_record(&csv_text(), "", &ReadOptions::default()).unwrap();
        let mut writer = ShardWriter::create(&path, &info, "{}").unwrap();
        for g in 0..8 {
            let rows: Vec<_> = (0..8).map(|i| (rec.clone(), labels(8 * g + i))).collect();
            writer.write_group(&rows).unwrap();
        }
        writer.finish().unwrap();
        let reader = ShardReader::open(&path).unwrap();
        std::thread::scope(|s| {
            for t in 0..8 {
                let (reader, rec) = (&reader, &rec);
                s.spawn(move || {
                    for round in 0..10 {
                        let g = (t + round) % 8;
                        for (i, row) in reader.read_group(g, &ReadOptions::default()).unwrap().into_iter().enumerate() {
                            let (back, l) = row.unwrap();
                            assert_eq!(l.index, (8 * g + i) as u64);
                            assert_eq!(back.time_s, rec.time_s);
                        }
                    }
                });
            }
        });
    }

    /// A row holds what its CSV file would be refused for (a 1e200 ABA sample, a 700 km/h
    /// speed): refused as that file is, naming the row and the column or key; the other rows
    /// read.
    #[test]
    fn a_row_beyond_the_readers_bounds_is_refused_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("set.parquet");
        let info = ShardInfo { generator: "weldcheck test".into(), seed: 3, shard: 0, shards: 1, count: 3 };
        let rec = parse_record(&csv_text(), "", &ReadOptions::default()).unwrap();
        let mut huge = rec.clone();
        huge.aba_left.as_mut().unwrap()[5] = 1e200;
        let mut fast = rec.clone();
        fast.set_meta("speed_kmh", 700);
        let mut writer = ShardWriter::create(&path, &info, "{}").unwrap();
        writer.write_group(&[(rec, labels(0)), (huge, labels(1)), (fast, labels(2))]).unwrap();
        writer.finish().unwrap();
        let rows = ShardReader::open(&path).unwrap().read_group(0, &ReadOptions::default()).unwrap();
        assert!(rows[0].is_ok());
        let e = |i: usize| rows[i].as_ref().err().expect("refused").to_string();
        let name = |i: usize| format!("{}#rec_00000{i}", path.display());
        assert!(e(1).starts_with(&format!("{}: column aba_left: 1.000e200 m/s^2 is beyond the physical bound", name(1))), "{}", e(1));
        assert!(e(2).starts_with(&format!("{}: metadata speed_kmh: expected a speed > 0 km/h and at most 600 km/h", name(2))), "{}", e(2));
    }

    #[test]
    fn a_truncated_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("set.parquet");
        let info = ShardInfo { generator: "weldcheck test".into(), seed: 3, shard: 0, shards: 1, count: 1 };
        let rec = parse_record(&csv_text(), "", &ReadOptions::default()).unwrap();
        let mut writer = ShardWriter::create(&path, &info, "{}").unwrap();
        writer.write_group(&[(rec, labels(0))]).unwrap();
        writer.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 100]).unwrap();
        let e = ShardReader::open(&path).err().unwrap().to_string();
        assert!(e.starts_with(&format!("{}: not a readable Parquet file", path.display())) && !e.contains('\n'), "{e}");
    }

    #[test]
    fn list_levels_mark_rows_empty_and_null() {
        let a = [1.0, 2.0];
        let (v, d, r) = list_levels(&[Some(&a[..]), Some(&[][..]), None, Some(&a[..1])], true);
        assert_eq!(v, vec![1.0, 2.0, 1.0]);
        assert_eq!(d, vec![2, 2, 1, 0, 2]);
        assert_eq!(r, vec![0, 1, 0, 0, 0]);
    }
}
