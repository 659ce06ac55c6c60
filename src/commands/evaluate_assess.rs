//! `weldcheck evaluate --runs DIR --assess`: score `assess` on labelled whole runs made by
//! `generate --runs`, against the solver's own force at each weld (the welds file's
//! `max_force_kn`: the largest contact force over the weld's passage, on its rail, or the
//! larger of the two for a `both` row).
//!
//! Each row of a welds file with |δ| ≥ 0.1 mm is read on the event `assess` places nearest its
//! weld, within [`MATCH_M`]: the larger force of the row's rails as `assess` estimates it
//! (sides without an estimate left out), its 95 % interval and the event's status. Reported:
//! the force error, how often the interval holds the solver's force (per speed band), and
//! how the status fares against the solver's force and the limit. The record's static wheel
//! load is its `wheel_load_kn` header where it has one (runs made since 2026-12-18), else the
//! calibration's (the wider load-unknown interval).

use std::path::Path;

use weldcheck_assess::assessment::Status;
use weldcheck_assess::{AssessOptions, Calibration};
use weldcheck_detect::Model;
use weldcheck_detect::label::Class;

use crate::commands::assess::{Assessed, assess_events};
use crate::commands::evaluate_runs::{MATCH_M, RunRow, Site, read_runs, read_sites};
use crate::commands::events;
use crate::error::CliError;

/// The speed bands the interval's hold is reported in, km/h: the spread sweep's.
const BANDS_KMH: [(f64, f64); 3] = [(60.0, 160.0), (160.0, 300.0), (300.0, 450.0)];

/// One welds-file row read by `assess`.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    pub speed_kmh: f64,
    /// The solver's max force over the passage, kN.
    pub solver_kn: f64,
    /// `assess`'s estimate and its interval, kN.
    pub force_kn: f64,
    pub interval_kn: (f64, f64),
    /// The event's status.
    pub status: Status,
}

/// The rows of `sites` with |δ| ≥ 0.1 mm read on the `events` nearest them (within
/// [`MATCH_M`]); rows with no event there, or no estimate on their rails, are not read.
pub fn readings(sites: &[Site], events: &[Assessed]) -> Vec<Reading> {
    let mut out = vec![];
    for site in sites.iter().filter(|s| s.class != Class::Smooth) {
        let nearest = events
            .iter()
            .filter_map(|e| e.position_m.map(|p| ((p - site.position_m).abs(), e)))
            .filter(|(d, _)| *d <= MATCH_M)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((_, e)) = nearest else { continue };
        let a = &e.assessment;
        for row in site.forces.iter().filter(|r| r.height_mm.abs() >= 0.1) {
            let sides = row.rails.iter().filter_map(|&k| if k == 0 { a.left.as_ref() } else { a.right.as_ref() });
            let best = sides.filter(|s| s.max_force_kn.is_finite()).max_by(|x, y| x.max_force_kn.total_cmp(&y.max_force_kn));
            if let Some(s) = best {
                out.push(Reading { speed_kmh: a.speed_kmh, solver_kn: row.max_force_kn, force_kn: s.max_force_kn, interval_kn: s.max_force_interval_kn, status: a.status });
            }
        }
    }
    out
}

/// `assess`'s readings of every run in `dir` (in parallel).
fn read_all(dir: &Path, model: &Model, cal: &Calibration) -> Result<(Vec<Reading>, usize), CliError> {
    let runs: Vec<RunRow> = read_runs(dir)?;
    use rayon::prelude::*;
    let per_run: Vec<(Vec<Reading>, bool)> = runs
        .par_iter()
        .map(|row| {
            let sites = read_sites(&row.welds_file)?;
            let input = events::open(&row.file, &Default::default(), false)?;
            let judged = assess_events(input, model, cal, &AssessOptions::default())?;
            let load_stated = judged.events.first().is_some_and(|e| e.assessment.wheel_load_source != weldcheck_assess::WheelLoadSource::Calibration);
            Ok((readings(&sites, &judged.events), load_stated))
        })
        .collect::<Result<_, CliError>>()?;
    let stated = per_run.iter().filter(|(_, s)| *s).count();
    Ok((per_run.into_iter().flat_map(|(r, _)| r).collect(), stated))
}

fn pct(n: usize, d: usize) -> String {
    if d == 0 { "-".into() } else { format!("{:.1} % ({n}/{d})", 100.0 * n as f64 / d as f64) }
}

/// Whether `r`'s interval holds the solver's force.
fn holds(r: &Reading) -> bool {
    r.interval_kn.0 <= r.solver_kn && r.solver_kn <= r.interval_kn.1
}

/// Prints the assessment's report on the runs in `dir`, against the calibration's force limit.
pub fn report(dir: &Path, model: &Model, cal: &Calibration) -> Result<(), CliError> {
    let limit = cal.force_limit_kn;
    let (rows, stated) = read_all(dir, model, cal)?;
    let n_runs = read_runs(dir)?.len();
    println!("assess on {}: welds of |δ| ≥ 0.1 mm read on the event nearest them (each welds-file row; a `both` row by its rails' larger force)", dir.display());
    println!("  runs with their wheel load stated (a `wheel_load_kn` header): {stated} of {n_runs}; the others read at the calibration's, with the load-unknown interval");
    if rows.is_empty() {
        println!("  no weld read");
        return Ok(());
    }
    let rel: Vec<f64> = rows.iter().map(|r| (r.force_kn - r.solver_kn) / r.solver_kn).collect();
    let n = rel.len() as f64;
    let rms = (rel.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    let mean = rel.iter().sum::<f64>() / n;
    println!("  force error (estimate − solver): mean {:+.1} %, rms {:.1} %, over {} welds", 100.0 * mean, 100.0 * rms, rows.len());
    println!("  the solver's force within the interval: {}", pct(rows.iter().filter(|r| holds(r)).count(), rows.len()));
    for (lo, hi) in BANDS_KMH {
        let band: Vec<&Reading> = rows.iter().filter(|r| r.speed_kmh >= lo && r.speed_kmh < hi).collect();
        println!("    {lo:.0}–{hi:.0} km/h: {}", pct(band.iter().filter(|r| holds(r)).count(), band.len()));
    }
    let over: Vec<&Reading> = rows.iter().filter(|r| r.solver_kn > limit).collect();
    let count = |v: &[&Reading], f: &dyn Fn(&Reading) -> bool| v.iter().filter(|r| f(r)).count();
    println!(
        "  the solver over {limit} kN: {} welds; the event exceeds {}, not assessable {}, ok with the interval reaching the limit {}, ok below it {}",
        over.len(),
        count(&over, &|r| r.status == Status::Exceeds),
        count(&over, &|r| r.status == Status::NotAssessable),
        count(&over, &|r| r.status == Status::Ok && r.interval_kn.1 > limit),
        count(&over, &|r| r.status == Status::Ok && r.interval_kn.1 <= limit),
    );
    let within: Vec<&Reading> = rows.iter().filter(|r| r.solver_kn <= limit).collect();
    println!(
        "  the solver within {limit} kN: {} welds; the estimate over the limit on {} (the event may exceed on another rail), the interval reaching it on {}",
        within.len(),
        count(&within, &|r| r.force_kn > limit),
        count(&within, &|r| r.interval_kn.1 > limit),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::commands::evaluate_runs::RowForce;

    fn site(position_m: f64, class: Class, forces: Vec<RowForce>) -> Site {
        Site { position_m, class, height_mm: [0.2, 0.2], wavelength_m: [0.1, 0.1], forces }
    }

    #[test]
    fn a_row_is_read_on_the_nearest_event_within_reach_by_its_rails_larger_force() {
        // Events are the example's real assessment, moved and given other forces: only their
        // positions, sides and status are read.
        let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data/synthetic/example_weld.csv"));
        let rec = weldcheck_record::read_record(path, &Default::default()).unwrap();
        let model = weldcheck_detect::verdict::shipped_model().unwrap();
        let cal = weldcheck_assess::shipped_calibration().unwrap();
        let base = weldcheck_assess::assess_record(&rec, &model, &cal, &AssessOptions::default()).unwrap();
        let event = |at: f64, left: f64, right: f64| {
            let mut a = base.clone();
            a.left.as_mut().unwrap().max_force_kn = left;
            a.right.as_mut().unwrap().max_force_kn = right;
            Assessed { event: 1, time_s: 0.0, position_m: Some(at), assessment: a, sample_rate_hz: 25_600.0 }
        };
        let events = vec![event(10.25, 100.0, 150.0), event(10.1, 120.0, 130.0), event(20.0, 1.0, 1.0)];
        let both = RowForce { rails: vec![0, 1], height_mm: 0.2, max_force_kn: 125.0 };
        let small = RowForce { rails: vec![0], height_mm: 0.05, max_force_kn: 90.0 };
        let sites = [site(10.0, Class::Convex, vec![both.clone(), small]), site(30.0, Class::Convex, vec![both.clone()]), site(20.0, Class::Smooth, vec![both])];
        let r = readings(&sites, &events);
        // The event 0.1 m off, not the one 0.25 m off, by its rails' larger force; the small
        // row and the site with no event within 0.3 m unread; a smooth site never read.
        assert_eq!(r.len(), 1, "{r:?}");
        assert_eq!((r[0].solver_kn, r[0].force_kn), (125.0, 130.0));
    }
}
