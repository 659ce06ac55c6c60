//! The subcommands. Each module owns its clap arguments and its `run`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use clap::{Parser, Subcommand};
use rayon::prelude::*;
use weldcheck_record::{ReadOptions, list_records};
use weldcheck_set::parquet::ShardReader;

use crate::error::CliError;

pub mod assess;
pub mod calibrate;
pub mod detect;
pub mod evaluate;
pub mod evaluate_assess;
pub mod evaluate_runs;
pub mod events;
pub mod run_map;
pub mod fit_model;
pub mod generate;
pub mod simulate;
pub mod train;
pub mod values;

#[derive(Debug, Parser)]
#[command(name = "weldcheck", version, about = "Find and judge defective rail welds from axle box acceleration")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate a wheelset rolling over welds on both rails of a slab track.
    Simulate(simulate::Args),
    /// Sweep the solver and fit the master line and critical-speed law into a calibration file.
    Calibrate(calibrate::Args),
    /// Judge every weld event in records of any length: max force, status, weld height,
    /// allowable speed, what to do.
    Assess(assess::Args),
    /// Make a synthetic training set: solver records with their labels and a manifest.
    Generate(generate::Args),
    /// Find every weld event in records of any length, locate it and name the defect class,
    /// side and weld height.
    Detect(detect::Args),
    /// Train the defect classifier on a generated set; print cross-validated accuracy.
    Train(train::Args),
    /// Score a model on a labelled generated set (accuracy, false alarms, δ error, confusion),
    /// or the scan on generated runs (--runs: found rate, false events per km, position error).
    Evaluate(evaluate::Args),
    /// Fit solver parameters, within bounds, to reference results (peaks per pass) and write the
    /// fitted system as a --config file.
    FitModel(fit_model::Args),
}

pub fn run(cli: Cli) -> Result<ExitCode, CliError> {
    match cli.command {
        Command::Simulate(args) => simulate::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Assess(args) => assess::run(args),
        Command::Generate(args) => generate::run(args),
        Command::Detect(args) => detect::run(args),
        Command::Train(args) => train::run(args),
        Command::Evaluate(args) => evaluate::run(args),
        Command::FitModel(args) => fit_model::run(args),
    }
}

/// Where records come from: a record file, one row group of a Parquet shard, or one row of a
/// shard named as its output names it (`FILE.parquet#rec_000123`).
pub enum Source {
    File(PathBuf),
    Group { shard: Arc<ShardReader>, group: usize },
    Row { shard: Arc<ShardReader>, name: String },
}

/// `FILE.parquet#NAME` split into the shard's path and the row's name, when PATH is no file
/// itself and the part before its last `#` is a Parquet file that is.
fn shard_row(path: &Path) -> Option<(PathBuf, String)> {
    if path.exists() {
        return None;
    }
    let (file, name) = path.to_str()?.rsplit_once('#')?;
    let file = PathBuf::from(file);
    (is_parquet(&file) && file.is_file() && !name.is_empty()).then(|| (file, name.to_string()))
}

/// The records a `detect` or `assess` PATH (or PATHs) names.
pub struct Records {
    /// The record files and shard row groups to read: a folder's sorted by path, several
    /// PATHs' in the order given.
    pub sources: Vec<Source>,
    /// A folder's record entries that are not regular files (never opened), its Parquet
    /// files that cannot be opened as shards, and PATHs (of several) that cannot be listed,
    /// each with its path as shown.
    pub refused: Vec<(String, CliError)>,
    /// PATH is a folder or a Parquet shard, or several PATHs are given: errors are counted per
    /// record instead of ending the run.
    pub folder: bool,
    /// Read every record file as a stream, whatever its size (`--stream`).
    pub stream: bool,
}

/// The note on a folder's subfolders, which are not read (the listing is not recursive): one
/// line naming the folder, how many, the first few, and what to do.
fn subfolders_note(folder: &Path, subfolders: &[PathBuf]) -> String {
    const SHOWN: usize = 3;
    let names: Vec<String> = subfolders.iter().take(SHOWN).map(|p| p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())).collect();
    let more = if subfolders.len() > SHOWN { format!(", … {} more", subfolders.len() - SHOWN) } else { String::new() };
    let (count, them) = match subfolders.len() {
        1 => ("1 subfolder".to_string(), "it"),
        n => (format!("{n} subfolders"), "them"),
    };
    format!("note: {}: {count} not read ({}{more}): folders are not searched recursively, name {them} as PATHs", folder.display(), names.join(", "))
}

impl Records {
    /// Lists PATH. A file that is not a regular file (a FIFO, say) or a Parquet file that is
    /// not a readable shard is the error itself. A folder's subfolders, which are not read, are
    /// named on stderr.
    pub fn list(path: &Path) -> Result<Records, CliError> {
        let (records, subfolders) = Records::list_quiet(path)?;
        if !subfolders.is_empty() {
            eprintln!("{}", subfolders_note(path, &subfolders));
        }
        Ok(records)
    }

    /// [`Records::list`], and PATH's subfolders instead of the note on them.
    fn list_quiet(path: &Path) -> Result<(Records, Vec<PathBuf>), CliError> {
        if let Some((file, name)) = shard_row(path) {
            let shard = Arc::new(ShardReader::open(&file)?);
            return Ok((Records { sources: vec![Source::Row { shard, name }], refused: Vec::new(), folder: false, stream: false }, Vec::new()));
        }
        let listing = list_records(path)?;
        let folder = path.is_dir();
        let subfolders = listing.subfolders;
        let mut refused: Vec<(String, CliError)> =
            listing.refused.into_iter().map(|r| (r.path.display().to_string(), CliError::from(weldcheck_record::RecordError::from(r)))).collect();
        if !folder && !refused.is_empty() {
            return Err(refused.swap_remove(0).1);
        }
        let mut sources = Vec::new();
        for file in listing.records {
            if !is_parquet(&file) {
                sources.push(Source::File(file));
                continue;
            }
            match ShardReader::open(&file) {
                Ok(shard) => {
                    let shard = Arc::new(shard);
                    sources.extend((0..shard.groups()).map(|group| Source::Group { shard: shard.clone(), group }));
                }
                Err(e) if folder => refused.push((file.display().to_string(), e.into())),
                Err(e) => return Err(e.into()),
            }
        }
        let many = folder || sources.iter().any(|s| matches!(s, Source::Group { .. }));
        Ok((Records { sources, refused, folder: many, stream: false }, subfolders))
    }

    /// Lists every PATH given, in the order given: one PATH as [`Records::list`]; several are
    /// read as a folder's records are (a PATH that cannot be listed is an error line of its
    /// own, and the others are still judged). A folder's subfolders that are not among the
    /// PATHs are named on stderr as not read.
    pub fn list_all(paths: &[PathBuf]) -> Result<Records, CliError> {
        if let [one] = paths {
            return Records::list(one);
        }
        let mut all = Records { sources: Vec::new(), refused: Vec::new(), folder: true, stream: false };
        let given: Vec<PathBuf> = paths.iter().map(|p| p.canonicalize().unwrap_or_else(|_| p.clone())).collect();
        for path in paths {
            match Records::list_quiet(path) {
                Ok((r, subfolders)) => {
                    all.sources.extend(r.sources);
                    all.refused.extend(r.refused);
                    let unread: Vec<PathBuf> = subfolders.into_iter().filter(|s| !given.contains(&s.canonicalize().unwrap_or_else(|_| s.clone()))).collect();
                    if !unread.is_empty() {
                        eprintln!("{}", subfolders_note(path, &unread));
                    }
                }
                Err(e) => all.refused.push((path.display().to_string(), e)),
            }
        }
        Ok(all)
    }

    /// Two record files that would be drawn as one picture (records of the same name, in
    /// different folders or `a.csv` beside `a.CSV`: pictures are named by the record's stem,
    /// `<stem><suffix>.png`), as a usage error naming both, before any record is read or
    /// picture folder made. A shard's rows are named by their records, known only when read:
    /// [`crate::report::PngTarget::claim`] refuses those.
    pub fn check_picture_names(&self, flag: &str, suffix: &str) -> Result<(), CliError> {
        let mut seen: std::collections::HashMap<&std::ffi::OsStr, &Path> = std::collections::HashMap::new();
        for source in &self.sources {
            let Source::File(path) = source else { continue };
            let Some(stem) = path.file_stem() else { continue };
            if let Some(first) = seen.insert(stem, path) {
                return Err(CliError::Usage(format!(
                    "{flag}: {} and {} would both be drawn as {}{suffix}.png: draw records of the same name in separate runs",
                    first.display(),
                    path.display(),
                    stem.to_string_lossy()
                )));
            }
        }
        Ok(())
    }

    /// Opens every record, in parallel (a small file read whole, a large one as a stream, see
    /// [`events::open`]), and gives each to `judge` with the path its pictures are named after (the file; `rec_000123` for a shard's row); the results in order, each
    /// with the record's name (`FILE.parquet#rec_000123` for a shard's row), a record that
    /// cannot be read as its error.
    pub fn judge_each<T: Send>(
        &self,
        opts: &ReadOptions,
        judge: impl Fn(events::Input, &Path) -> Result<T, CliError> + Sync,
    ) -> Vec<(String, Result<T, CliError>)> {
        let per_source: Vec<Vec<(String, Result<T, CliError>)>> = self
            .sources
            .par_iter()
            .map(|source| match source {
                Source::File(path) => {
                    vec![(path.display().to_string(), events::open(path, opts, self.stream).and_then(|r| judge(r, path)))]
                }
                Source::Group { shard, group } => match shard.read_group(*group, opts) {
                    Err(e) => vec![(shard.path().display().to_string(), Err(e.into()))],
                    Ok(rows) => rows
                        .into_par_iter()
                        .map(|row| match row {
                            Err(e) => (shard.path().display().to_string(), Err(e.into())),
                            Ok((record, labels)) => {
                                let r = judge(events::Input::Record(record), Path::new(&format!("{}.parquet", labels.name)));
                                (shard.row_name(&labels), r)
                            }
                        })
                        .collect(),
                },
                Source::Row { shard, name } => vec![Self::judge_row(shard, name, opts, &judge)],
            })
            .collect();
        per_source.into_iter().flatten().collect()
    }

    /// The shard's row `name`, judged: its row groups read in order until it is found.
    fn judge_row<T>(shard: &ShardReader, name: &str, opts: &ReadOptions, judge: &impl Fn(events::Input, &Path) -> Result<T, CliError>) -> (String, Result<T, CliError>) {
        let shown = format!("{}#{name}", shard.path().display());
        // A row that does not read may be the one asked for: said with the answer.
        let mut unread: Option<CliError> = None;
        for group in 0..shard.groups() {
            let rows = match shard.read_group(group, opts) {
                Ok(rows) => rows,
                Err(e) => return (shown, Err(e.into())),
            };
            for row in rows {
                match row {
                    Ok((record, labels)) if labels.name == name => {
                        return (shard.row_name(&labels), judge(events::Input::Record(record), Path::new(&format!("{}.parquet", labels.name))));
                    }
                    Ok(_) => {}
                    Err(e) => {
                        unread.get_or_insert(e.into());
                    }
                }
            }
        }
        let why = format!("no row named {name:?} in this shard of {} rows (rows are named rec_NNNNNN, as the output names them)", shard.rows());
        let why = match unread {
            Some(e) => format!("{why}; a row of it could not be read, so it may be that one: {e}"),
            None => why,
        };
        (shown.clone(), Err(CliError::Usage(format!("{shown}: {why}"))))
    }

    /// The path the first record's pictures are named after.
    pub fn first_picture_key(&self) -> Option<PathBuf> {
        match self.sources.first()? {
            Source::File(path) => Some(path.clone()),
            Source::Group { .. } => Some(PathBuf::from("rec_000000.parquet")),
            Source::Row { name, .. } => Some(PathBuf::from(format!("{name}.parquet"))),
        }
    }

    /// Prints each refused entry as one error line (and, with `json`, an `error` line on
    /// stdout); returns how many there were.
    pub fn print_refused(&self, command: &str, json: bool) -> usize {
        for r in &self.refused {
            crate::output::print_error(command, json, Some(&r.0), &r.1);
        }
        self.refused.len()
    }
}

/// A Parquet file (by its extension, ASCII case-insensitive): a training-set shard.
pub fn is_parquet(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
}
