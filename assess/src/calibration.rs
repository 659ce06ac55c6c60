//! The calibration: solver sweep, fits, and the versioned JSON file that holds them.
//!
//! Every number in the file is computed from the solver by [`calibrate`]; the only constants
//! are the sweep's definition and the reference study's law, kept beside ours for comparison.

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use weldcheck_solver::params::Numerics;
use weldcheck_solver::{RunParams, simulate};

use crate::error::AssessError;
use crate::estimator::{AbaTable, ForceSurface, cross_validate};
use crate::fit::LineFit;
use crate::powerlaw::{Law, PowerLaw};
use crate::study::{FORCE_LIMIT_KN, REFERENCE_LAW};
use crate::root::{CriticalSpeed, critical_speed, weld_params};

/// The file format's version; loading refuses any other.
pub const VERSION: u32 = 1;

/// One solver run of the sweep (convex δ on both rails; the two sides agree for this
/// symmetric case, and the larger is kept).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    pub delta_mm: f64,
    pub speed_kmh: f64,
    /// Max contact force over the pass (integration rate), kN.
    pub max_force_kn: f64,
    /// Max upward ABA of the record at the output rate (what a record shows), m/s².
    pub max_up_aba: f64,
    /// Max downward ABA magnitude at the output rate, m/s².
    pub max_down_aba: f64,
}

/// A master line: max contact force against a peak ABA, with where it reaches the limit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MasterLine {
    pub intercept_kn: f64,
    pub slope_kn_per_ms2: f64,
    pub r2: f64,
    pub residual_sd_kn: f64,
    /// The ABA at which the line reaches the force limit, m/s².
    pub aba_limit_ms2: f64,
    pub intercept_ci_kn: (f64, f64),
    pub slope_ci_kn_per_ms2: (f64, f64),
    pub n: usize,
    pub aba_mean_ms2: f64,
    pub aba_sxx: f64,
}

impl MasterLine {
    /// The master line of fit `f` (force kN against ABA m/s²), its ABA limit at `limit_kn` and
    /// its intervals at confidence `level`.
    pub fn from_fit(f: &LineFit, limit_kn: f64, level: f64) -> MasterLine {
        MasterLine {
            intercept_kn: f.intercept,
            slope_kn_per_ms2: f.slope,
            r2: f.r2,
            residual_sd_kn: f.residual_sd,
            aba_limit_ms2: f.solve_for_x(limit_kn).unwrap_or(f64::NAN),
            intercept_ci_kn: f.intercept_ci(level),
            slope_ci_kn_per_ms2: f.slope_ci(level),
            n: f.n,
            aba_mean_ms2: f.x_mean,
            aba_sxx: f.sxx,
        }
    }

    /// The line as a fit (for predictions and intervals).
    pub fn line(&self) -> LineFit {
        LineFit {
            intercept: self.intercept_kn,
            slope: self.slope_kn_per_ms2,
            r2: self.r2,
            residual_sd: self.residual_sd_kn,
            n: self.n,
            x_mean: self.aba_mean_ms2,
            sxx: self.aba_sxx,
        }
    }
}

/// What the sweep covers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepDefinition {
    pub wavelength_m: f64,
    pub deltas_mm: Vec<f64>,
    pub speeds_kmh: Vec<f64>,
    pub bracket_kmh: (f64, f64),
}

/// Cross-validated spread of the ABA → force estimate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EstimatorFit {
    pub method: String,
    pub cv_rms_kn: f64,
    pub cv_max_abs_kn: f64,
    pub cv_n: usize,
}

/// The solver settings the calibration was made with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverSettings {
    pub numerics: Numerics,
    /// The full base parameters (welds set per run).
    pub base: RunParams,
}

/// The calibration file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    pub version: u32,
    pub force_limit_kn: f64,
    /// Confidence level of every interval.
    pub level: f64,
    pub master_line: MasterLine,
    pub master_line_down: MasterLine,
    pub force_surface: ForceSurface,
    pub estimator: EstimatorFit,
    pub critical_speed_law: PowerLaw,
    /// The reference study's law, for comparison only.
    pub reference_law: Law,
    pub sweep_definition: SweepDefinition,
    pub sweep: Vec<SweepPoint>,
    pub critical_speeds: Vec<CriticalSpeed>,
    pub solver: SolverSettings,
}

/// What to calibrate.
#[derive(Clone, Debug)]
pub struct CalibrateOptions {
    pub force_limit_kn: f64,
    pub level: f64,
    pub wavelength_m: f64,
    pub deltas_mm: Vec<f64>,
    pub speeds_kmh: Vec<f64>,
    pub base: RunParams,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            force_limit_kn: FORCE_LIMIT_KN,
            level: 0.95,
            wavelength_m: 0.1,
            // 0.05, 0.10, …, 0.40 mm, written as k/100 so each is the nearest double.
            deltas_mm: (1..=8).map(|k| (5 * k) as f64 / 100.0).collect(),
            // 8 speeds evenly from 160 to 450 km/h.
            speeds_kmh: (0..8).map(|i| 160.0 + 290.0 * i as f64 / 7.0).collect(),
            base: RunParams::default(),
        }
    }
}

impl CalibrateOptions {
    fn check(&self) -> Result<(), AssessError> {
        let bad = |name: &str, why: String| Err(AssessError::Param { name: name.into(), why });
        if !(self.force_limit_kn.is_finite() && self.force_limit_kn > 0.0) {
            return bad("force_limit_kn", format!("{} kN: expected a positive number", self.force_limit_kn));
        }
        if !(self.level > 0.0 && self.level < 1.0) {
            return bad("level", format!("{}: expected between 0 and 1", self.level));
        }
        if self.deltas_mm.len() < 3 || self.speeds_kmh.len() < 3 {
            return bad("sweep", "needs at least 3 heights and 3 speeds".into());
        }
        Ok(())
    }

    fn base_for_sweep(&self) -> RunParams {
        let mut p = self.base.clone();
        p.left.wavelength_m = self.wavelength_m;
        p.right.wavelength_m = self.wavelength_m;
        p
    }
}

/// Progress reports: (phase, done, total).
pub type Progress<'a> = &'a (dyn Fn(&str, usize, usize) + Sync);

/// One sweep run.
pub fn sweep_point(base: &RunParams, delta_mm: f64, speed_kmh: f64) -> Result<SweepPoint, AssessError> {
    let p = weld_params(base, delta_mm, speed_kmh).validate().map_err(weldcheck_solver::SolverError::from)?;
    let sim = simulate(&p)?;
    let peak = |a: &[f64]| a.iter().copied().fold(0.0, f64::max);
    let trough = |a: &[f64]| -a.iter().copied().fold(0.0, f64::min);
    Ok(SweepPoint {
        delta_mm,
        speed_kmh,
        max_force_kn: sim.summary.left.max_force_kn.max(sim.summary.right.max_force_kn),
        max_up_aba: peak(&sim.aba[0]).max(peak(&sim.aba[1])),
        max_down_aba: trough(&sim.aba[0]).max(trough(&sim.aba[1])),
    })
}

/// Runs the sweep and the critical-speed searches (in parallel on rayon's pool) and fits.
/// Deterministic: results are collected in input order and no wall time is kept.
pub fn calibrate(opts: &CalibrateOptions, progress: Progress) -> Result<Calibration, AssessError> {
    opts.check()?;
    let base = opts.base_for_sweep();
    let grid: Vec<(f64, f64)> =
        opts.deltas_mm.iter().flat_map(|&d| opts.speeds_kmh.iter().map(move |&v| (d, v))).collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let tick = |phase: &str, total: usize| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(phase, n, total);
    };
    let sweep = grid
        .par_iter()
        .map(|&(d, v)| {
            let p = sweep_point(&base, d, v);
            tick("sweep", grid.len());
            p
        })
        .collect::<Result<Vec<_>, _>>()?;
    done.store(0, std::sync::atomic::Ordering::Relaxed);
    let critical_speeds = opts
        .deltas_mm
        .par_iter()
        .map(|&d| {
            let c = critical_speed(&base, d, opts.force_limit_kn);
            tick("critical speeds", opts.deltas_mm.len());
            c
        })
        .collect::<Result<Vec<_>, _>>()?;
    fit_calibration(opts, &base, sweep, critical_speeds)
}

/// Every fit of the calibration, from the sweep points and critical speeds (pure).
pub fn fit_calibration(
    opts: &CalibrateOptions,
    base: &RunParams,
    sweep: Vec<SweepPoint>,
    critical_speeds: Vec<CriticalSpeed>,
) -> Result<Calibration, AssessError> {
    let force: Vec<f64> = sweep.iter().map(|p| p.max_force_kn).collect();
    let up: Vec<f64> = sweep.iter().map(|p| p.max_up_aba).collect();
    let down: Vec<f64> = sweep.iter().map(|p| p.max_down_aba).collect();
    let master_line = MasterLine::from_fit(&LineFit::fit(&up, &force)?, opts.force_limit_kn, opts.level);
    let master_line_down = MasterLine::from_fit(&LineFit::fit(&down, &force)?, opts.force_limit_kn, opts.level);
    let force_surface = ForceSurface::fit(&sweep)?;
    let table = AbaTable::new(&opts.deltas_mm, &opts.speeds_kmh, &sweep)?;
    let resid = cross_validate(&table, &force_surface, &sweep);
    let cv_rms_kn = (resid.iter().map(|r| r * r).sum::<f64>() / resid.len() as f64).sqrt();
    let estimator = EstimatorFit {
        method: "height from the sweep's ABA table at the record's speed, force from the fitted surface".into(),
        cv_rms_kn,
        cv_max_abs_kn: resid.iter().fold(0.0, |m, r| m.max(r.abs())),
        cv_n: resid.len(),
    };
    let found: Vec<(f64, f64)> =
        critical_speeds.iter().filter_map(|c| c.speed_kmh.map(|v| (c.delta_mm, v))).collect();
    if found.len() < 3 {
        return Err(AssessError::Fit(format!(
            "only {} weld heights have a critical speed within 100–500 km/h; the law needs 3",
            found.len()
        )));
    }
    let (ds, vs): (Vec<f64>, Vec<f64>) = found.into_iter().unzip();
    let critical_speed_law = PowerLaw::fit(&ds, &vs, REFERENCE_LAW.delta0_mm, REFERENCE_LAW.v0_kmh, opts.level)?;
    Ok(Calibration {
        version: VERSION,
        force_limit_kn: opts.force_limit_kn,
        level: opts.level,
        master_line,
        master_line_down,
        force_surface,
        estimator,
        critical_speed_law,
        reference_law: REFERENCE_LAW,
        sweep_definition: SweepDefinition {
            wavelength_m: opts.wavelength_m,
            deltas_mm: opts.deltas_mm.clone(),
            speeds_kmh: opts.speeds_kmh.clone(),
            bracket_kmh: crate::root::BRACKET_KMH,
        },
        sweep,
        critical_speeds,
        solver: SolverSettings { numerics: base.numerics.clone(), base: base.clone() },
    })
}

impl Calibration {
    /// The options this calibration was made with (to remake or refit it).
    pub fn options(&self) -> CalibrateOptions {
        CalibrateOptions {
            force_limit_kn: self.force_limit_kn,
            level: self.level,
            wavelength_m: self.sweep_definition.wavelength_m,
            deltas_mm: self.sweep_definition.deltas_mm.clone(),
            speeds_kmh: self.sweep_definition.speeds_kmh.clone(),
            base: self.solver.base.clone(),
        }
    }

    /// The sweep as an ABA table.
    pub fn table(&self) -> Result<AbaTable, AssessError> {
        AbaTable::new(&self.sweep_definition.deltas_mm, &self.sweep_definition.speeds_kmh, &self.sweep)
    }

    /// The weld heights over which the law was fitted, mm.
    pub fn law_range_mm(&self) -> (f64, f64) {
        let ds = self.critical_speeds.iter().filter(|c| c.speed_kmh.is_some()).map(|c| c.delta_mm);
        ds.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| (lo.min(d), hi.max(d)))
    }

    /// Pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("calibration serializes");
        s.push('\n');
        s
    }

    /// Parses and checks a calibration; errors are one line naming `name`.
    pub fn from_json(text: &str, name: &str) -> Result<Calibration, AssessError> {
        let bad = |why: String| AssessError::Calibration { file: name.to_string(), why };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| bad(format!("not JSON ({e})")))?;
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == VERSION as u64 => {}
            Some(v) => return Err(bad(format!("version {v}, this weldcheck reads version {VERSION}"))),
            None => return Err(bad("missing or non-integer \"version\"".into())),
        }
        let cal: Calibration = serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
        cal.check().map_err(bad)?;
        Ok(cal)
    }

    /// Reads a calibration file.
    pub fn load(path: &Path) -> Result<Calibration, AssessError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| AssessError::Calibration { file: name.clone(), why: format!("cannot read: {e}") })?;
        Calibration::from_json(&text, &name)
    }

    fn check(&self) -> Result<(), String> {
        let finite = |name: &str, v: f64| if v.is_finite() { Ok(()) } else { Err(format!("{name} is not a finite number")) };
        if !(self.force_limit_kn > 0.0) {
            return Err(format!("force_limit_kn {} must be positive", self.force_limit_kn));
        }
        for (n, v) in [
            ("master_line.intercept_kn", self.master_line.intercept_kn),
            ("master_line.slope_kn_per_ms2", self.master_line.slope_kn_per_ms2),
            ("master_line.residual_sd_kn", self.master_line.residual_sd_kn),
            ("critical_speed_law.A", self.critical_speed_law.a),
            ("critical_speed_law.B", self.critical_speed_law.b),
            ("estimator.cv_rms_kn", self.estimator.cv_rms_kn),
        ] {
            finite(n, v)?;
        }
        if self.force_surface.coefficients.len() != 4 {
            return Err(format!("force_surface has {} coefficients, expected 4", self.force_surface.coefficients.len()));
        }
        if !(self.level > 0.0 && self.level < 1.0) {
            return Err(format!("level {} must be between 0 and 1", self.level));
        }
        if self.estimator.cv_n < 2 {
            return Err("estimator.cv_n must be at least 2".into());
        }
        self.table().map_err(|e| e.to_string().trim_start_matches("fit: ").to_string())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> serde_json::Value {
        serde_json::from_str(crate::SHIPPED_CALIBRATION).unwrap()
    }

    fn one_line_naming(e: AssessError, file: &str, what: &str) {
        let s = e.to_string();
        assert!(s.starts_with(file) && s.contains(what) && !s.contains('\n'), "{s}");
    }

    #[test]
    fn shipped_file_loads() {
        let c = Calibration::from_json(crate::SHIPPED_CALIBRATION, "cal.json").unwrap();
        assert_eq!(c.version, VERSION);
        assert!(c.master_line.aba_limit_ms2 > 0.0);
    }

    #[test]
    fn not_json_is_one_line_naming_the_file() {
        one_line_naming(Calibration::from_json("{ not json", "bad.json").unwrap_err(), "bad.json", "not JSON");
        one_line_naming(Calibration::from_json("", "empty.json").unwrap_err(), "empty.json", "not JSON");
    }

    #[test]
    fn wrong_or_missing_version() {
        let mut v = shipped();
        v["version"] = 2.into();
        one_line_naming(Calibration::from_json(&v.to_string(), "v2.json").unwrap_err(), "v2.json", "version 2");
        v.as_object_mut().unwrap().remove("version");
        one_line_naming(Calibration::from_json(&v.to_string(), "nov.json").unwrap_err(), "nov.json", "version");
    }

    #[test]
    fn missing_field_is_named() {
        let mut v = shipped();
        v["master_line"].as_object_mut().unwrap().remove("r2");
        one_line_naming(Calibration::from_json(&v.to_string(), "m.json").unwrap_err(), "m.json", "r2");
        let mut v = shipped();
        v.as_object_mut().unwrap().remove("critical_speed_law");
        one_line_naming(Calibration::from_json(&v.to_string(), "m.json").unwrap_err(), "m.json", "critical_speed_law");
    }

    #[test]
    fn inconsistent_values_are_refused() {
        let mut v = shipped();
        v["force_limit_kn"] = (-1.0).into();
        one_line_naming(Calibration::from_json(&v.to_string(), "f.json").unwrap_err(), "f.json", "force_limit_kn");
        let mut v = shipped();
        v["sweep"].as_array_mut().unwrap().pop();
        one_line_naming(Calibration::from_json(&v.to_string(), "s.json").unwrap_err(), "s.json", "sweep");
    }

    #[test]
    fn missing_file_is_named() {
        one_line_naming(Calibration::load(Path::new("/nonexistent/cal.json")).unwrap_err(), "/nonexistent/cal.json", "cannot read");
    }
}
