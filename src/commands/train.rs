//! `weldcheck train DIR... --out MODEL.json`: fit the defect classifier and weld-height
//! estimator on one or more generated sets (joined), print k-fold cross-validated accuracy and the confusion matrix, and
//! save the model (with its feature schema) as JSON.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use rayon::prelude::*;

use weldcheck_detect::TrainedDomain;
use weldcheck_detect::model::{CvReport, TrainedSet, Trainer, choose_smooth_threshold, out_of_fold, score};
use weldcheck_detect::evaluate::{DETECTABLE_SLOPE_MM_PER_M, breakdown, score_above, sign_check};
use weldcheck_detect::training::{Loaded, apply_filters, fit_filters, load_set_full};
use weldcheck_detect::{ImpactOptions, Model, TrainOptions};
use weldcheck_record::write_atomic;

use crate::error::CliError;
use crate::progress::Progress;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Training set folder(s) made by `weldcheck generate` (CSV records with manifest.csv or
    /// manifest_K_of_N.csv, or Parquet shards); several folders (other seeds, other machines)
    /// are joined into one set. Each folder must hold one whole set (every shard once, one
    /// seed) unless --allow-incomplete.
    #[arg(required = true, num_args = 1..)]
    dirs: Vec<PathBuf>,
    /// Model file to write.
    #[arg(long)]
    out: PathBuf,
    /// Folds of the cross-validation (0: skip it).
    #[arg(long, default_value_t = 5, value_parser = crate::commands::values::whole_usize)]
    folds: usize,
    /// Boosting rounds of the classifier (one tree per label a round).
    #[arg(long, default_value_t = TrainOptions::default().class_rounds, value_parser = crate::commands::values::whole_usize)]
    rounds: usize,
    /// Leaves of each classifier tree.
    #[arg(long, default_value_t = TrainOptions::default().class_leaves, value_parser = crate::commands::values::whole_usize)]
    leaves: usize,
    /// Learning rate of the classifier's boosting (0–1].
    #[arg(long, default_value_t = TrainOptions::default().class_rate)]
    rate: f64,
    /// Boosting rounds of the weld height and length regressions (ln|δ|, ln λ).
    #[arg(long, default_value_t = TrainOptions::default().regression_rounds, value_parser = crate::commands::values::whole_usize)]
    height_rounds: usize,
    /// Leaves of each regression tree.
    #[arg(long, default_value_t = TrainOptions::default().regression_leaves, value_parser = crate::commands::values::whole_usize)]
    height_leaves: usize,
    /// Learning rate of the regressions (0–1].
    #[arg(long, default_value_t = TrainOptions::default().regression_rate)]
    height_rate: f64,
    /// Seed of the cross-validation folds (the boosting itself draws nothing at random).
    #[arg(long, default_value_t = TrainOptions::default().seed, value_parser = crate::commands::values::whole_u64)]
    seed: u64,
    /// Folds of the cross-validation that chooses the smooth threshold (0: the most probable label).
    #[arg(long, default_value_t = 5, value_parser = crate::commands::values::whole_usize)]
    smooth_folds: usize,
    /// Largest cross-validated share of smooth records called defective the smooth threshold
    /// allows.
    #[arg(long, default_value_t = 0.005)]
    smooth_false_alarm: f64,
    /// A held-out set (another seed) to score the final model on.
    #[arg(long)]
    holdout: Option<PathBuf>,
    /// Use a set folder with a shard missing or twice, or shards of several seeds, as it is.
    #[arg(long)]
    allow_incomplete: bool,
}

/// Scores `model` on the labelled set in `dir` and prints the report: the goal metrics over
/// every record and over the detectable welds, then where the errors are; `command` names the
/// progress lines of its reading. With `as_detect` each record is scored as `detect` judges it
/// whole (its δ and λ averaged over the sampling phases) instead of one reading of its features.
pub fn print_scores(command: &'static str, model: &Model, dir: &Path, what: &str, allow_incomplete: bool, as_detect: bool) -> Result<(), CliError> {
    let mut loaded = load_with_progress(command, dir, allow_incomplete, as_detect.then_some(model))?;
    if let Some(f) = &model.matched_filters {
        apply_filters(&mut loaded, f);
    }
    let info: Vec<_> = loaded.iter().map(|l| l.info).collect();
    let detected: Option<Vec<_>> = loaded.iter_mut().map(|l| l.detected.take()).collect();
    let test: Vec<_> = loaded.into_iter().map(|l| l.sample).collect();
    let preds: Vec<_> = if as_detect {
        detected.expect("every record judged when a model is given to the loader")
    } else {
        test.par_iter().map(|s| model.predict(&s.values)).collect()
    };
    if let Some(w) = trained_on_warning(model, dir)? {
        eprintln!("{w}");
        println!("{w}");
    }
    let how = if as_detect { ", judged as `detect` judges them (δ and λ averaged over the sampling phases)" } else { "" };
    print_report(&format!("{what} {} ({} records){how}:", dir.display(), test.len()), &score(&test, &preds));
    let (above, n) = score_above(&test, &preds, DETECTABLE_SLOPE_MM_PER_M);
    print_report(
        &format!("{what}, smooth records and welds with every defective side's |δ|/λ ≥ {DETECTABLE_SLOPE_MM_PER_M} mm/m ({n} of {} records):", test.len()),
        &above,
    );
    print!("{}", sign_check(&test, &preds).text());
    print!("{}", breakdown(&test, &preds, &info));
    Ok(())
}

/// The generated sets among `dirs` (those with a `set.json`), as a model records them.
fn trained_sets(dirs: &[PathBuf]) -> Result<Vec<TrainedSet>, CliError> {
    let mut sets = vec![];
    for dir in dirs {
        if let Some(info) = weldcheck_set::read_set_info(dir)? {
            sets.push(trained_set(&info));
        }
    }
    Ok(sets)
}

fn trained_set(info: &weldcheck_set::SetInfo) -> TrainedSet {
    TrainedSet { generator: info.generator.clone(), seed: info.seed, count: info.count, fast: info.fast, fixed_system: info.fixed_system }
}

/// A warning when the set in `dir` draws the records of one `model` was trained on: its
/// figures are then training figures, not a held-out score.
fn trained_on_warning(model: &Model, dir: &Path) -> Result<Option<String>, CliError> {
    let Some(info) = weldcheck_set::read_set_info(dir)? else { return Ok(None) };
    let this = trained_set(&info);
    Ok(model.training_sets.iter().find(|t| t.draws_like(&this)).map(|t| {
        format!(
            "warning: {} (seed {}, {}) draws the records of a set the model was trained on (seed {}, {} records): these figures are training figures, not a held-out score",
            dir.display(), this.seed, this.generator, t.seed, t.count
        )
    }))
}

/// Reads a set with its progress on stderr (`train reading DIR: 1200/24000 records …`).
fn load_with_progress(command: &'static str, dir: &Path, allow_incomplete: bool, judge_with: Option<&Model>) -> Result<Vec<Loaded>, CliError> {
    let progress = Progress::new(command, "records");
    let phase = format!("reading {}", dir.display());
    let report = |done: usize, total: usize| progress.set(&phase, done as u64, total as u64);
    match load_set_full(dir, &ImpactOptions::default(), allow_incomplete, Some(&report), judge_with) {
        Ok(set) => {
            progress.finish();
            Ok(set)
        }
        Err(e) => {
            progress.abandon();
            Err(e.into())
        }
    }
}

fn print_report(title: &str, r: &CvReport) {
    println!("{title}");
    println!("  accuracy (class and side): {:.2} %", 100.0 * r.accuracy);
    println!("  balanced accuracy:         {:.2} %", 100.0 * r.balanced_accuracy);
    println!("  smooth called defective:   {:.2} %", 100.0 * r.smooth_false_alarm);
    println!("  δ RMS relative error (|δ| ≥ 0.1 mm), all records: {:.1} %", 100.0 * r.delta_rms_rel);
    println!("  δ RMS relative error (|δ| ≥ 0.1 mm), records classed right: {:.1} %", 100.0 * r.delta_rms_rel_correct);
    print!("{}", r.confusion_text());
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    for (flag, rounds, leaves, rate) in
        [("", args.rounds, args.leaves, args.rate), ("height-", args.height_rounds, args.height_leaves, args.height_rate)]
    {
        if rounds == 0 {
            return Err(CliError::Usage(format!("--{flag}rounds 0: expected at least 1")));
        }
        if leaves < 2 {
            return Err(CliError::Usage(format!("--{flag}leaves {leaves}: expected at least 2")));
        }
        if !(rate > 0.0 && rate <= 1.0) {
            return Err(CliError::Usage(format!("--{flag}rate {rate}: expected a learning rate in (0, 1]")));
        }
    }
    if !(0.0..=1.0).contains(&args.smooth_false_alarm) {
        return Err(CliError::Usage(format!("--smooth-false-alarm {}: expected 0–1", args.smooth_false_alarm)));
    }
    // Checked before the sets are read and the model trained (minutes), not after.
    crate::report::check_out_file(&args.out, "--out", "model")?;
    let mut loaded = Vec::new();
    for dir in &args.dirs {
        let started = std::time::Instant::now();
        let set = load_with_progress("train", dir, args.allow_incomplete, None)?;
        println!("{}: {} records (read in {:.1} s)", dir.display(), set.len(), started.elapsed().as_secs_f64());
        loaded.extend(set);
    }
    let missing = weldcheck_detect::training::missing_classes(loaded.iter().map(|l| l.sample.label.class));
    if !missing.is_empty() {
        let names: Vec<String> = missing.iter().map(ToString::to_string).collect();
        return Err(CliError::Usage(format!(
            "no training record is {}: a model trained so never names it (a set's shard read alone holds only some classes: record i is of class i mod 6; train on whole sets)",
            names.join(", ")
        )));
    }
    // The matched filters first (their features are inputs of the classifier). The
    // cross-validation below reuses the filters fitted on every training record: they are
    // class means over thousands of welds, so its folds see almost nothing of themselves
    // through them; the held-out set's score has no such overlap.
    let filters = fit_filters(&loaded)?;
    let sets = [("two-box", Some(&filters.two_box)), ("one-box (one-channel records)", filters.one_box.as_ref())];
    for (name, set) in sets.into_iter().filter_map(|(n, s)| Some((n, s?))) {
        let (made, welds) = (set.filters.len(), set.filters.iter().map(|f| f.welds).sum::<usize>());
        println!(
            "matched filters, {name}: {made} from {welds} one-sided welds, background from {} stretches (Ledoit–Wolf shrinkage {})",
            set.background_windows.iter().sum::<usize>(),
            set.shrinkage.iter().map(|s| s.map_or("none (no background)".into(), |s| format!("{s:.4}"))).collect::<Vec<_>>().join(", ")
        );
    }
    apply_filters(&mut loaded, &filters);
    // What the model may be trusted on: the speeds, sample rates and channels it saw.
    let domain = TrainedDomain::of_records(loaded.iter().map(|l| (l.info.speed_kmh, l.info.sample_rate_hz, l.info.channels)));
    let samples: Vec<_> = loaded.into_iter().map(|l| l.sample).collect();

    let names: Vec<String> =
        args.dirs.iter().map(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()).collect();
    let opts = TrainOptions {
        class_rounds: args.rounds,
        class_leaves: args.leaves,
        class_rate: args.rate,
        seed: args.seed,
        regression_rounds: args.height_rounds,
        regression_leaves: args.height_leaves,
        regression_rate: args.height_rate,
    };
    // Boosting rounds on stderr, by phase: each fold's classifier and regressions, then the
    // model's.
    let rounds = Progress::new("train", "rounds");
    let result = fit_and_write(&args, &samples, &opts, &names, filters, domain, &rounds);
    match &result {
        Ok(_) => rounds.finish(),
        Err(_) => rounds.abandon(),
    }
    let model = result?;
    if let Some(h) = &args.holdout {
        print_scores("train", &model, h, "held-out set", args.allow_incomplete, false)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Cross-validates, trains the model, chooses its smooth threshold and writes it; boosting
/// rounds reported to `rounds`.
fn fit_and_write(
    args: &Args,
    samples: &[weldcheck_detect::Sample],
    opts: &TrainOptions,
    names: &[String],
    filters: weldcheck_detect::features::matched::FilterBank,
    domain: Option<TrainedDomain>,
    rounds: &Progress,
) -> Result<Model, CliError> {
    let report = |prefix: &'static str| move |phase: &str, done: usize, total: usize| rounds.set(&format!("{prefix}{phase}"), done as u64, total as u64);
    if args.folds > 0 {
        let cv_report = report("cross-validation ");
        let oof = out_of_fold(samples, args.folds, opts, Some(&cv_report))?;
        let left = if oof.left_over > 0 { format!(", {} records in every fold's training part", oof.left_over) } else { String::new() };
        print_report(&format!("{}-fold cross-validation ({} records judged{left}):", args.folds, oof.samples.len()), &score(&oof.samples, &oof.predictions));
    }
    let how = format!(
        "weldcheck train {} --rounds {} --leaves {} --rate {} --height-rounds {} --height-leaves {} --height-rate {} --seed {} --smooth-folds {} --smooth-false-alarm {} ({} records)",
        names.join(" "),
        args.rounds,
        args.leaves,
        args.rate,
        args.height_rounds,
        args.height_leaves,
        args.height_rate,
        args.seed,
        args.smooth_folds,
        args.smooth_false_alarm,
        samples.len()
    );
    let model_report = report("");
    let mut model = Trainer { opts, progress: Some(&model_report) }.train(samples, &how)?;
    model.matched_filters = Some(filters);
    model.domain = domain;
    model.training_sets = trained_sets(&args.dirs)?;
    if args.smooth_folds > 0 {
        // The threshold reads only the folds' class probabilities: their δ and λ regressions
        // are cut to one round (their full fits would be thrown away, five times).
        let class_only = TrainOptions { regression_rounds: 1, ..opts.clone() };
        let smooth_report = report("smooth threshold ");
        let oof = out_of_fold(samples, args.smooth_folds, &class_only, Some(&smooth_report))?;
        match choose_smooth_threshold(&oof.samples, &oof.predictions, args.smooth_false_alarm) {
            Some(t) => {
                println!(
                    "smooth threshold {:.3} ({}-fold out-of-fold on the training set): smooth called defective {:.2} % → {:.2} %, defective called smooth {:.2} % → {:.2} %",
                    t.threshold,
                    args.smooth_folds,
                    100.0 * t.false_alarm.0,
                    100.0 * t.false_alarm.1,
                    100.0 * t.missed.0,
                    100.0 * t.missed.1
                );
                model.smooth_threshold = Some(t.threshold);
            }
            None => println!("no smooth threshold: no smooth records in the training set"),
        }
    }
    // A model that `detect` would refuse is not written; the error names the part.
    model.validate().map_err(weldcheck_detect::DetectError::TrainedModel)?;
    write_atomic(&args.out, model.to_json().as_bytes())?;
    println!("wrote {}", args.out.display());
    Ok(model)
}
