//! `weldcheck evaluate DIR [--model FILE]`: score a model on a labelled set made by
//! `weldcheck generate` — another seed, or one vehicle and track (`--fixed-system --config`)
//! — with the report `train --holdout` prints: balanced accuracy, smooth false alarms, the δ
//! error, the confusion matrix and where the errors are.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::commands::detect::load_model;
use crate::commands::train::print_scores;
use crate::error::CliError;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Set folder made by `weldcheck generate` (CSV records with manifest.csv or
    /// manifest_K_of_N.csv, or Parquet shards), holding one whole set unless --allow-incomplete.
    #[arg(required_unless_present = "runs", conflicts_with = "runs")]
    dir: Option<PathBuf>,
    /// Score the scan on whole runs instead: a folder made by `generate --runs` (runs.csv and
    /// each run's record and welds file). Each run's events (as `detect` finds them) are
    /// matched to its welds within ±0.3 m; printed: found rate by weld height, false events per
    /// km of weld-free track, position error, class and side accuracy of the found events.
    #[arg(long, value_name = "DIR")]
    runs: Option<PathBuf>,
    /// With --runs: the speeds, km/h, whose runs are also summed on their own (default
    /// 160–400, the high-speed band the run figures are quoted for).
    #[arg(long, value_name = "LO:HI", default_value = "160:400", requires = "runs")]
    speeds: String,
    /// With --runs: the scan's threshold, in robust spreads of the quiet blocks' envelope
    /// peaks above their median (to tune on one set and report on another).
    #[arg(long, value_name = "SIGMAS", requires = "runs")]
    threshold_sigmas: Option<f64>,
    /// With --runs: the same for the matched filters' statistic.
    #[arg(long, value_name = "SIGMAS", requires = "runs")]
    matched_sigmas: Option<f64>,
    /// With --runs: the same for the prediction residuals' envelopes.
    #[arg(long, value_name = "SIGMAS", requires = "runs")]
    residual_sigmas: Option<f64>,
    /// With --runs: the same for the solver's templates matched against the record's own
    /// background.
    #[arg(long, value_name = "SIGMAS", requires = "runs")]
    whitened_sigmas: Option<f64>,
    /// With --runs: under each run's row, a line for each weld site no event matched (its
    /// position, class, heights and lengths) and each false event (its position, class and status).
    #[arg(long, requires = "runs")]
    list: bool,
    /// With --runs: also score `assess` on every run (scanned with the thresholds given)
    /// against the solver's force at each weld rail (its welds file's `max_force_kn`): the
    /// force error, how often the 95 % interval holds the solver's force (per speed band), and
    /// each rail's status against the limit, by the shipped calibration.
    #[arg(long, requires = "runs")]
    assess: bool,
    /// Model file (default: the built-in one, data/synthetic/classifier.json).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Use a set folder with a shard missing or twice, or shards of several seeds, as it is.
    #[arg(long)]
    allow_incomplete: bool,
    /// Score each record as `detect` judges it, its δ and λ averaged over up to four sampling
    /// phases (a weld's features read five times, a smooth record's twice), instead of one
    /// reading of its features.
    #[arg(long, conflicts_with = "runs")]
    as_detect: bool,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let model = load_model(args.model.as_deref())?;
    if let Some(dir) = &args.runs {
        let bad = || CliError::Usage(format!("--speeds {}: expected LO:HI km/h, LO ≤ HI", args.speeds));
        let (lo, hi) = args.speeds.split_once(':').ok_or_else(bad)?;
        let (lo, hi): (f64, f64) = (lo.trim().parse().map_err(|_| bad())?, hi.trim().parse().map_err(|_| bad())?);
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(bad());
        }
        let mut scan = weldcheck_detect::scan::ScanOptions::default();
        if let Some(t) = args.threshold_sigmas {
            scan.threshold_sigmas = t;
        }
        if let Some(t) = args.matched_sigmas {
            scan.matched_sigmas = t;
        }
        if let Some(t) = args.residual_sigmas {
            scan.residual_sigmas = t;
        }
        if let Some(t) = args.whitened_sigmas {
            scan.whitened_sigmas = t;
        }
        scan.validate().map_err(|e| CliError::Usage(e.to_string()))?;
        crate::commands::evaluate_runs::report(dir, &model, (lo, hi), &scan, args.list)?;
        if args.assess {
            crate::commands::evaluate_assess::report(dir, &scan, &model, &weldcheck_assess::shipped_calibration()?)?;
        }
        return Ok(ExitCode::SUCCESS);
    }
    let dir = args.dir.as_ref().expect("clap requires DIR without --runs");
    print_scores("evaluate", &model, dir, "set", args.allow_incomplete, args.as_detect)?;
    Ok(ExitCode::SUCCESS)
}
