//! Reading a generated training set into labelled samples: CSV (manifests and a file per
//! record) or Parquet (a file per shard), checked to be one whole set first.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::Deserialize;
use weldcheck_record::{ReadOptions, Record, excerpt, read_record};
use weldcheck_set::parquet::ShardReader;
use weldcheck_set::{Found, SetInfo, ShardInfo, check_complete, read_set_info};

use crate::error::DetectError;
use crate::evaluate::RecordInfo;
use crate::features::matched::{Example, FilterBank, Matched, Trace};
use crate::features::{extract, matched_input, set_matched};
use crate::impact::ImpactOptions;
use crate::label::{Class, DefectSide, Label};
use crate::model::{Model, Prediction, Sample};

/// The manifest files of a set: `manifest.csv`, or else every `manifest_K_of_N.csv` (shards);
/// none when the folder holds none.
pub fn manifest_files(dir: &Path) -> Result<Vec<PathBuf>, DetectError> {
    let single = dir.join("manifest.csv");
    if single.is_file() {
        return Ok(vec![single]);
    }
    Ok(files_where(dir, |n| n.starts_with("manifest_") && n.ends_with(".csv"))?)
}

/// The Parquet shards of a set: every `*.parquet` file of the folder, sorted.
pub fn parquet_files(dir: &Path) -> Result<Vec<PathBuf>, DetectError> {
    files_where(dir, |n| n.to_ascii_lowercase().ends_with(".parquet"))
}

fn files_where(dir: &Path, keep: impl Fn(&str) -> bool) -> Result<Vec<PathBuf>, DetectError> {
    let rd = std::fs::read_dir(dir).map_err(|e| DetectError::Training(format!("{}: cannot read folder: {e}", dir.display())))?;
    let mut v: Vec<PathBuf> =
        rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(&keep)).collect();
    v.sort();
    Ok(v)
}

/// One manifest row.
#[derive(Clone, Debug)]
pub struct Row {
    pub file: String,
    pub label: Label,
    pub delta_mm: [f64; 2],
    pub lambda_m: [f64; 2],
    pub speed_kmh: f64,
}

/// The label of a class and side as written, checked to be a valid pair.
fn parse_label(class: &str, side: &str) -> Result<Label, String> {
    let class = Class::parse(class).ok_or_else(|| format!("class {class:?} unknown"))?;
    let side = DefectSide::parse(side).ok_or_else(|| format!("side {side:?} unknown"))?;
    let label = Label { class, side };
    if label.index().is_none() {
        return Err(format!("class {class} with side {side} is not a valid pair"));
    }
    Ok(label)
}

/// The manifest columns training reads, by name (others, such as the peak forces, are
/// ignored).
#[derive(Deserialize)]
struct ManifestRow {
    file: String,
    class: String,
    side: String,
    left_delta_mm: f64,
    right_delta_mm: f64,
    left_lambda_m: f64,
    right_lambda_m: f64,
    speed_kmh: f64,
}

/// The names of [`ManifestRow`]'s columns: the header must hold each.
const MANIFEST_COLUMNS: [&str; 8] =
    ["file", "class", "side", "left_delta_mm", "right_delta_mm", "left_lambda_m", "right_lambda_m", "speed_kmh"];

/// Reads one manifest: its shard identity (the `# key = value` lines before the header; None
/// in an older weldcheck's manifest) and its rows, as CSV with a header naming the columns
/// ([`MANIFEST_COLUMNS`], in any order). A bad row is an error naming the file, the line and
/// the column.
pub fn read_manifest_file(m: &Path) -> Result<(Option<ShardInfo>, Vec<Row>), DetectError> {
    let text = std::fs::read_to_string(m).map_err(|e| DetectError::Training(format!("{}: {e}", m.display())))?;
    let pairs: Vec<(String, String)> = text
        .lines()
        .filter_map(|line| line.strip_prefix('#')?.split_once('='))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect();
    let at = |line: u64, what: String| DetectError::Training(format!("{}:{line}: {what}", m.display()));
    let mut reader = csv::ReaderBuilder::new().comment(Some(b'#')).trim(csv::Trim::All).flexible(false).from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| at(e.position().map_or(1, |p| p.line()), e.to_string()))?.clone();
    let header_line = header.position().map_or(1, |p| p.line());
    if let Some(missing) = MANIFEST_COLUMNS.iter().find(|c| !header.iter().any(|h| h == **c)) {
        return Err(at(header_line, format!("the header has no column {missing:?}, expected the columns {}", MANIFEST_COLUMNS.join(","))));
    }
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            match e.kind() {
                csv::ErrorKind::UnequalLengths { expected_len, len, .. } => at(line, format!("{len} fields, expected {expected_len} (the header's)")),
                _ => at(line, e.to_string()),
            }
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let row: ManifestRow = record.deserialize(Some(&header)).map_err(|e| match e.kind() {
            csv::ErrorKind::Deserialize { err, .. } => {
                let field = err.field().map_or(usize::MAX, |f| f as usize);
                let column = header.get(field).unwrap_or("?");
                at(line, format!("column {column} = {:?}: {}", excerpt(record.get(field).unwrap_or("")), err.kind()))
            }
            _ => at(line, e.to_string()),
        })?;
        let label = parse_label(&row.class, &row.side).map_err(|e| at(line, e))?;
        rows.push(Row {
            file: row.file,
            label,
            delta_mm: [row.left_delta_mm, row.right_delta_mm],
            lambda_m: [row.left_lambda_m, row.right_lambda_m],
            speed_kmh: row.speed_kmh,
        });
    }
    let get = |k: &str| pairs.iter().find(|(key, _)| key == k).map(|(_, v)| v.as_str());
    let info = ShardInfo::from_pairs(get).map_err(|e| DetectError::Training(format!("{}: {e}", m.display())))?;
    Ok((info, rows))
}

/// Reads the manifests `files` of `dir` (checked to make one whole set unless
/// `allow_incomplete`); the rows sorted by file name.
fn read_manifests(dir: &Path, files: &[PathBuf], allow_incomplete: bool) -> Result<Vec<Row>, DetectError> {
    let set = read_set_info(dir)?;
    let mut rows = Vec::new();
    let mut found = Vec::new();
    for m in files {
        let (info, r) = read_manifest_file(m)?;
        let file = m.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let info = match (info, &set) {
            (None, Some(s)) => Some(described_by_name(m, &file, s)?),
            (info, _) => info,
        };
        if let Some(info) = info {
            found.push(Found { file, info, records: r.len() as u64 });
        }
        rows.extend(r);
    }
    // An older weldcheck's manifests without set.json say nothing to check against.
    if !allow_incomplete && found.len() == files.len() {
        check_complete(dir, set.as_ref(), &found)?;
    }
    rows.sort_by(|a, b| a.file.cmp(&b.file));
    Ok(rows)
}

/// The shard a manifest without `#` lines is, from its name (`manifest.csv`: the whole set, as
/// one joined by hand) and the set's `set.json`; `m` is its path.
///
/// # Errors
/// A name whose K of N is no shard (`manifest_3_of_2.csv`, N above [`weldcheck_set::MAX_SHARDS`]),
/// naming the file: a slot is made per shard and taken by K.
fn described_by_name(m: &Path, file: &str, set: &SetInfo) -> Result<ShardInfo, DetectError> {
    let (shard, shards) = file
        .strip_prefix("manifest_")
        .and_then(|r| r.strip_suffix(".csv"))
        .and_then(|r| r.split_once("_of_"))
        .and_then(|(k, n)| Some((k.parse().ok()?, n.parse().ok()?)))
        .unwrap_or((0, 1));
    ShardInfo::check_index(shard, shards).map_err(|e| DetectError::Training(format!("{}: named as {e}", m.display())))?;
    Ok(ShardInfo { generator: set.generator.clone(), seed: set.seed, shard, shards, count: set.count })
}

/// What the matched filters need of a training record.
pub struct MatchedInput {
    pub trace: Trace,
    pub speed_kmh: f64,
    /// Track positions from the record's first sample, m: the impact the features were cut
    /// around, and the weld centre (the record's `weld_time_s`; None where absent).
    pub impact_m: f64,
    pub weld_m: Option<f64>,
}

/// One record of a set, read for training.
pub struct Loaded {
    pub file: String,
    pub sample: Sample,
    pub info: RecordInfo,
    pub matched: Option<MatchedInput>,
    /// The record judged whole by the model given to [`load_set_full`], as `detect` judges it
    /// ([`crate::verdict::judge`]); None without one.
    pub detected: Option<Prediction>,
}

/// Reads every record of a set, its features (the matched filters' still missing: a model's
/// filters fill them, [`apply_filters`]) and what the matched filters need, with what each
/// record was made with (speed from the labels, sensor noise from the record's
/// `label.noise_rms_mps2`; NaN where absent), in parallel; sorted by record name. The folder
/// holds CSV manifests and records, or Parquet shards; unless `allow_incomplete` it must hold
/// one whole set (see [`check_complete`]). `progress`, when given, is told of each record
/// read: (records read, records of the set). With `judge_with`, each record is also judged
/// whole by that model as `detect` judges it ([`Loaded::detected`]).
pub fn load_set_full(dir: &Path, opts: &ImpactOptions, allow_incomplete: bool, progress: Option<OnRecord>, judge_with: Option<&Model>) -> Result<Vec<Loaded>, DetectError> {
    let manifests = manifest_files(dir)?;
    let shards = parquet_files(dir)?;
    match (manifests.is_empty(), shards.is_empty()) {
        // A folder of labelled runs (`generate --runs`: runs.csv) is scored, not trained on.
        (true, true) if dir.join("runs.csv").is_file() => Err(DetectError::Training(format!(
            "{}: a folder of labelled runs (runs.csv, made by weldcheck generate --runs), not a training set: score it with weldcheck evaluate --runs {}; train on records made by weldcheck generate --count N",
            dir.display(),
            dir.display()
        ))),
        (true, true) => Err(DetectError::Training(format!(
            "{}: no manifest.csv, manifest_K_of_N.csv or *.parquet shard, expected a folder made by weldcheck generate",
            dir.display()
        ))),
        (false, false) => Err(DetectError::Training(format!(
            "{}: holds both CSV manifests and Parquet shards, expected one set in one form (give each its own folder)",
            dir.display()
        ))),
        (false, true) => load_csv(dir, &manifests, opts, allow_incomplete, progress, judge_with),
        (true, false) => load_parquet(dir, &shards, opts, allow_incomplete, progress, judge_with),
    }
}

/// Told of each record read: (records read, records of the set).
pub type OnRecord<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// Counts records read for an [`OnRecord`] hook.
struct Counter<'a> {
    done: AtomicUsize,
    total: usize,
    hook: Option<OnRecord<'a>>,
}

impl Counter<'_> {
    fn one_more(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(hook) = self.hook {
            hook(done, self.total);
        }
    }
}

fn load_csv(dir: &Path, manifests: &[PathBuf], opts: &ImpactOptions, allow_incomplete: bool, progress: Option<OnRecord>, judge_with: Option<&Model>) -> Result<Vec<Loaded>, DetectError> {
    let rows = read_manifests(dir, manifests, allow_incomplete)?;
    let counter = Counter { done: AtomicUsize::new(0), total: rows.len(), hook: progress };
    rows.par_iter()
        .map(|row| {
            let rec = read_record(&dir.join(&row.file), &ReadOptions::default())?;
            let sample = Sample { values: Vec::new(), label: row.label, delta_mm: row.delta_mm, lambda_m: row.lambda_m };
            let loaded = load_one(&rec, row.file.clone(), sample, row.speed_kmh, opts, judge_with);
            counter.one_more();
            loaded
        })
        .collect()
}

fn load_parquet(dir: &Path, files: &[PathBuf], opts: &ImpactOptions, allow_incomplete: bool, progress: Option<OnRecord>, judge_with: Option<&Model>) -> Result<Vec<Loaded>, DetectError> {
    let readers = files.iter().map(|f| ShardReader::open(f)).collect::<Result<Vec<_>, _>>()?;
    if !allow_incomplete {
        let found: Vec<Found> = readers
            .iter()
            .zip(files)
            .map(|(r, f)| Found {
                file: f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
                info: r.info().clone(),
                records: r.rows(),
            })
            .collect();
        check_complete(dir, read_set_info(dir)?.as_ref(), &found)?;
    }
    let groups: Vec<(&ShardReader, usize)> = readers.iter().flat_map(|r| (0..r.groups()).map(move |g| (r, g))).collect();
    let total = readers.iter().map(|r| r.rows() as usize).sum();
    let counter = Counter { done: AtomicUsize::new(0), total, hook: progress };
    let per_group: Vec<Vec<Loaded>> = groups
        .par_iter()
        .map(|&(reader, g)| {
            reader
                .read_group(g, &ReadOptions::default())?
                .into_iter()
                .map(|row| {
                    let (rec, l) = row?;
                    let label = parse_label(&l.class, &l.side).map_err(|e| DetectError::Training(format!("{}: {e}", reader.row_name(&l))))?;
                    let sample = Sample { values: Vec::new(), label, delta_mm: l.delta_mm, lambda_m: l.lambda_m };
                    let loaded = load_one(&rec, l.name, sample, l.speed_kmh, opts, judge_with);
                    counter.one_more();
                    loaded
                })
                .collect()
        })
        .collect::<Result<_, DetectError>>()?;
    let mut loaded: Vec<Loaded> = per_group.into_iter().flatten().collect();
    loaded.sort_by(|a, b| a.file.cmp(&b.file));
    Ok(loaded)
}

/// One record read for training: its features and what the matched filters need; `sample`
/// comes with its labels and gets the features; with `judge_with`, its verdict's answer.
fn load_one(rec: &Record, file: String, mut sample: Sample, speed_kmh: f64, opts: &ImpactOptions, judge_with: Option<&Model>) -> Result<Loaded, DetectError> {
    let detected = judge_with.map(|m| crate::verdict::judge(rec, m).map(|v| v.prediction)).transpose()?;
    let f = extract(rec, opts)?;
    let noise_rms = rec.meta("label.noise_rms_mps2").and_then(|v| v.trim().parse().ok()).unwrap_or(f64::NAN);
    let channels = usize::from(rec.aba_left.is_some()) + usize::from(rec.aba_right.is_some());
    let clip_s = rec.meta("label.clip_s").and_then(|v| v.trim().parse::<f64>().ok()).unwrap_or(f64::NAN);
    let rigid_wheelset = rec.meta("label.rigid_wheelset").is_some_and(|v| v.trim() == "true");
    let info = RecordInfo { speed_kmh, noise_rms, sample_rate_hz: rec.sample_rate_hz(), channels, clip_s, rigid_wheelset };
    let matched = matched_input(rec, &f).map(|(trace, speed_kmh, impact_m)| {
        let weld_m = rec
            .meta("weld_time_s")
            .and_then(|v| v.trim().parse::<f64>().ok())
            .filter(|t| t.is_finite())
            .map(|t| (t - rec.time_s[0]) * speed_kmh / 3.6);
        MatchedInput { trace, speed_kmh, impact_m, weld_m }
    });
    sample.values = f.values;
    Ok(Loaded { file, sample, info, matched, detected })
}

/// The defect classes none of `classes` (the training records') is. A whole set has them all
/// (record *i* is of class *i* mod 6, `synth::CLASS_CYCLE`), but a shard of one read alone
/// need not: shard K of N holds records K, K+N, …, so with N even it has only every other
/// class. A model trained without a class never names it.
pub fn missing_classes(classes: impl IntoIterator<Item = Class>) -> Vec<Class> {
    let present: Vec<Class> = classes.into_iter().collect();
    Class::ALL.into_iter().filter(|c| !present.contains(c)).collect()
}

/// Fits the matched filters on loaded training records.
pub fn fit_filters(loaded: &[Loaded]) -> Result<FilterBank, DetectError> {
    let examples: Vec<Example> = loaded
        .iter()
        .filter_map(|l| {
            l.matched.as_ref().map(|m| Example {
                trace: &m.trace,
                speed_kmh: m.speed_kmh,
                delta_mm: l.sample.delta_mm,
                lambda_m: l.sample.lambda_m,
                weld_m: m.weld_m,
            })
        })
        .collect();
    FilterBank::fit(&examples)
}

/// Fills the matched filters' features of loaded records from `bank`.
pub fn apply_filters(loaded: &mut [Loaded], bank: &FilterBank) {
    loaded.par_iter_mut().for_each(|l| {
        if let Some(m) = &l.matched {
            set_matched(&mut l.sample.values, &bank.features(&m.trace, m.speed_kmh, m.impact_m).unwrap_or(Matched::NAN));
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "file,class,side,left_delta_mm,right_delta_mm,left_lambda_m,right_lambda_m,speed_kmh,max_force_left_kn,max_force_right_kn";

    fn manifest(text: &str) -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("manifest.csv");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    fn error(text: &str) -> String {
        let (_d, path) = manifest(text);
        let e = read_manifest_file(&path).unwrap_err().to_string();
        assert!(!e.contains('\n'), "one line: {e}");
        e.replace(&path.display().to_string(), "M")
    }

    #[test]
    fn a_manifest_is_read_by_column_name() {
        // Columns in another order, extra ones, spaces around fields: read by name.
        let text = "# a note\n\
                    speed_kmh, side ,class,file,right_lambda_m,left_lambda_m,right_delta_mm,left_delta_mm,note\n\
                    300, both, convex, rec_000001.csv, 0.2, 0.1, 0.4, 0.3, x\n";
        let (_d, path) = manifest(text);
        let (_, rows) = read_manifest_file(&path).unwrap();
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert_eq!((r.file.as_str(), r.label.name(), r.delta_mm, r.lambda_m, r.speed_kmh), ("rec_000001.csv", "convex".into(), [0.3, 0.4], [0.1, 0.2], 300.0));
        // What generate writes reads as before.
        let text = format!("{HEADER}\nrec_000000.csv,smooth,none,0,0,0,0,250.5,120,121\n");
        let (_d, path) = manifest(&text);
        let (_, rows) = read_manifest_file(&path).unwrap();
        assert_eq!((rows[0].label.name(), rows[0].speed_kmh), ("smooth".into(), 250.5));
    }

    #[test]
    fn a_bad_manifest_is_one_line_naming_the_file_line_and_column() {
        let row = "rec_000000.csv,smooth,none,0,0,0,0,250,120,121";
        assert_eq!(
            error(&format!("# seed = 1\n{HEADER}\n{row}\n{}\n", row.replace("250", "fast"))),
            "M:4: column speed_kmh = \"fast\": invalid float literal"
        );
        assert_eq!(error(&format!("{HEADER}\n{row}\n{row},9\n")), "M:3: 11 fields, expected 10 (the header's)");
        assert_eq!(
            error(&format!("{}\n{row}\n", HEADER.replace("speed_kmh", "speed"))),
            "M:1: the header has no column \"speed_kmh\", expected the columns file,class,side,left_delta_mm,right_delta_mm,left_lambda_m,right_lambda_m,speed_kmh"
        );
        assert_eq!(error(&format!("{HEADER}\n{}\n", row.replace("smooth", "wavy"))), "M:2: class \"wavy\" unknown");
    }

    /// A shard number that is no shard, from a manifest's name or its `# shards` line, is one
    /// error naming the file: `manifest_3_of_2.csv` indexed past the shards' slots (a panic),
    /// `# shards = 10^17` aborted allocating them.
    #[test]
    fn a_shard_number_out_of_range_is_refused_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let set = SetInfo { generator: "weldcheck test".into(), seed: 1, count: 2, shards: 2, fast: true, fixed_system: false, format: "csv".into(), base: serde_json::Value::Null };
        std::fs::write(dir.path().join(weldcheck_set::SET_FILE), serde_json::to_string(&set).unwrap()).unwrap();
        let rows = format!("{HEADER}\nrec_000000.csv,smooth,none,0,0,0,0,250,120,121\n");
        let pairs = "# generator = weldcheck test\n# seed = 1\n# shard = 0\n# count = 2\n";
        for (name, text, why) in [
            ("manifest_3_of_2.csv", rows.clone(), "named as shard 3 of 2, expected 0 ≤ shard < shards ≤ 1000000"),
            ("manifest_0_of_2000000.csv", rows.clone(), "named as shard 0 of 2000000, expected"),
            ("manifest_0_of_2.csv", format!("{pairs}# shards = 100000000000000000\n{rows}"), "shard 0 of 100000000000000000, expected"),
        ] {
            let m = dir.path().join(name);
            std::fs::write(&m, text).unwrap();
            let e = read_manifests(dir.path(), std::slice::from_ref(&m), false).unwrap_err().to_string();
            assert!(e.starts_with(&format!("{}: {why}", m.display())), "{e}");
            std::fs::remove_file(&m).unwrap();
        }
    }
}
