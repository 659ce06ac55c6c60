//! The calibration: solver sweep, fits, and the versioned JSON file that holds them.
//!
//! Every number in the file is computed from the solver by [`calibrate`]; the only constants
//! are the sweep's definition and the reference study's law, kept beside ours for comparison.

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use weldcheck_record::excerpt;
use weldcheck_solver::params::Numerics;
use weldcheck_solver::{RunParams, simulate};

use crate::error::{AssessError, CalibrationFileError, FitError};
use crate::estimator::{AbaTable, ForceSurface, cross_validate};
use crate::fit::LineFit;
use crate::powerlaw::{Law, PowerLaw};
use crate::study::{FORCE_LIMIT_KN, REFERENCE_LAW};
use crate::relation::{ClassMasterLine, ClassRun, ClassSweepDefinition, class_master_lines, class_sweep};
use crate::root::{BRACKET_KMH, CriticalSpeed, critical_speed, weld_params};
use crate::spread::{Spread, SpreadDefinition, SpreadPoint, spread_bands};
use weldcheck_detect::error::Num;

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

/// How far, as a ratio, a weld's detected length λ may sit from a calibrated one λc and still
/// be judged by it: a factor 1.75 either way. What matters is how far the calibration's
/// ABA → force estimate drifts when the weld is longer or shorter than the swept one (the ABA
/// carries most of λ's effect). On the solver (δ 0.3 mm, 300 km/h, swept λc 0.1 m) the estimate
/// is 16 % low at λ 0.3 m and 12 % low at λ 0.05 m: a drift of at most 0.173 per unit of
/// |ln(λ/λc)|, which stays within the 10 % asked of the force for |ln(λ/λc)| ≤ 0.578, a factor
/// 1.78, taken down to 1.75. Between swept lengths the relation is interpolated in ln λ; beyond
/// the swept ends the nearest one is held, within this factor.
pub const WAVELENGTH_RATIO: f64 = 1.75;

/// What the calibration's sweep covers: the records `assess` may judge with it. Derived from
/// the sweep itself ([`Coverage::of_sweep`]), so it widens when the sweep does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    /// Train speeds swept, km/h: lowest and highest.
    pub speed_kmh: (f64, f64),
    /// Sample rates the sweep's records were made at, Hz (a record between two is read by
    /// interpolation, `relation::ClassRelations::around`).
    pub sample_rates_hz: Vec<f64>,
    /// Weld lengths swept, m.
    pub wavelengths_m: Vec<f64>,
    /// Signed weld heights swept, mm: lowest and highest.
    pub delta_mm: (f64, f64),
    /// The detector's classes the sweep's welds are (`convex`: the same convex weld on both
    /// rails; `concave` likewise; `one-sided-*` and `mixed` from the class sweep).
    pub classes: Vec<String>,
    /// ABA channels of the sweep's records.
    pub channels: usize,
}

impl Coverage {
    /// The coverage of a class sweep: its speeds, rates, weld lengths, classes and signed
    /// heights (each class's rail signs times the swept magnitudes).
    pub fn of_class_sweep(def: &ClassSweepDefinition) -> Coverage {
        let span = |v: &[f64]| v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        let signs: Vec<f64> = (def.classes.iter())
            .filter_map(|c| weldcheck_detect::Class::parse(c).and_then(crate::relation::class_signs))
            .flatten()
            .filter(|s| *s != 0.0)
            .collect();
        let heights: Vec<f64> = signs.iter().flat_map(|s| def.deltas_mm.iter().map(move |d| s * d)).collect();
        let mut rates = def.rates_hz();
        rates.sort_by(f64::total_cmp);
        Coverage {
            speed_kmh: span(&def.speeds_kmh),
            sample_rates_hz: rates,
            wavelengths_m: def.wavelengths_m.clone(),
            delta_mm: span(&heights),
            classes: def.classes.clone(),
            channels: 2,
        }
    }

    /// The coverage of a sweep: its points' speeds and heights, the definition's weld length,
    /// the solver's output rate. Every sweep run puts the same weld on both rails
    /// (`root::weld_params`) and records both axle boxes.
    pub fn of_sweep(definition: &SweepDefinition, sweep: &[SweepPoint], numerics: &Numerics) -> Coverage {
        let span = |f: &dyn Fn(&SweepPoint) -> f64| {
            sweep.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
        };
        let delta_mm = span(&|p| p.delta_mm);
        let mut classes = vec![];
        if delta_mm.1 > 0.0 {
            classes.push("convex".to_string());
        }
        if delta_mm.0 < 0.0 {
            classes.push("concave".to_string());
        }
        Coverage {
            speed_kmh: span(&|p| p.speed_kmh),
            sample_rates_hz: vec![numerics.sample_rate_hz],
            wavelengths_m: vec![definition.wavelength_m],
            delta_mm,
            classes,
            channels: 2,
        }
    }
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
    /// What the sweep covers (absent in files written before it was recorded: then derived
    /// from the sweep on loading).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage: Option<Coverage>,
    pub sweep: Vec<SweepPoint>,
    pub critical_speeds: Vec<CriticalSpeed>,
    /// The sweep over every class the detector names ([`crate::relation`]); absent in files
    /// written before it: then `assess` covers the convex sweep only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub class_sweep_definition: Option<ClassSweepDefinition>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub class_runs: Vec<ClassRun>,
    /// Master line per class and speed band, from `class_runs`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub class_master_lines: Vec<ClassMasterLine>,
    /// The force's spread over drawn systems and rough rail ([`crate::spread`]), read with the
    /// class sweep; absent in files without one: then the interval is the relations' own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread: Option<Spread>,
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
    /// The sweep over every class; `None`: the convex sweep only.
    pub classes: Option<ClassSweepDefinition>,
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
            classes: Some(ClassSweepDefinition::default()),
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
    let mut cal = fit_calibration(opts, &base, sweep, critical_speeds)?;
    if let Some(def) = &opts.classes {
        done.store(0, std::sync::atomic::Ordering::Relaxed);
        let runs = class_sweep(&opts.base, def, &|total| tick("class sweep", total))?;
        cal.set_class_sweep(def.clone(), runs)?;
    }
    Ok(cal)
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
        return Err(FitError::TooFewCriticalSpeeds { found: found.len() }.into());
    }
    let (ds, vs): (Vec<f64>, Vec<f64>) = found.into_iter().unzip();
    let critical_speed_law = PowerLaw::fit(&ds, &vs, REFERENCE_LAW.delta0_mm, REFERENCE_LAW.v0_kmh, opts.level)?;
    let sweep_definition = SweepDefinition {
        wavelength_m: opts.wavelength_m,
        deltas_mm: opts.deltas_mm.clone(),
        speeds_kmh: opts.speeds_kmh.clone(),
        bracket_kmh: crate::root::BRACKET_KMH,
    };
    let coverage = Some(Coverage::of_sweep(&sweep_definition, &sweep, &base.numerics));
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
        sweep_definition,
        coverage,
        sweep,
        critical_speeds,
        class_sweep_definition: None,
        class_runs: vec![],
        class_master_lines: vec![],
        spread: None,
        solver: SolverSettings { numerics: base.numerics.clone(), base: base.clone() },
    })
}

impl Calibration {
    /// Stores a class sweep with its master lines, and the coverage it gives.
    pub fn set_class_sweep(&mut self, def: ClassSweepDefinition, runs: Vec<ClassRun>) -> Result<(), AssessError> {
        self.class_master_lines = class_master_lines(&def, &runs)?;
        self.coverage = Some(Coverage::of_class_sweep(&def));
        self.class_sweep_definition = Some(def);
        self.class_runs = runs;
        Ok(())
    }

    /// Stores a spread sweep's rails with the bands they give (needs the class sweep, whose
    /// relations read them).
    pub fn set_spread(&mut self, definition: SpreadDefinition, points: Vec<SpreadPoint>) -> Result<(), AssessError> {
        if self.class_relations().is_none() {
            return Err(AssessError::Param { name: "spread sweep".into(), why: "needs the class sweep, whose relations read its records".into() });
        }
        let bands = spread_bands(&points, self);
        self.spread = Some(Spread { definition, points, bands });
        Ok(())
    }

    /// The static load of one wheel of the calibration's vehicle with its sprung mass scaled
    /// by `sprung_factor`, kN: (factor × sprung mass + wheelset mass)·g/2.
    pub fn wheel_load_kn(&self, sprung_factor: f64) -> f64 {
        let mut v = self.solver.base.vehicle.clone();
        v.sprung_mass_kg *= sprung_factor;
        v.static_wheel_load_kn()
    }

    /// The class sweep's relations, when the file has one.
    pub fn class_relations(&self) -> Option<crate::relation::ClassRelations<'_>> {
        self.class_sweep_definition.as_ref().map(|def| crate::relation::ClassRelations { def, runs: &self.class_runs })
    }

    /// The coverage the file's sweeps give: the class sweep's, else the convex sweep's.
    fn derived_coverage(&self) -> Coverage {
        match &self.class_sweep_definition {
            Some(def) => Coverage::of_class_sweep(def),
            None => Coverage::of_sweep(&self.sweep_definition, &self.sweep, &self.solver.numerics),
        }
    }

    /// The options this calibration was made with (to remake or refit it).
    pub fn options(&self) -> CalibrateOptions {
        CalibrateOptions {
            force_limit_kn: self.force_limit_kn,
            level: self.level,
            wavelength_m: self.sweep_definition.wavelength_m,
            deltas_mm: self.sweep_definition.deltas_mm.clone(),
            speeds_kmh: self.sweep_definition.speeds_kmh.clone(),
            base: self.solver.base.clone(),
            classes: self.class_sweep_definition.clone(),
        }
    }

    /// What the calibration covers: the stored coverage (which [`Calibration::validate`]
    /// checks is the sweep's), else the sweep's.
    pub fn coverage(&self) -> Coverage {
        self.coverage.clone().unwrap_or_else(|| self.derived_coverage())
    }

    /// The sweep as an ABA table.
    pub fn table(&self) -> Result<AbaTable, FitError> {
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
        let bad = |source: CalibrationFileError| AssessError::Calibration { file: name.to_string(), source };
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| bad(CalibrationFileError::NotJson(e)))?;
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == VERSION as u64 => {}
            Some(found) => return Err(bad(CalibrationFileError::Version { found })),
            None => return Err(bad(CalibrationFileError::NoVersion)),
        }
        let cal: Calibration = serde_json::from_value(value).map_err(|e| bad(CalibrationFileError::Fields(e)))?;
        cal.validate().map_err(|source| AssessError::InvalidCalibration { file: name.to_string(), source })?;
        Ok(cal)
    }

    /// Reads a calibration file.
    pub fn load(path: &Path) -> Result<Calibration, AssessError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| AssessError::Calibration { file: name.clone(), source: CalibrationFileError::Read(e) })?;
        Calibration::from_json(&text, &name)
    }

    /// Checks every value of the calibration against what the physics and the fits require,
    /// naming the field path: numbers finite; the force limit, master-line slopes, the laws'
    /// A, B, δ0 and v0, the sweep's heights, speeds and forces positive; spreads and ABA
    /// peaks ≥ 0; fractions in their ranges; intervals ordered around their estimates; the
    /// sweep a δ-major grid of its definition; the law's A and B those of its log-space line;
    /// the force surface positive and rising with δ over 0–500 km/h (the solver's validated
    /// range, where `assess` uses it); the solver's base parameters in their ranges.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        use CalibrationError as E;
        let c = Checker;
        c.positive("force_limit_kn", self.force_limit_kn)?;
        c.open_fraction("level", self.level)?;
        for (name, m) in [("master_line", &self.master_line), ("master_line_down", &self.master_line_down)] {
            let f = |k: &str| format!("{name}.{k}");
            // A contact force is compressive: the line's force at zero ABA is not below 0.
            c.at_least(&f("intercept_kn"), m.intercept_kn, 0.0)?;
            c.positive(&f("slope_kn_per_ms2"), m.slope_kn_per_ms2)?;
            c.fraction(&f("r2"), m.r2)?;
            c.at_least(&f("residual_sd_kn"), m.residual_sd_kn, 0.0)?;
            c.positive(&f("aba_limit_ms2"), m.aba_limit_ms2)?;
            c.around(&f("intercept_ci_kn"), m.intercept_ci_kn, m.intercept_kn)?;
            c.around(&f("slope_ci_kn_per_ms2"), m.slope_ci_kn_per_ms2, m.slope_kn_per_ms2)?;
            c.count(&f("n"), m.n, 3)?;
            c.at_least(&f("aba_mean_ms2"), m.aba_mean_ms2, 0.0)?;
            c.positive(&f("aba_sxx"), m.aba_sxx)?;
        }
        let surf = &self.force_surface;
        let terms = ["1", "delta_mm", "speed_kmh", "delta_mm*speed_kmh"];
        if surf.terms != terms {
            return Err(E::Terms { expected: terms.join(", ") });
        }
        if surf.coefficients.len() != 4 {
            return Err(E::Length { field: "force_surface.coefficients".into(), len: surf.coefficients.len(), expected: 4 });
        }
        for (i, &v) in surf.coefficients.iter().enumerate() {
            c.finite(&format!("force_surface.coefficients[{i}]"), v)?;
        }
        // F is linear in δ and in v: positive at δ = 0 and rising with δ at both ends of
        // 0–500 km/h makes it positive and rising over the whole domain.
        let k = &surf.coefficients;
        for v in [0.0, BRACKET_KMH.1] {
            let (smooth, rise) = (k[0] + k[2] * v, k[1] + k[3] * v);
            if !(smooth > 0.0 && rise > 0.0 && smooth.is_finite() && rise.is_finite()) {
                return Err(E::Surface { speed_kmh: v, force_kn: smooth, per_mm: rise });
            }
        }
        c.fraction("force_surface.r2", surf.r2)?;
        c.at_least("force_surface.residual_sd_kn", surf.residual_sd_kn, 0.0)?;
        c.count("force_surface.n", surf.n, 5)?;
        let est = &self.estimator;
        c.at_least("estimator.cv_rms_kn", est.cv_rms_kn, 0.0)?;
        c.at_least("estimator.cv_max_abs_kn", est.cv_max_abs_kn, 0.0)?;
        c.count("estimator.cv_n", est.cv_n, 2)?;
        let law = &self.critical_speed_law;
        c.positive("critical_speed_law.A", law.a)?;
        c.positive("critical_speed_law.B", law.b)?;
        c.around("critical_speed_law.A_ci", law.a_ci, law.a)?;
        c.around("critical_speed_law.B_ci", law.b_ci, law.b)?;
        c.positive("critical_speed_law.delta0_mm", law.delta0_mm)?;
        c.positive("critical_speed_law.v0_kmh", law.v0_kmh)?;
        c.open_fraction("critical_speed_law.level", law.level)?;
        let lf = &law.log_fit;
        c.finite("critical_speed_law.log_fit.intercept", lf.intercept)?;
        c.finite("critical_speed_law.log_fit.slope", lf.slope)?;
        c.fraction("critical_speed_law.log_fit.r2", lf.r2)?;
        c.at_least("critical_speed_law.log_fit.residual_sd", lf.residual_sd, 0.0)?;
        c.count("critical_speed_law.log_fit.n", lf.n, 3)?;
        c.finite("critical_speed_law.log_fit.x_mean", lf.x_mean)?;
        c.positive("critical_speed_law.log_fit.sxx", lf.sxx)?;
        // A and B are the line's, which gives the speed interval: they must agree.
        c.agrees("critical_speed_law.A", law.a, lf.intercept.exp(), "exp(log_fit.intercept)")?;
        c.agrees("critical_speed_law.B", law.b, -lf.slope, "−log_fit.slope")?;
        // The study's published law, reported beside weldcheck's: any other value misquotes it.
        let r = &self.reference_law;
        c.agrees("reference_law.A", r.a, REFERENCE_LAW.a, "value in the study")?;
        c.agrees("reference_law.B", r.b, REFERENCE_LAW.b, "value in the study")?;
        c.agrees("reference_law.delta0_mm", r.delta0_mm, REFERENCE_LAW.delta0_mm, "value in the study")?;
        c.agrees("reference_law.v0_kmh", r.v0_kmh, REFERENCE_LAW.v0_kmh, "value in the study")?;
        let sd = &self.sweep_definition;
        c.positive("sweep_definition.wavelength_m", sd.wavelength_m)?;
        c.increasing("sweep_definition.deltas_mm", &sd.deltas_mm)?;
        c.increasing("sweep_definition.speeds_kmh", &sd.speeds_kmh)?;
        c.positive("sweep_definition.bracket_kmh[0]", sd.bracket_kmh.0)?;
        if !(sd.bracket_kmh.1 > sd.bracket_kmh.0 && sd.bracket_kmh.1.is_finite()) {
            return Err(E::Value { field: "sweep_definition.bracket_kmh[1]".into(), value: sd.bracket_kmh.1, expected: "a finite speed above bracket_kmh[0]".into() });
        }
        for (i, p) in self.sweep.iter().enumerate() {
            c.positive(&format!("sweep[{i}].max_force_kn"), p.max_force_kn)?;
            c.at_least(&format!("sweep[{i}].max_up_aba"), p.max_up_aba, 0.0)?;
            c.at_least(&format!("sweep[{i}].max_down_aba"), p.max_down_aba, 0.0)?;
        }
        self.table().map_err(E::Sweep)?;
        if self.critical_speeds.len() != sd.deltas_mm.len() {
            return Err(E::Length { field: "critical_speeds".into(), len: self.critical_speeds.len(), expected: sd.deltas_mm.len() });
        }
        for (i, (cs, &d)) in self.critical_speeds.iter().zip(&sd.deltas_mm).enumerate() {
            if cs.delta_mm != d {
                return Err(E::Value { field: format!("critical_speeds[{i}].delta_mm"), value: cs.delta_mm, expected: format!("{d} (sweep_definition.deltas_mm[{i}])") });
            }
            if let Some(v) = cs.speed_kmh {
                if !(v >= sd.bracket_kmh.0 && v <= sd.bracket_kmh.1) {
                    return Err(E::Value { field: format!("critical_speeds[{i}].speed_kmh"), value: v, expected: "a speed inside sweep_definition.bracket_kmh".into() });
                }
            }
        }
        let found = self.critical_speeds.iter().filter(|c| c.speed_kmh.is_some()).count();
        if found < 3 || found != lf.n {
            return Err(E::Law { found, n: lf.n });
        }
        // The fits must be fits of the sweep they were made from.
        let residuals = |pred: &dyn Fn(&SweepPoint) -> f64| self.sweep.iter().map(|p| p.max_force_kn - pred(p)).collect::<Vec<_>>();
        c.fits("force_surface", &residuals(&|p| surf.force_kn(p.delta_mm, p.speed_kmh)), surf.residual_sd_kn, 4)?;
        let up = self.master_line.line();
        c.fits("master_line", &residuals(&|p| up.predict(p.max_up_aba)), up.residual_sd, 2)?;
        let down = self.master_line_down.line();
        c.fits("master_line_down", &residuals(&|p| down.predict(p.max_down_aba)), down.residual_sd, 2)?;
        let log_resid: Vec<f64> = (self.critical_speeds.iter())
            .filter_map(|cs| cs.speed_kmh.map(|v| (v / law.v0_kmh).ln() - lf.predict((cs.delta_mm / law.delta0_mm).ln())))
            .collect();
        c.fits("critical_speed_law.log_fit", &log_resid, lf.residual_sd, 2)?;
        if self.solver.numerics != self.solver.base.numerics {
            return Err(E::Numerics);
        }
        self.validate_class_sweep()?;
        // A file may not claim more (or less) than its sweep covers.
        if let Some(stored) = &self.coverage {
            if *stored != self.derived_coverage() {
                return Err(E::Coverage);
            }
        }
        self.solver.base.clone().validate().map_err(E::Solver)?;
        // Last: the spread is read with the class relations, the coverage and the base load.
        self.validate_spread()
    }
}

impl Calibration {
    /// The class sweep: a grid of its definition (classes the swept ones, axes increasing,
    /// rates whole divisions of the base rate), every force positive and finite, every ABA
    /// peak ≥ 0, one peak pair per rate, and the master lines the fit of the runs.
    fn validate_class_sweep(&self) -> Result<(), CalibrationError> {
        use CalibrationError as E;
        let c = Checker;
        let Some(def) = &self.class_sweep_definition else {
            return if self.class_runs.is_empty() && self.class_master_lines.is_empty() { Ok(()) } else { Err(E::ClassSweep("class_runs without class_sweep_definition".into())) };
        };
        for (i, k) in def.classes.iter().enumerate() {
            if weldcheck_detect::Class::parse(k).and_then(crate::relation::class_signs).is_none() {
                return Err(E::ClassSweep(format!("class_sweep_definition.classes[{i}] = {k}: expected a swept class")));
            }
        }
        c.increasing("class_sweep_definition.deltas_mm", &def.deltas_mm)?;
        c.increasing("class_sweep_definition.speeds_kmh", &def.speeds_kmh)?;
        if def.wavelengths_m.len() < 2 {
            return Err(E::Count { field: "class_sweep_definition.wavelengths_m".into(), value: def.wavelengths_m.len(), least: 2 });
        }
        for (i, &l) in def.wavelengths_m.iter().enumerate() {
            c.positive(&format!("class_sweep_definition.wavelengths_m[{i}]"), l)?;
            if i > 0 && l <= def.wavelengths_m[i - 1] {
                return Checker::bad(&format!("class_sweep_definition.wavelengths_m[{i}]"), l, "above the one before");
            }
        }
        c.positive("class_sweep_definition.base_rate_hz", def.base_rate_hz)?;
        if def.decimation_factors.is_empty() || def.decimation_factors.iter().any(|&k| k == 0) {
            return Err(E::ClassSweep("class_sweep_definition.decimation_factors: expected whole factors ≥ 1".into()));
        }
        let grid = def.grid();
        if grid.len() != self.class_runs.len() {
            return Err(E::Length { field: "class_runs".into(), len: self.class_runs.len(), expected: grid.len() });
        }
        for (i, ((k, l, d, v), p)) in grid.iter().zip(&self.class_runs).enumerate() {
            if (&p.class, p.wavelength_m, p.delta_mm, p.speed_kmh) != (k, *l, *d, *v) {
                return Err(E::ClassSweep(format!("class_runs[{i}] is ({}, λ {}, δ {}, {} km/h): expected ({}, λ {l}, δ {d}, {v} km/h), the definition's order", excerpt(&p.class), p.wavelength_m, p.delta_mm, p.speed_kmh, excerpt(k))));
            }
            for (s, &f) in p.max_force_kn.iter().enumerate() {
                c.positive(&format!("class_runs[{i}].max_force_kn[{s}]"), f)?;
            }
            if p.max_up_aba.len() != def.decimation_factors.len() {
                return Err(E::Length { field: format!("class_runs[{i}].max_up_aba"), len: p.max_up_aba.len(), expected: def.decimation_factors.len() });
            }
            for (r, pair) in p.max_up_aba.iter().enumerate() {
                for (s, &a) in pair.iter().enumerate() {
                    c.at_least(&format!("class_runs[{i}].max_up_aba[{r}][{s}]"), a, 0.0)?;
                }
            }
        }
        let refit = class_master_lines(def, &self.class_runs).map_err(|e| E::ClassSweep(format!("class_master_lines: {e}")))?;
        if refit != self.class_master_lines {
            return Err(E::ClassSweep("class_master_lines differ from the fit of class_runs: expected the runs' own".into()));
        }
        Ok(())
    }

    /// The spread sweep's rails in range and its bands the ones they give.
    fn validate_spread(&self) -> Result<(), CalibrationError> {
        let Some(spread) = &self.spread else { return Ok(()) };
        let c = Checker;
        if self.class_relations().is_none() {
            return Err(CalibrationError::ClassSweep("spread: expected a class sweep to read it with".into()));
        }
        for (i, p) in spread.points.iter().enumerate() {
            let f = |k: &str| format!("spread.points[{i}].{k}");
            c.positive(&f("wavelength_m"), p.wavelength_m)?;
            c.positive(&f("speed_kmh"), p.speed_kmh)?;
            c.positive(&f("sample_rate_hz"), p.sample_rate_hz)?;
            c.positive(&f("wheel_load_kn"), p.wheel_load_kn)?;
            c.at_least(&f("max_up_aba"), p.max_up_aba, 0.0)?;
            c.positive(&f("max_force_kn"), p.max_force_kn)?;
            if p.rail > 1 {
                return Err(CalibrationError::Value { field: f("rail"), value: p.rail as f64, expected: "0 (left) or 1 (right)".into() });
            }
            if !(1..=2).contains(&p.channels) {
                return Err(CalibrationError::Value { field: f("channels"), value: p.channels as f64, expected: "1 or 2 ABA channels".into() });
            }
        }
        if spread_bands(&spread.points, self) != spread.bands {
            return Err(CalibrationError::ClassSweep("spread.bands differ from what spread.points read: expected the points' own".into()));
        }
        Ok(())
    }
}

/// A value of a calibration file out of its range; every variant names the field path.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    #[error("{field} = {}: expected {expected}", Num(*value))]
    Value { field: String, value: f64, expected: String },
    #[error("{field} = [{}, {}]: expected an ordered interval holding {}", Num(*lo), Num(*hi), Num(*estimate))]
    Interval { field: String, lo: f64, hi: f64, estimate: f64 },
    #[error("{field} = {}: expected {}, its {what}", Num(*value), Num(*expected))]
    Disagrees { field: String, value: f64, expected: f64, what: &'static str },
    #[error("{field} has {len} values: expected {expected}")]
    Length { field: String, len: usize, expected: usize },
    #[error(
        "{field} misses its point {point} by {}: expected at most {} (its residual_sd × √(n − coefficients)), the fit of the stored points",
        Num(*residual), Num(*bound)
    )]
    Residual { field: String, point: usize, residual: f64, bound: f64 },
    #[error("{field} = {value}: expected at least {least}")]
    Count { field: String, value: usize, least: usize },
    #[error("force_surface.terms: expected {expected}")]
    Terms { expected: String },
    #[error(
        "force_surface at {speed_kmh} km/h gives {} kN at δ 0 rising {} kN per mm: expected a positive force rising with δ over 0–500 km/h",
        Num(*force_kn), Num(*per_mm)
    )]
    Surface { speed_kmh: f64, force_kn: f64, per_mm: f64 },
    #[error("sweep: {0}")]
    Sweep(#[source] FitError),
    #[error("{found} critical speeds found, the law's log_fit.n is {n}: expected the same number, at least 3")]
    Law { found: usize, n: usize },
    #[error("solver.numerics differs from solver.base.numerics: expected the same")]
    Numerics,
    #[error("coverage differs from what the sweep covers (speeds, heights, sample rate, weld length): expected the sweep's own")]
    Coverage,
    #[error("solver.base: {0}")]
    Solver(weldcheck_solver::ParamError),
    #[error("{0}")]
    ClassSweep(String),
}

/// The range checks of [`Calibration::validate`], each naming its field.
struct Checker;

impl Checker {
    fn bad(field: &str, value: f64, expected: &str) -> Result<(), CalibrationError> {
        Err(CalibrationError::Value { field: field.into(), value, expected: expected.into() })
    }
    fn finite(&self, field: &str, v: f64) -> Result<(), CalibrationError> {
        if v.is_finite() { Ok(()) } else { Self::bad(field, v, "a finite number") }
    }
    fn positive(&self, field: &str, v: f64) -> Result<(), CalibrationError> {
        if v.is_finite() && v > 0.0 { Ok(()) } else { Self::bad(field, v, "> 0") }
    }
    fn at_least(&self, field: &str, v: f64, least: f64) -> Result<(), CalibrationError> {
        if v.is_finite() && v >= least { Ok(()) } else { Self::bad(field, v, &format!(">= {least}")) }
    }
    /// A share such as R² of a least-squares fit with an intercept: 0–1.
    fn fraction(&self, field: &str, v: f64) -> Result<(), CalibrationError> {
        if (0.0..=1.0).contains(&v) { Ok(()) } else { Self::bad(field, v, "a fraction in [0, 1]") }
    }
    /// A confidence level: strictly between 0 and 1.
    fn open_fraction(&self, field: &str, v: f64) -> Result<(), CalibrationError> {
        if v > 0.0 && v < 1.0 { Ok(()) } else { Self::bad(field, v, "a level between 0 and 1") }
    }
    fn count(&self, field: &str, value: usize, least: usize) -> Result<(), CalibrationError> {
        if value >= least { Ok(()) } else { Err(CalibrationError::Count { field: field.into(), value, least }) }
    }
    /// An interval: finite ends, lo ≤ estimate ≤ hi.
    fn around(&self, field: &str, (lo, hi): (f64, f64), estimate: f64) -> Result<(), CalibrationError> {
        if lo.is_finite() && hi.is_finite() && lo <= estimate && estimate <= hi {
            Ok(())
        } else {
            Err(CalibrationError::Interval { field: field.into(), lo, hi, estimate })
        }
    }
    /// Positive, finite and strictly increasing, at least 3 values (a sweep axis).
    fn increasing(&self, field: &str, v: &[f64]) -> Result<(), CalibrationError> {
        if v.len() < 3 {
            return Err(CalibrationError::Count { field: field.into(), value: v.len(), least: 3 });
        }
        for (i, &x) in v.iter().enumerate() {
            let f = format!("{field}[{i}]");
            self.positive(&f, x)?;
            if i > 0 && x <= v[i - 1] {
                return Self::bad(&f, x, &format!("above {field}[{}]", i - 1));
            }
        }
        Ok(())
    }
    /// The residuals of a least-squares fit of k coefficients to n points: each one's square
    /// is at most their sum, (n − k)·s², so |rᵢ| ≤ s·√(n − k) (to rounding) for the fit's
    /// stored residual sd s; a fit's stored values that break this are not that fit's.
    fn fits(&self, field: &str, residuals: &[f64], sd: f64, k: usize) -> Result<(), CalibrationError> {
        let bound = sd * (residuals.len().saturating_sub(k) as f64).sqrt();
        match residuals.iter().enumerate().find(|(_, r)| !(r.abs() <= bound * (1.0 + 1e-9) + 1e-9)) {
            None => Ok(()),
            Some((i, &r)) => Err(CalibrationError::Residual { field: field.into(), point: i, residual: r, bound }),
        }
    }

    /// Two stored forms of one number agree to rounding (relative 1e-9).
    fn agrees(&self, field: &str, value: f64, expected: f64, what: &'static str) -> Result<(), CalibrationError> {
        if (value - expected).abs() <= 1e-9 * expected.abs().max(1e-300) {
            Ok(())
        } else {
            Err(CalibrationError::Disagrees { field: field.into(), value, expected, what })
        }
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

    /// The shipped calibration with `edit` applied: the one-line error, which must name
    /// `want` (a field path, its value and what was expected).
    fn refused(edit: impl FnOnce(&mut serde_json::Value), want: &str) {
        let mut v = shipped();
        edit(&mut v);
        let e = Calibration::from_json(&v.to_string(), "cal.json").unwrap_err();
        assert!(matches!(e, AssessError::InvalidCalibration { .. }), "{e}");
        let s = e.to_string();
        assert!(s.starts_with("cal.json: invalid calibration: ") && s.contains(want) && !s.contains('\n') && s.len() < 300, "{s}\nwanted: {want}");
    }

    #[test]
    fn shipped_calibration_validates() {
        let c = Calibration::from_json(crate::SHIPPED_CALIBRATION, "cal.json").unwrap();
        assert_eq!(c.validate(), Ok(()));
    }

    #[test]
    fn coverage_is_the_sweeps_own() {
        let c = Calibration::from_json(crate::SHIPPED_CALIBRATION, "cal.json").unwrap();
        let cov = c.coverage();
        assert_eq!((cov.speed_kmh, cov.delta_mm), ((60.0, 450.0), (-0.4, 0.4)));
        let classes = ["convex", "concave", "one-sided-convex", "one-sided-concave", "mixed"].map(String::from).to_vec();
        let rates = vec![2048.0, 2560.0, 5120.0, 6400.0, 10240.0, 12800.0, 25600.0, 51200.0];
        assert_eq!((cov.sample_rates_hz, cov.wavelengths_m, cov.classes, cov.channels), (rates, vec![0.05, 0.1, 0.2, 0.3], classes, 2));
        // A file that claims more than its sweep covers is refused.
        refused(|v| v["coverage"]["speed_kmh"][0] = serde_json::json!(40.0), "coverage differs from what the sweep covers");
        refused(|v| v["coverage"]["classes"] = serde_json::json!(["convex", "concave"]), "coverage differs");
        // The class sweep must be a grid of its definition, and its master lines its fit.
        refused(|v| { v["class_runs"].as_array_mut().unwrap().pop(); }, "class_runs has 799 values: expected 800");
        refused(|v| v["class_runs"][3]["speed_kmh"] = serde_json::json!(230.0), "class_runs[3] is (convex, λ 0.05, δ 0.05, 230 km/h)");
        refused(|v| v["class_runs"][3]["max_force_kn"][1] = serde_json::json!(-1.0), "class_runs[3].max_force_kn[1] = -1: expected > 0");
        refused(|v| v["class_runs"][3]["max_up_aba"][2][0] = serde_json::json!(-1.0), "class_runs[3].max_up_aba[2][0] = -1");
        refused(|v| v["class_runs"][3]["max_up_aba"][1][0] = serde_json::json!(900.0), "class_master_lines differ from the fit of class_runs");
        refused(|v| v["class_sweep_definition"]["classes"][0] = serde_json::json!("smooth"), "classes[0] = smooth: expected a swept class");
        // A file written before coverage was recorded: derived from its sweep.
        let mut v = shipped();
        v.as_object_mut().unwrap().remove("coverage");
        let old = Calibration::from_json(&v.to_string(), "old.json").unwrap();
        assert_eq!(old.coverage(), c.coverage());
    }

    #[test]
    fn every_value_is_range_checked_and_named() {
        use serde_json::json;
        refused(|v| v["critical_speed_law"]["A"] = json!(-1.0), "critical_speed_law.A = -1: expected > 0");
        refused(|v| v["critical_speed_law"]["B"] = json!(0.0), "critical_speed_law.B = 0: expected > 0");
        let a = shipped()["critical_speed_law"]["log_fit"]["intercept"].as_f64().unwrap().exp();
        refused(|v| v["critical_speed_law"]["A"] = json!(1.9), &format!("critical_speed_law.A = 1.9: expected {a}, its exp(log_fit.intercept)"));
        refused(|v| v["critical_speed_law"]["delta0_mm"] = json!(0.0), "critical_speed_law.delta0_mm = 0: expected > 0");
        refused(|v| v["critical_speed_law"]["v0_kmh"] = json!(-200.0), "critical_speed_law.v0_kmh = -200: expected > 0");
        refused(|v| v["critical_speed_law"]["B_ci"] = json!([1.3, 1.0]), "critical_speed_law.B_ci = [1.3, 1]: expected an ordered interval");
        refused(|v| v["reference_law"]["delta0_mm"] = json!(0.0), "reference_law.delta0_mm = 0: expected 0.2, its value in the study");
        refused(|v| v["force_surface"]["coefficients"][1] = json!(1e308), "force_surface misses its point 0 by -5.0000000000000006e306: expected at most ");
        refused(|v| v["force_surface"]["coefficients"][2] = json!(1e308), "force_surface at 500 km/h gives inf kN");
        refused(|v| v["sweep"][5]["max_force_kn"] = json!(500.0), "force_surface misses its point 5 by 4");
        refused(|v| v["critical_speeds"][5]["speed_kmh"] = json!(300.0), "critical_speed_law.log_fit misses its point 2");
        refused(|v| v["force_surface"]["coefficients"][0] = json!(-1e308), "force_surface at 0 km/h gives -1e308 kN at δ 0");
        refused(|v| v["force_surface"]["coefficients"][3] = json!(-1.0), "rising");
        refused(|v| v["master_line"]["slope_kn_per_ms2"] = json!(0.0), "master_line.slope_kn_per_ms2 = 0: expected > 0");
        refused(|v| v["master_line_down"]["slope_kn_per_ms2"] = json!(-0.3), "master_line_down.slope_kn_per_ms2 = -0.3: expected > 0");
        refused(|v| v["master_line"]["residual_sd_kn"] = json!(-1.0), "master_line.residual_sd_kn = -1: expected >= 0");
        refused(|v| v["master_line"]["r2"] = json!(1.5), "master_line.r2 = 1.5: expected a fraction in [0, 1]");
        refused(|v| v["estimator"]["cv_rms_kn"] = json!(-7.0), "estimator.cv_rms_kn = -7: expected >= 0");
        refused(|v| v["force_limit_kn"] = json!(0.0), "force_limit_kn = 0: expected > 0");
        refused(|v| v["level"] = json!(1.0), "level = 1: expected a level between 0 and 1");
        refused(|v| v["sweep"][5]["max_force_kn"] = json!(-10.0), "sweep[5].max_force_kn = -10: expected > 0");
        refused(|v| v["sweep"][5]["max_up_aba"] = json!(1e308), "master_line misses its point 5 by -");
        refused(|v| v["sweep_definition"]["speeds_kmh"][2] = json!(100.0), "sweep_definition.speeds_kmh[2] = 100: expected above sweep_definition.speeds_kmh[1]");
        refused(|v| v["sweep_definition"]["wavelength_m"] = json!(0.0), "sweep_definition.wavelength_m = 0: expected > 0");
        refused(|v| v["critical_speeds"][4]["speed_kmh"] = json!(900.0), "critical_speeds[4].speed_kmh = 900");
        refused(|v| v["solver"]["base"]["vehicle"]["wheelset_mass_kg"] = json!(-5.0), "solver.base: parameter vehicle.wheelset_mass_kg = -5");
    }

    #[test]
    fn the_spread_is_its_points_own() {
        let c = Calibration::from_json(crate::SHIPPED_CALIBRATION, "cal.json").unwrap();
        let spread = c.spread.as_ref().expect("the shipped calibration has a spread sweep");
        assert_eq!(spread.bands.len(), crate::relation::SPEED_BANDS_KMH.len());
        for b in &spread.bands {
            // Each band reads enough rails for its own quantiles, which hold the force read.
            assert!(b.n >= crate::spread::MIN_BAND_RAILS, "{b:?}");
            for e in [&b.load_stated, &b.load_unknown] {
                assert!(e.low < 0.0 && e.high > 0.0 && e.rms > 0.0, "{b:?}");
            }
        }
        refused(|v| v["spread"]["bands"][1]["load_stated"]["high"] = serde_json::json!(0.01), "spread.bands differ from what spread.points read");
        refused(|v| v["spread"]["points"][7]["max_force_kn"] = serde_json::json!(900.0), "spread.bands differ");
        refused(|v| v["spread"]["points"][7]["max_force_kn"] = serde_json::json!(-1.0), "spread.points[7].max_force_kn = -1: expected > 0");
        refused(|v| v["spread"]["points"][7]["channels"] = serde_json::json!(3), "spread.points[7].channels = 3: expected 1 or 2 ABA channels");
        refused(|v| v["spread"]["points"][7]["rail"] = serde_json::json!(2), "spread.points[7].rail = 2: expected 0 (left) or 1 (right)");
        // A file without one still loads: its interval is then the relations' own.
        let mut v = shipped();
        v.as_object_mut().unwrap().remove("spread");
        assert!(Calibration::from_json(&v.to_string(), "old.json").unwrap().spread.is_none());
    }

    #[test]
    fn missing_file_is_named() {
        one_line_naming(Calibration::load(Path::new("/nonexistent/cal.json")).unwrap_err(), "/nonexistent/cal.json", "cannot read");
    }
}
