//! `weldcheck evaluate --runs DIR --assess`: score `assess` on labelled whole runs made by
//! `generate --runs`, against the solver's own force at each weld rail (the welds file's
//! `max_force_kn`: the largest contact force over the weld's passage on its rail; the larger
//! of the two for a `both` row, which `generate --runs` does not write).
//!
//! Each row of a welds file with |δ| ≥ 0.1 mm is read on the event `assess` places nearest its
//! weld, within [`MATCH_M`], on its own rail: the estimated force, its 95 % interval and the
//! rail's status. Reported, over every run: the force error and how often the interval holds
//! the solver's force (per speed band, of the rails with an estimate), and each rail's status
//! against the solver's force and the limit (rails with no event or no estimate counted as
//! such). The record's static wheel load is its `wheel_load_kn` header where it has one (runs
//! made since 2026-12-18), else the calibration's (the wider load-unknown interval).

use std::path::Path;

use weldcheck_assess::assessment::Status;
use weldcheck_assess::{AssessOptions, Calibration};
use weldcheck_detect::Model;
use weldcheck_detect::label::Class;
use weldcheck_detect::scan::ScanOptions;

use crate::commands::assess::{Assessed, assess_events};
use crate::commands::evaluate_runs::{MATCH_M, RunRow, Site, read_runs, read_sites_with};
use crate::commands::events;
use crate::error::CliError;

/// The speed bands the interval's hold is reported in, km/h: the spread sweep's (the top one
/// holds its top speed).
const BANDS_KMH: [(f64, f64); 3] = [(60.0, 160.0), (160.0, 300.0), (300.0, 450.0)];

/// One weld rail (welds-file row) of |δ| ≥ 0.1 mm as `assess` read it.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    pub speed_kmh: f64,
    /// The solver's max force over the passage, kN.
    pub solver_kn: f64,
    /// What `assess` said of the rail; None where no event lies within [`MATCH_M`].
    pub side: Option<SideRead>,
}

/// A rail's estimate: force and interval (kN; NaN where it has none) and status.
#[derive(Clone, Debug, PartialEq)]
pub struct SideRead {
    pub force_kn: f64,
    pub interval_kn: (f64, f64),
    pub status: Status,
}

impl Reading {
    /// The estimate where there is one.
    fn estimate(&self) -> Option<&SideRead> {
        self.side.as_ref().filter(|s| s.force_kn.is_finite())
    }
}

/// The rows of `sites` with |δ| ≥ 0.1 mm read on the `events` nearest them (within
/// [`MATCH_M`]), each on its rails (a `both` row by the larger of its two estimates, none if
/// either has none), at the run's speed `speed_kmh`.
pub fn readings(sites: &[Site], events: &[Assessed], speed_kmh: f64) -> Vec<Reading> {
    let mut out = vec![];
    for site in sites.iter().filter(|s| s.class != Class::Smooth) {
        let nearest = events
            .iter()
            .filter_map(|e| e.position_m.map(|p| ((p - site.position_m).abs(), e)))
            .filter(|(d, _)| *d <= MATCH_M)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, e)| &e.assessment);
        for row in site.forces.iter().filter(|r| r.height_mm.abs() >= 0.1) {
            let side = nearest.map(|a| {
                let sides: Vec<_> = row.rails.iter().filter_map(|&k| if k == 0 { a.left.as_ref() } else { a.right.as_ref() }).collect();
                let complete = sides.len() == row.rails.len() && sides.iter().all(|s| s.max_force_kn.is_finite());
                match sides.into_iter().max_by(|x, y| x.max_force_kn.total_cmp(&y.max_force_kn)) {
                    Some(s) if complete => SideRead { force_kn: s.max_force_kn, interval_kn: s.max_force_interval_kn, status: s.status },
                    _ => SideRead { force_kn: f64::NAN, interval_kn: (f64::NAN, f64::NAN), status: Status::NotAssessable },
                }
            });
            out.push(Reading { speed_kmh: nearest.map_or(speed_kmh, |a| a.speed_kmh), solver_kn: row.max_force_kn, side });
        }
    }
    out
}

/// What the runs of a set gave: the readings, and the runs with events whose load was stated.
struct Read {
    readings: Vec<Reading>,
    load_stated: usize,
    with_events: usize,
}

fn read_all(runs: &[RunRow], scan: &ScanOptions, model: &Model, cal: &Calibration) -> Result<Read, CliError> {
    use rayon::prelude::*;
    let per_run: Vec<(Vec<Reading>, Option<bool>)> = runs
        .par_iter()
        .map(|row| {
            let sites = read_sites_with(&row.welds_file, true)?;
            let input = events::open(&row.file, &Default::default(), false)?;
            let judged = assess_events(input, scan, model, cal, &AssessOptions::default())?;
            // A run's events share its record's load.
            let load_stated = judged.events.first().map(|e| e.assessment.wheel_load_source != weldcheck_assess::WheelLoadSource::Calibration);
            Ok((readings(&sites, &judged.events, row.speed_kmh), load_stated))
        })
        .collect::<Result<_, CliError>>()?;
    Ok(Read {
        load_stated: per_run.iter().filter(|r| r.1 == Some(true)).count(),
        with_events: per_run.iter().filter(|r| r.1.is_some()).count(),
        readings: per_run.into_iter().flat_map(|r| r.0).collect(),
    })
}

fn pct(n: usize, d: usize) -> String {
    if d == 0 { "-".into() } else { format!("{:.1} % ({n}/{d})", 100.0 * n as f64 / d as f64) }
}

/// Whether `s`'s interval holds the solver's force `solver_kn`.
fn holds(s: &SideRead, solver_kn: f64) -> bool {
    s.interval_kn.0 <= solver_kn && solver_kn <= s.interval_kn.1
}

/// Prints the assessment's report on the runs in `dir` (every run, scanned with `scan`),
/// against the calibration's force limit.
pub fn report(dir: &Path, scan: &ScanOptions, model: &Model, cal: &Calibration) -> Result<(), CliError> {
    let limit = cal.force_limit_kn;
    let runs = read_runs(dir)?;
    let Read { readings: rows, load_stated, with_events } = read_all(&runs, scan, model, cal)?;
    println!("assess on {} (all {} runs): weld rails of |δ| ≥ 0.1 mm (each welds-file row), each read on its own rail of the event nearest it within {MATCH_M} m", dir.display(), runs.len());
    println!("  runs read with their wheel load stated (a `wheel_load_kn` header): {load_stated} of the {with_events} with events; the others at the calibration's, with the load-unknown interval");
    let est: Vec<(&SideRead, &Reading)> = rows.iter().filter_map(|r| r.estimate().map(|s| (s, r))).collect();
    println!(
        "  rails: {}; an estimate on {}, no estimate {}, no event within {MATCH_M} m {}",
        rows.len(),
        est.len(),
        rows.iter().filter(|r| r.side.is_some() && r.estimate().is_none()).count(),
        rows.iter().filter(|r| r.side.is_none()).count()
    );
    if est.is_empty() {
        return Ok(());
    }
    let rel: Vec<f64> = est.iter().map(|(s, r)| (s.force_kn - r.solver_kn) / r.solver_kn).collect();
    let n = rel.len() as f64;
    let rms = (rel.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    let mean = rel.iter().sum::<f64>() / n;
    println!("  force error (estimate − solver): mean {:+.1} %, rms {:.1} %", 100.0 * mean, 100.0 * rms);
    println!("  the solver's force within the interval: {}", pct(est.iter().filter(|(s, r)| holds(s, r.solver_kn)).count(), est.len()));
    for (k, (lo, hi)) in BANDS_KMH.into_iter().enumerate() {
        let top = k + 1 == BANDS_KMH.len();
        let band: Vec<_> = est.iter().filter(|(_, r)| r.speed_kmh >= lo && (r.speed_kmh < hi || top && r.speed_kmh <= hi)).collect();
        println!("    {lo:.0}–{hi:.0} km/h: {}", pct(band.iter().filter(|(s, r)| holds(s, r.solver_kn)).count(), band.len()));
    }
    let outside = est.iter().filter(|(_, r)| r.speed_kmh < BANDS_KMH[0].0 || r.speed_kmh > BANDS_KMH[2].1).count();
    if outside > 0 {
        println!("    outside {:.0}–{:.0} km/h: {outside} rails (in the figures above, not in a band)", BANDS_KMH[0].0, BANDS_KMH[2].1);
    }
    let over: Vec<&Reading> = rows.iter().filter(|r| r.solver_kn > limit).collect();
    let count = |v: &[&Reading], f: &dyn Fn(&Reading) -> bool| v.iter().filter(|r| f(r)).count();
    let status = |r: &Reading, st: Status| r.side.as_ref().is_some_and(|s| s.status == st);
    let reaching = |r: &Reading| r.estimate().is_some_and(|s| s.interval_kn.1 > limit);
    println!(
        "  the solver over {limit} kN: {} rails; the rail exceeds {}, not assessable {}, ok with the interval reaching the limit {}, ok below it {}, no event {}",
        over.len(),
        count(&over, &|r| status(r, Status::Exceeds)),
        count(&over, &|r| status(r, Status::NotAssessable)),
        count(&over, &|r| status(r, Status::Ok) && reaching(r)),
        count(&over, &|r| status(r, Status::Ok) && !reaching(r)),
        count(&over, &|r| r.side.is_none()),
    );
    let within: Vec<&Reading> = rows.iter().filter(|r| r.solver_kn <= limit).collect();
    println!(
        "  the solver within {limit} kN: {} rails; the rail exceeds {} (a false alarm), its interval reaching the limit {}",
        within.len(),
        count(&within, &|r| status(r, Status::Exceeds)),
        count(&within, &|r| reaching(r)),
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

    fn row(rails: &[usize], height_mm: f64, max_force_kn: f64) -> RowForce {
        RowForce { rails: rails.to_vec(), height_mm, max_force_kn }
    }

    #[test]
    fn each_weld_rail_is_read_on_its_own_rail_of_the_nearest_event_within_reach() {
        // Events are the example's real assessment, moved and given other forces: only their
        // positions and sides are read.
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
        let events = vec![event(10.25, 100.0, 150.0), event(10.1, 120.0, 130.0), event(20.31, 1.0, 1.0), event(40.0, 90.0, f64::NAN)];
        let sites = [
            // A mixed weld's two rows, a small row never read.
            site(10.0, Class::Mixed, vec![row(&[0], 0.3, 125.0), row(&[1], -0.2, 140.0), row(&[0], 0.05, 90.0)]),
            // The nearest event is 0.31 m off: no event.
            site(20.0, Class::OneSidedConvex, vec![row(&[1], 0.2, 110.0)]),
            site(30.0, Class::Smooth, vec![row(&[0, 1], 0.2, 100.0)]),
            // A `both` row with one side without an estimate: none.
            site(40.0, Class::Convex, vec![row(&[0, 1], 0.2, 100.0), row(&[0], 0.2, 95.0)]),
        ];
        let r = readings(&sites, &events, 300.0);
        let got: Vec<(f64, Option<f64>)> = r.iter().map(|x| (x.solver_kn, x.side.as_ref().map(|s| s.force_kn))).collect();
        assert_eq!(got.len(), 5, "{r:?}");
        // The event 0.1 m off, not the one 0.25 m off, each row on its own rail.
        assert_eq!((got[0], got[1]), ((125.0, Some(120.0)), (140.0, Some(130.0))));
        assert_eq!(got[2], (110.0, None));
        assert!(got[3].1.unwrap().is_nan() && r[3].estimate().is_none());
        assert_eq!(got[4], (95.0, Some(90.0)));
    }
}
