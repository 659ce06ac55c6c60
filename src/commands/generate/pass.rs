//! A training record's pass in steady rolling: the case's weld site rolled as a short run
//! (`weldcheck_solver::simulate_run`), after the run's run-up (`numerics.run_up_s`) on the
//! case's roughness, on the run's uniform fine mesh. So a record's background before its weld
//! is what a recording train's is, not the wheelset's start from rest `start_before_weld_m`
//! before it (which rings the axle for longer than the 1.8 m a single pass rolls before its
//! weld: data/synthetic/README.md).

use std::sync::Arc;

use weldcheck_detect::label::Class;
use weldcheck_detect::synth::{Case, ROUGHNESS_STEP_M};
use weldcheck_record::Record;
use weldcheck_solver::irregularity::UniformProfile;
use weldcheck_solver::window::{self, run_up_m};
use weldcheck_solver::{RunSpec, SolverError, ValidParams, Weld, WeldRail, simulate_run};

/// A case's pass: its record (times from the first sample, 0 s, `start_before_weld_m` before
/// the weld), when the wheels pass the weld centre, s, and the max contact force per rail
/// while the wheel is on the weld's stretch ([`window::weld_stretch`]), kN, [left, right].
pub struct Pass {
    pub record: Record,
    pub weld_time_s: f64,
    pub max_force_kn: [f64; 2],
}

/// The welds of a case's site at `position_m`: one per rail with a weld; a smooth site is one
/// weld of height 0 on both rails (a weld there that shows nothing, so it has its peaks).
pub fn site_welds(case: &Case, position_m: f64) -> Vec<Weld> {
    if case.class == Class::Smooth {
        return vec![Weld { position_m, rail: WeldRail::Both, height_mm: 0.0, wavelength_m: case.lambda_m[0] }];
    }
    [WeldRail::Left, WeldRail::Right]
        .into_iter()
        .enumerate()
        .filter(|(side, _)| case.delta_mm[*side] != 0.0)
        .map(|(side, rail)| Weld { position_m, rail, height_mm: case.delta_mm[side], wavelength_m: case.lambda_m[side] })
        .collect()
}

/// Rolls the case's site with the pass's geometry (`p.weld_position_m` from a seat,
/// `start_before_weld_m` before the weld to `end_after_weld_m` after it) in steady rolling.
///
/// The run's seats lie at whole bays from its 0 m, so its weld is put at the first position
/// `start_before_weld_m` or more in that is `weld_position_m` from a seat; the run's samples
/// before the pass's start (under one bay of rail) are dropped.
pub fn roll(case: &Case, p: &ValidParams) -> Result<Pass, SolverError> {
    let bay = p.track.seat_spacing_m;
    let before = p.start_before_weld_m;
    let weld_m = ((before - p.weld_position_m) / bay - 1e-9).ceil() * bay + p.weld_position_m;
    let length_m = weld_m + p.end_after_weld_m;
    let run_up = run_up_m(p);
    // The case's roughness is drawn about the weld centre; the run's profile starts where its
    // wheel does, run_up before 0 m.
    let roughness = case.roughness.as_ref().map_or([None, None], |r| {
        [0, 1].map(|k| {
            Some(Arc::new(UniformProfile {
                start_m: -run_up,
                step_m: ROUGHNESS_STEP_M,
                height_mm: r[k].along(-run_up - weld_m, run_up + length_m),
            }))
        })
    });
    let spec = RunSpec { length_m, welds: site_welds(case, weld_m), roughness };
    let plan = window::plan(p, &spec)?;
    let mut record = window::run_header(p, &plan, &spec);
    let rate = p.numerics.sample_rate_hz;
    // The first sample kept: the wheel at the pass's start, weld_m - before into the run.
    let first = ((weld_m - before) / p.speed_ms() * rate).round() as u64;
    let mut k = 0u64;
    let mut sink = |s: &weldcheck_solver::Sample| -> std::io::Result<()> {
        if k >= first {
            record.time_s.push((k - first) as f64 / rate);
            for (col, v) in [(&mut record.aba_left, s.aba[0]), (&mut record.aba_right, s.aba[1])] {
                col.as_mut().expect("the header has the channel").push(v);
            }
            for (col, f) in [(&mut record.force_left_kn, s.force_n[0]), (&mut record.force_right_kn, s.force_n[1])] {
                col.as_mut().expect("the header has the channel").push(f * 1e-3);
            }
        }
        k += 1;
        Ok(())
    };
    let summary = simulate_run(p, &spec, &mut sink)?;
    let weld_time_s = weld_m / p.speed_ms() - first as f64 / rate;
    record.set_meta("source", "weldcheck generate");
    record.set_meta("weld_time_s", format!("{weld_time_s:.8}"));
    let mut max_force_kn = [0.0f64; 2];
    for w in &summary.welds {
        max_force_kn[0] = max_force_kn[0].max(w.left.max_force_kn);
        max_force_kn[1] = max_force_kn[1].max(w.right.max_force_kn);
    }
    Ok(Pass { record, weld_time_s, max_force_kn })
}

#[cfg(test)]
mod tests {
    use super::*;
    use weldcheck_detect::synth;
    use weldcheck_solver::{RunParams, simulate};

    /// The first case of set 5 from `index` on that `keep` accepts, and its parameters.
    fn case_where(keep: impl Fn(&Case) -> bool) -> (Case, ValidParams) {
        let case = (0..).map(|i| synth::draw(5, i, false)).find(|c| keep(c)).expect("some case");
        let p = crate::commands::generate::run_params(&case, true, &RunParams::default()).validate().expect("valid");
        (case, p)
    }

    fn with_run_up(p: &ValidParams, run_up_s: f64) -> ValidParams {
        let mut q = p.get().clone();
        q.numerics.run_up_s = run_up_s;
        q.validate().expect("valid")
    }

    /// ABA rms of the left channel over the samples before the weld, and of its difference
    /// from `other`'s.
    fn before_weld(a: &Pass, other: &Pass) -> (f64, f64) {
        let n = (a.weld_time_s * a.record.sample_rate_hz()) as usize - 4;
        let (x, y) = (&a.record.aba_left.as_ref().unwrap()[..n], &other.record.aba_left.as_ref().unwrap()[..n]);
        let rms = |f: &dyn Fn(usize) -> f64| ((0..n).map(|i| f(i).powi(2)).sum::<f64>() / n as f64).sqrt();
        (rms(&|i| x[i]), rms(&|i| x[i] - y[i]))
    }

    /// A rough pass's record before its weld is the same rail rolled after a longer run-up
    /// (0.4 s) to a few per cent of its level; started from rest where the run-up starts, it
    /// differs by about half its level (317.6 km/h: 1.3 and 30 of 57 m/s² rms when measured).
    #[test]
    fn a_rough_pass_starts_in_steady_rolling() {
        let (case, p) = case_where(|c| c.roughness.is_some() && c.speed_kmh > 250.0);
        let pass = roll(&case, &p).unwrap();
        let steady = roll(&case, &with_run_up(&p, 0.4)).unwrap();
        let from_rest = roll(&case, &with_run_up(&p, 0.0)).unwrap();
        let (level, off) = before_weld(&pass, &steady);
        let (_, off_from_rest) = before_weld(&from_rest, &steady);
        assert!(off < 0.1 * level, "{off} of {level} m/s²");
        assert!(off_from_rest > 0.3 * level, "{off_from_rest} of {level} m/s²");
    }

    /// A clean pass rolled after its run-up has the single pass's geometry (the weld as far
    /// into the record, as many samples) and peaks: the single pass's start from rest 1.8 m
    /// before the weld moves the force peaks by under 0.5 % and the ABA peaks by under 1 %
    /// (`solver/tests/physics.rs`, the start checks).
    #[test]
    fn a_pass_has_the_single_passes_geometry_and_peaks() {
        let (case, p) = case_where(|c| c.roughness.is_none() && c.class == Class::Convex && c.delta_mm[0] > 0.2);
        let pass = roll(&case, &p).unwrap();
        let single = simulate(&p).unwrap();
        let rate = p.numerics.sample_rate_hz;
        assert!((pass.weld_time_s - single.weld_time_s).abs() <= 0.5 / rate, "{} against {} s", pass.weld_time_s, single.weld_time_s);
        assert!(pass.record.time_s.len().abs_diff(single.time_s.len()) <= 1);
        let peak = |r: &[f64]| r.iter().cloned().fold(f64::MIN, f64::max);
        let rolled = [pass.record.aba_left.as_ref().unwrap(), pass.record.aba_right.as_ref().unwrap()];
        for (side, s) in [single.summary.left, single.summary.right].iter().enumerate() {
            let force = pass.max_force_kn[side] / s.max_force_kn - 1.0;
            assert!(force.abs() < 0.005, "side {side}: force {} against {} kN", pass.max_force_kn[side], s.max_force_kn);
            let (a, b) = (peak(rolled[side]), peak(&single.aba[side]));
            assert!((a / b - 1.0).abs() < 0.01, "side {side}: ABA {a} against {b} m/s²");
        }
    }
}
