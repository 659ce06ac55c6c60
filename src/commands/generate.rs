//! `weldcheck generate`: a synthetic training set of solver records with their labels.
//!
//! Each record draws its case (weld, speed, track, sensor) and, unless `--fixed-system`, factors
//! on the base vehicle and track (`synth::SystemFactors`).
//! Record *i* depends only on (seed, i) (see `weldcheck_detect::synth`); `--shard K/N` makes
//! records K, K+N, K+2N, … so a set can be made by a job array. An unsharded run writes
//! `DIR/manifest.csv`; shard K of N writes `DIR/manifest_K_of_N.csv`. To join shards made in one
//! folder nothing is needed: `weldcheck train DIR` reads `manifest.csv` or, when absent, every
//! `manifest_*_of_*.csv` there. For one file:
//! `(grep -m1 '^file,' manifest_0_of_N.csv; grep -h '^rec_' manifest_*_of_N.csv | sort) > manifest.csv`
//! (rows start with `rec_<index>.csv`, so a text sort is index order).
//!
//! With `--format parquet` a shard is one file instead, `DIR/set.parquet` or
//! `DIR/set_K_of_N.parquet` (records and labels, see `weldcheck_set::parquet`), written a row
//! group at a time in index order, renamed into place at the end; no manifest.
//!
//! A folder holds one set, described by `set.json` (see [`folder`]): a run of another set is
//! refused unless `--replace`; a run of the same set (a killed run resumed, or repeated)
//! remakes its records as before, byte for byte.

mod folder;
mod pass;
mod runs;
#[cfg(test)]
mod detectability;

pub use folder::SetError;

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use weldcheck_detect::synth::{self, Case, Channels, SystemFactors};
use weldcheck_record::{ReadOptions, Record, parse_record, record_to_string, write_atomic, write_record};
use weldcheck_set::parquet::{ROW_GROUP_RECORDS, ShardWriter};
use weldcheck_set::{Labels, MAX_RECORDS, MAX_SHARDS, SetInfo, ShardInfo};
use weldcheck_solver::params::{ContactModel, SEAT_SPACING_M};
use weldcheck_solver::RunParams;

use crate::error::CliError;
use crate::progress::Progress;

/// The manifest's columns, in order.
pub const MANIFEST_HEADER: &str = "file,class,side,left_delta_mm,right_delta_mm,left_lambda_m,right_lambda_m,speed_kmh,max_force_left_kn,max_force_right_kn";

/// Distance simulated after the weld, m: 1.0 m gives 8.0 ms (450 km/h) to 60 ms (60 km/h) after
/// the weld centre, so the features' window (8 ms after the impact's onset, which comes before
/// the centre) lies inside a whole run at every speed of the set.
pub const END_AFTER_WELD_M: f64 = 1.0;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Number of records in the whole set.
    #[arg(long, value_parser = crate::commands::values::whole_u64, required_unless_present = "runs", conflicts_with = "runs")]
    count: Option<u64>,
    /// Make this many labelled whole runs instead of records: each a record of --run-length
    /// metres with many welds, its welds file and a row in `runs.csv` (see docs/training-sets.md).
    #[arg(long, value_parser = crate::commands::values::whole_u64, requires = "run_length", conflicts_with_all = ["shard", "format"])]
    runs: Option<u64>,
    /// Length of each run, m (with --runs).
    #[arg(long, value_name = "M", requires = "runs")]
    run_length: Option<f64>,
    /// Seed of the set: record i depends only on (seed, i).
    #[arg(long, value_parser = crate::commands::values::whole_u64)]
    seed: u64,
    /// Output folder (created if needed).
    #[arg(long)]
    out: PathBuf,
    /// Make only records K, K+N, K+2N, … (0 ≤ K < N).
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    shard: Option<String>,
    /// Rail elements of 0.0325 m (the default length) whatever `--config` sets, so a set made
    /// with it is remade the same from its set.json.
    #[arg(long)]
    fast: bool,
    /// A parameter file (TOML or JSON, as for `simulate --config`) for what the set does not
    /// vary: vehicle, wheelset, track, contact, numerics. Each record draws its speed, welds,
    /// roughness, weld position, fastener stiffness, wheel load (a factor on this file's sprung
    /// mass) and sample rate on top of it, and factors on its vehicle and track (see
    /// --fixed-system). Default: the reference system.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Keep the base vehicle and track as they are. By default each record also draws factors
    /// on the axle-box and wheelset masses, wheel web stiffness, wheel radius, contact constant,
    /// primary suspension, fastener damping and mortar modulus, so a classifier trained on the
    /// set does not learn one wheelset on one track. With this flag a record's other draws are
    /// the same as without it: the same cases on exactly the base system.
    #[arg(long)]
    fixed_system: bool,
    /// Remove the set the output folder holds (its records, manifests and set.json, nothing
    /// else) when it is another set than this run's. Without it such a folder is refused.
    #[arg(long)]
    replace: bool,
    /// csv: a file per record (`rec_NNNNNN.csv`) and a manifest; parquet: one file per shard
    /// (`set.parquet`, or `set_K_of_N.parquet` with --shard) holding records and labels.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
}

/// How a set is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Csv,
    Parquet,
}

impl Format {
    fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Parquet => "parquet",
        }
    }
}

fn parse_shard(s: &str) -> Result<(u64, u64), CliError> {
    let bad = || CliError::Usage(format!("--shard {s:?}: expected K/N with 0 ≤ K < N ≤ {MAX_SHARDS}, e.g. 0/4"));
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: u64 = k.trim().parse().map_err(|_| bad())?;
    let n: u64 = n.trim().parse().map_err(|_| bad())?;
    // The readers refuse a shard count above MAX_SHARDS: a set is not made that cannot be read.
    ShardInfo::check_index(k, n).map_err(|_| bad())?;
    Ok((k, n))
}

/// The solver parameters of a case, drawn on top of `base`.
pub fn run_params(case: &Case, fast: bool, base: &RunParams) -> RunParams {
    let mut p = base.clone();
    p.speed_kmh = case.speed_kmh;
    for (k, rail) in [&mut p.left, &mut p.right].into_iter().enumerate() {
        // The drawn cosine weld is the label: a measured profile in the base file would hide it.
        rail.measured = None;
        rail.weld_mm = case.delta_mm[k];
        rail.wavelength_m = case.lambda_m[k];
        // The case's roughness is rolled along the whole run ([`pass::roll`]).
        rail.roughness = None;
    }
    // Drawn over the reference's 0.65 m bay; a base file's other seat spacing scales it, so the
    // weld still ranges over its whole bay (×1 exactly for the reference).
    p.weld_position_m = case.weld_position_m * (base.track.seat_spacing_m / SEAT_SPACING_M);
    p.end_after_weld_m = END_AFTER_WELD_M;
    p.track.fastener_stiffness_n_per_m = case.fastener_stiffness_n_per_m;
    p.vehicle.sprung_mass_kg *= case.load_factor;
    apply_system(&case.system, &mut p);
    p.numerics.sample_rate_hz = case.sample_rate_hz;
    if fast {
        p.numerics.element_length_m = 0.0325;
    }
    p
}

/// Scales the vehicle and track by the case's factors. The contact constant becomes the base
/// model's G at the drawn wheel radius times its factor.
fn apply_system(f: &SystemFactors, p: &mut RunParams) {
    if *f == SystemFactors::NOMINAL {
        return;
    }
    let v = &mut p.vehicle;
    v.wheel_radius_m *= f.wheel_radius;
    v.wheelset_mass_kg *= f.wheelset_mass;
    v.suspension_stiffness_n_per_m *= f.suspension_stiffness;
    v.suspension_damping_ns_per_m *= f.suspension_damping;
    v.wheelset.axle_box_mass_kg *= f.axle_box_mass;
    v.wheelset.wheel_web_stiffness_n_per_m *= f.wheel_web_stiffness;
    let g = p.contact.model.g_m_per_n23(v.wheel_radius_m) * f.contact_constant;
    p.contact.model = ContactModel::Custom { g_m_per_n23: g };
    p.track.fastener_damping_ns_per_m *= f.fastener_damping;
    p.track.mortar_youngs_modulus_pa *= f.mortar_modulus;
    if f.rigid_wheelset {
        v.elastic = false;
    }
}

/// The record as the case's sensor gives it: the pass's record with noise on its ABA, cut to
/// the case's clip and to its channels. Times stay the pass's (so `weld_time_s` still holds);
/// a clip is moved inside the pass where it would reach past an end.
fn sensor_record(case: &Case, pass: pass::Pass) -> Record {
    let mut rec = pass.record;
    let mut rng = synth::case_rng(case.noise_seed, 0);
    for aba in [rec.aba_left.as_mut(), rec.aba_right.as_mut()].into_iter().flatten() {
        synth::add_noise(aba, case.noise_rms, &mut rng);
    }
    if let Some(clip) = case.clip {
        let (lo, hi) = clip_samples(&rec.time_s, clip.span_s(pass.weld_time_s));
        cut(&mut rec, lo, hi);
    }
    match case.channels {
        Channels::Both => {}
        Channels::LeftOnly => (rec.aba_right, rec.force_right_kn) = (None, None),
        Channels::RightOnly => (rec.aba_left, rec.force_left_kn) = (None, None),
    }
    rec
}

/// The samples `lo..hi` of a clip spanning `span_s`: at least
/// [`weldcheck_record::MIN_SAMPLES`] samples and [`weldcheck_record::MIN_DURATION_S`] (so the
/// record is one the reader takes), moved inside the run's samples where it would reach past
/// an end.
fn clip_samples(time_s: &[f64], (a, b): (f64, f64)) -> (usize, usize) {
    let n = time_s.len();
    let dt = (time_s[n - 1] - time_s[0]) / (n - 1) as f64;
    let min_len = weldcheck_record::MIN_SAMPLES.max((weldcheck_record::MIN_DURATION_S / dt).ceil() as usize + 2);
    let len = (((b - a) / dt).round() as usize + 1).max(min_len).min(n);
    let start = time_s.partition_point(|&t| t < a).min(n - len);
    (start, start + len)
}

/// Keeps samples `lo..hi` of every column of a record.
fn cut(rec: &mut Record, lo: usize, hi: usize) {
    let keep = |v: &mut Vec<f64>| {
        v.truncate(hi);
        v.drain(..lo);
    };
    keep(&mut rec.time_s);
    for col in [&mut rec.aba_left, &mut rec.aba_right, &mut rec.force_left_kn, &mut rec.force_right_kn].into_iter().flatten() {
        keep(col);
    }
    for (_, col) in &mut rec.extra {
        keep(col);
    }
}

/// Makes record `index` of set `seed`: the record with its labels (also as `label.*`
/// metadata).
pub fn make_record(seed: u64, index: u64, fast: bool, vary_system: bool, base: &RunParams) -> Result<(Record, Labels), CliError> {
    let case = synth::draw(seed, index, vary_system);
    let params = run_params(&case, fast, base)
        .validate()
        .map_err(|e| CliError::Generated { index, source: e.into() })?;
    let pass = pass::roll(&case, &params).map_err(|e| CliError::Generated { index, source: e.into() })?;
    let max_force_kn = pass.max_force_kn;
    let mut rec = sensor_record(&case, pass);
    let labels = Labels {
        name: Labels::name_of(index),
        index,
        class: case.class.to_string(),
        side: case.side.to_string(),
        delta_mm: case.delta_mm,
        lambda_m: case.lambda_m,
        speed_kmh: case.speed_kmh,
        max_force_kn,
        noise_rms_mps2: case.noise_rms,
        load_factor: case.load_factor,
        sample_rate_hz: case.sample_rate_hz,
    };
    // The header's labels are the Labels' own values: one source for the CSV and Parquet forms.
    let l = &labels;
    rec.set_meta("label.set_seed", seed);
    rec.set_meta("label.index", l.index);
    rec.set_meta("label.class", &l.class);
    rec.set_meta("label.side", &l.side);
    rec.set_meta("label.left_delta_mm", l.delta_mm[0]);
    rec.set_meta("label.right_delta_mm", l.delta_mm[1]);
    rec.set_meta("label.left_lambda_m", l.lambda_m[0]);
    rec.set_meta("label.right_lambda_m", l.lambda_m[1]);
    rec.set_meta("label.noise_rms_mps2", l.noise_rms_mps2);
    rec.set_meta("label.load_factor", l.load_factor);
    rec.set_meta("label.max_force_left_kn", l.max_force_kn[0]);
    rec.set_meta("label.max_force_right_kn", l.max_force_kn[1]);
    rec.set_meta("label.clean", case.roughness.is_none());
    rec.set_meta("label.channels", case.channels.as_str());
    rec.set_meta("label.rigid_wheelset", case.system.rigid_wheelset);
    if let Some(clip) = case.clip {
        rec.set_meta("label.clip_s", clip.length_s);
    }
    Ok((rec, labels))
}

/// The manifest row of a record.
fn manifest_row(file: &str, l: &Labels) -> String {
    let [fl, fr] = l.max_force_kn;
    format!(
        "{file},{},{},{},{},{},{},{},{fl},{fr}",
        l.class, l.side, l.delta_mm[0], l.delta_mm[1], l.lambda_m[0], l.lambda_m[1], l.speed_kmh
    )
}

/// Makes record `index` of set `seed` and writes it to `dir`; returns its manifest row.
pub fn make_one(seed: u64, index: u64, dir: &std::path::Path, fast: bool, vary_system: bool, base: &RunParams) -> Result<String, CliError> {
    let (rec, labels) = make_record(seed, index, fast, vary_system, base)?;
    let file = format!("{}.csv", labels.name);
    write_record(&dir.join(&file), &rec)?;
    Ok(manifest_row(&file, &labels))
}

/// Makes record `index` as its CSV file would read back (values at the file's decimals), so
/// both forms of a set hold the same records; checked as [`write_record`] checks.
fn make_read_back(seed: u64, index: u64, fast: bool, vary_system: bool, base: &RunParams) -> Result<(Record, Labels), CliError> {
    let (rec, labels) = make_record(seed, index, fast, vary_system, base)?;
    let name = format!("{}.csv", labels.name);
    rec.check()?;
    let all = ReadOptions { max_bytes: Some(u64::MAX), ..ReadOptions::default() };
    let mut back = parse_record(&record_to_string(&rec), &name, &all)?;
    back.source = None;
    Ok((back, labels))
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if let (Some(n), Some(length_m)) = (args.runs, args.run_length) {
        return run_runs(&args, n, length_m);
    }
    let count = args.count.expect("clap requires --count without --runs");
    if count == 0 {
        return Err(CliError::Usage("--count 0: expected at least one record".into()));
    }
    check_count("--count", count, "records", "rec_999999")?;
    let (k, n) = match &args.shard {
        Some(s) => parse_shard(s)?,
        None => (0, 1),
    };
    let base = base_params(&args)?;
    std::fs::create_dir_all(&args.out).map_err(CliError::io(&args.out, "cannot create folder"))?;
    let info = SetInfo {
        generator: format!("weldcheck {} draws {}", env!("CARGO_PKG_VERSION"), synth::DRAWS_VERSION),
        seed: args.seed,
        count,
        shards: n,
        fast: args.fast,
        fixed_system: args.fixed_system,
        format: args.format.name().into(),
        base: serde_json::to_value(&base).map_err(SetError::Describe)?,
    };
    // Held until the shard's last file is written.
    let _claimed = folder::claim(&args.out, &info, k, args.replace)?;
    let shard = ShardInfo { generator: info.generator.clone(), seed: args.seed, shard: k, shards: n, count };
    let indices: Vec<u64> = (k..count).step_by(n as usize).collect();
    // A bar on a terminal, a plain line every few seconds in a log (a job array's task).
    let progress = Progress::new("generate", "records");
    progress.phase("", indices.len() as u64);
    let started = std::time::Instant::now();
    let sharded = args.shard.is_some();
    let written = match args.format {
        Format::Csv => write_csv(&args, &base, &indices, &shard, sharded, &progress),
        Format::Parquet => {
            let set_json = serde_json::to_string(&info).map_err(SetError::Describe)?;
            write_parquet(&args, &base, &indices, &shard, sharded, &set_json, &progress)
        }
    };
    match &written {
        Ok(_) => progress.finish(),
        Err(_) => progress.abandon(),
    }
    let written = written?;
    let secs = started.elapsed().as_secs_f64();
    println!(
        "wrote {} records and {} in {:.1} s ({:.1} records/s on {} threads)",
        indices.len(),
        written.display(),
        secs,
        indices.len() as f64 / secs.max(1e-9),
        rayon::current_num_threads()
    );
    Ok(ExitCode::SUCCESS)
}

/// Refuses a count above [`MAX_RECORDS`] before the folder is touched or anything is sized by
/// it (a count of 10^15 made `set.json`, then aborted allocating its index list).
fn check_count(flag: &str, count: u64, what: &str, last: &str) -> Result<(), CliError> {
    if count > MAX_RECORDS {
        return Err(CliError::Usage(format!("{flag} {count}: expected at most {MAX_RECORDS} {what} (six-digit names, {last} the last, so a text sort is index order)")));
    }
    Ok(())
}

/// The base parameters: the --config file, checked once before anything is made, or the
/// reference system.
fn base_params(args: &Args) -> Result<RunParams, CliError> {
    match &args.config {
        Some(path) => crate::commands::simulate::read_valid_config(path),
        None => Ok(RunParams::default()),
    }
}

/// `generate --runs N --run-length M`: labelled whole runs ([`runs`]).
fn run_runs(args: &Args, count: u64, length_m: f64) -> Result<ExitCode, CliError> {
    if count == 0 {
        return Err(CliError::Usage("--runs 0: expected at least one run".into()));
    }
    check_count("--runs", count, "runs", "run_999999")?;
    let lo = weldcheck_solver::window::MIN_RUN_LENGTH_M.max(runs::FIRST_WELD_M + END_AFTER_WELD_M);
    let hi = weldcheck_solver::window::MAX_RUN_LENGTH_M;
    if !(length_m.is_finite() && (lo..=hi).contains(&length_m)) {
        return Err(CliError::Usage(format!("--run-length {length_m}: expected {lo} to {hi} m")));
    }
    let base = base_params(args)?;
    std::fs::create_dir_all(&args.out).map_err(CliError::io(&args.out, "cannot create folder"))?;
    let info = SetInfo {
        generator: format!("weldcheck {}", env!("CARGO_PKG_VERSION")),
        seed: args.seed,
        count,
        shards: 1,
        fast: args.fast,
        fixed_system: args.fixed_system,
        format: "runs".into(),
        base: serde_json::json!({ "params": serde_json::to_value(&base).map_err(SetError::Describe)?, "run_length_m": length_m }),
    };
    let _claimed = folder::claim(&args.out, &info, 0, args.replace)?;
    let progress = Progress::new("generate", "runs");
    progress.phase("", count);
    let started = std::time::Instant::now();
    let written = runs::write_runs(args.seed, count, length_m, &args.out, args.fast, !args.fixed_system, &base, &progress);
    match &written {
        Ok(_) => progress.finish(),
        Err(_) => progress.abandon(),
    }
    let written = written?;
    println!("wrote {count} runs of {length_m} m and {} in {:.1} s", written.display(), started.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}

/// Writes a record file per index, then the shard's manifest (its identity as `# key = value`
/// lines, then the rows); returns the manifest's path.
fn write_csv(args: &Args, base: &RunParams, indices: &[u64], shard: &ShardInfo, sharded: bool, progress: &Progress) -> Result<PathBuf, CliError> {
    let stop = AtomicBool::new(false);
    // After a failure the remaining records are skipped (None); the failure itself is reported.
    let rows: Vec<Option<Result<String, CliError>>> = indices
        .par_iter()
        .map(|&i| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let r = make_one(args.seed, i, &args.out, args.fast, !args.fixed_system, base);
            if r.is_err() {
                stop.store(true, Ordering::Relaxed);
            }
            progress.inc();
            Some(r)
        })
        .collect();
    let mut text = String::new();
    for (key, value) in shard.pairs() {
        let _ = writeln!(text, "# {key} = {value}");
    }
    text.push_str(MANIFEST_HEADER);
    text.push('\n');
    for row in rows.into_iter().flatten() {
        let row = row?;
        let _ = writeln!(text, "{row}");
    }
    let (k, n) = (shard.shard, shard.shards);
    let name = if sharded { format!("manifest_{k}_of_{n}.csv") } else { "manifest.csv".to_string() };
    let manifest = args.out.join(&name);
    write_atomic(&manifest, text.as_bytes())?;
    Ok(manifest)
}

/// Writes the shard as one Parquet file, [`ROW_GROUP_RECORDS`] records (made in parallel) a
/// row group, in index order; returns its path.
fn write_parquet(
    args: &Args,
    base: &RunParams,
    indices: &[u64],
    shard: &ShardInfo,
    sharded: bool,
    set_json: &str,
    progress: &Progress,
) -> Result<PathBuf, CliError> {
    let (k, n) = (shard.shard, shard.shards);
    let name = if sharded { format!("set_{k}_of_{n}.parquet") } else { "set.parquet".to_string() };
    let path = args.out.join(name);
    let mut writer = ShardWriter::create(&path, shard, set_json)?;
    for chunk in indices.chunks(ROW_GROUP_RECORDS) {
        let rows: Vec<(Record, Labels)> = chunk
            .par_iter()
            .map(|&i| {
                let r = make_read_back(args.seed, i, args.fast, !args.fixed_system, base);
                progress.inc();
                r
            })
            .collect::<Result<_, CliError>>()?;
        writer.write_group(&rows)?;
    }
    writer.finish()?;
    Ok(path)
}
