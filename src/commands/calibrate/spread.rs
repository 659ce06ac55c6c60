//! The spread sweep of `weldcheck calibrate`: records drawn as `weldcheck generate` draws them,
//! each weld rail's max upward ABA over the weld's passage beside the solver's force, for
//! [`weldcheck_assess::spread`] to read with the class relations.

use rayon::prelude::*;
use weldcheck_assess::spread::{SpreadDefinition, SpreadPoint};
use weldcheck_detect::label::Class;
use weldcheck_detect::synth;
use weldcheck_solver::RunParams;

use crate::commands::generate::{make_record, run_params};
use crate::error::CliError;

/// Records the shipped calibration's spread sweep draws: 800 with welds (one in six is
/// smooth), about 1300 weld rails, a few hundred in each speed band.
pub const SPREAD_RECORDS: usize = 960;

/// The seed of its draws: none of the training, validation or test sets' seeds
/// (`data/synthetic/README.md` lists them).
pub const SPREAD_SEED: u64 = 5151;

/// Where a rail's peak is read, m about the weld centre: from 0.1 m before the weld's start to
/// `after_m` past its end (the passage `assess` reads, 1.0 m past the impact).
fn passage_s(weld_time_s: f64, lambda_m: f64, after_m: f64, speed_kmh: f64) -> (f64, f64) {
    let v = speed_kmh / 3.6;
    (weld_time_s - (0.5 * lambda_m + 0.1) / v, weld_time_s + (0.5 * lambda_m + after_m) / v)
}

/// The largest upward ABA of `aba` over `start_s..=end_s` of the record's times, m/s² (0 when
/// the record only falls there).
fn max_up(time_s: &[f64], aba: &[f64], (start_s, end_s): (f64, f64)) -> f64 {
    time_s.iter().zip(aba).filter(|(t, _)| **t >= start_s && **t <= end_s).map(|(_, a)| *a).fold(0.0, f64::max)
}

/// The rails of drawn record `index`: every rail with a channel of a record with a weld
/// (a one-sided pair's smooth rail too, read at its weld's length).
fn record_points(seed: u64, index: u64, drawn_systems: bool, base: &RunParams, after_m: f64) -> Result<Vec<SpreadPoint>, CliError> {
    let case = synth::draw(seed, index, drawn_systems);
    if case.class == Class::Smooth {
        return Ok(vec![]);
    }
    let params = run_params(&case, false, base);
    let wheel_load_kn = params.vehicle.static_wheel_load_kn();
    let (rec, labels) = make_record(seed, index, false, drawn_systems, base)?;
    // make_record writes when the wheels pass the weld centre (generate's own header).
    let weld_time_s: f64 = rec.meta("weld_time_s").and_then(|t| t.parse().ok()).expect("a generated record has its weld_time_s");
    let welded: Vec<usize> = (0..2).filter(|&k| case.delta_mm[k] != 0.0).collect();
    let lambda = |k: usize| if case.delta_mm[k] != 0.0 { case.lambda_m[k] } else { case.lambda_m[welded[0]] };
    let channels: [Option<&Vec<f64>>; 2] = [rec.aba_left.as_ref(), rec.aba_right.as_ref()];
    Ok((0..2)
        .filter_map(|k| {
            let aba = channels[k]?;
            let span = passage_s(weld_time_s, lambda(k), after_m, case.speed_kmh);
            Some(SpreadPoint {
                record: index,
                class: labels.class.clone(),
                side: labels.side.clone(),
                rail: k,
                wavelength_m: lambda(k),
                speed_kmh: case.speed_kmh,
                sample_rate_hz: rec.sample_rate_hz(),
                clean: case.roughness.is_none(),
                channels: channels.iter().flatten().count(),
                wheel_load_kn,
                max_up_aba: max_up(&rec.time_s, aba, span),
                max_force_kn: labels.max_force_kn[k],
            })
        })
        .collect())
}

/// The spread sweep of `records` drawn records of seed `seed` on `base` (in parallel on
/// rayon's pool, collected in draw order), with `tick` after each record.
pub fn spread_sweep(
    seed: u64,
    records: usize,
    drawn_systems: bool,
    base: &RunParams,
    tick: &(dyn Fn(usize) + Sync),
) -> Result<(SpreadDefinition, Vec<SpreadPoint>), CliError> {
    let after_m = base.end_after_weld_m;
    let per_record = (0..records as u64)
        .into_par_iter()
        .map(|i| {
            let p = record_points(seed, i, drawn_systems, base, after_m);
            tick(records);
            p
        })
        .collect::<Result<Vec<_>, _>>()?;
    let definition = SpreadDefinition { seed, records, drawn_systems, draws_version: synth::DRAWS_VERSION };
    Ok((definition, per_record.into_iter().flatten().collect()))
}
