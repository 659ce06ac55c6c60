//! The calibration over every class the detector names: solver runs of each class's pair of
//! welds over height, weld length λ, speed, and the record's sample rate, and the ABA → force
//! relation `assess` reads for one rail of a detected weld.
//!
//! **Sample rate.** A record's peak ABA is the peak of the solver's signal after the
//! anti-alias low-pass (cut-off 0.4·fs, `weldcheck_solver::output::CUTOFF_FRACTION`) and
//! sampling. Both depend on the impact's spectrum, which moves with speed and λ: the low-pass
//! takes off the content above 0.4·fs (most of the peak at 2 kHz, little at 25.6 kHz), and the
//! sampling instant misses the true peak by up to half a period. No one factor of the rate
//! corrects that over speeds and weld lengths, so the relation is built at several rates:
//! each run is made once at [`ClassSweepDefinition::base_rate_hz`] and decimated through the
//! solver's own filter to each swept rate, and a record between two swept rates is read by
//! interpolation in ln(fs). The sampling instant is random relative to the weld, so the
//! stored peak at a rate is the mean over every sampling phase of the sampled peak.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use weldcheck_detect::{Class, DefectSide};
use weldcheck_solver::output::antialias_taps;
use weldcheck_solver::{RunParams, simulate};

use crate::error::AssessError;
use crate::fit::LineFit;

/// A swept class and the signed height on [left, right] per unit weld height: the one-sided
/// classes carry the weld on the left, mixed the convex weld on the left. The vehicle and
/// track are left–right symmetric, so a weld on the right is read from the mirrored run.
pub const CLASSES: [(Class, [f64; 2]); 5] = [
    (Class::Convex, [1.0, 1.0]),
    (Class::Concave, [-1.0, -1.0]),
    (Class::OneSidedConvex, [1.0, 0.0]),
    (Class::OneSidedConcave, [-1.0, 0.0]),
    (Class::Mixed, [1.0, -1.0]),
];

/// The rail signs of a swept class.
pub fn class_signs(class: Class) -> Option<[f64; 2]> {
    CLASSES.iter().find(|(c, _)| *c == class).map(|(_, s)| *s)
}

/// What the class sweep covers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassSweepDefinition {
    pub classes: Vec<String>,
    /// Weld height magnitudes, mm (the class gives each rail's sign).
    pub deltas_mm: Vec<f64>,
    pub wavelengths_m: Vec<f64>,
    pub speeds_kmh: Vec<f64>,
    /// The rate each run is made at, Hz.
    pub base_rate_hz: f64,
    /// The swept rates are `base_rate_hz / factor`.
    pub decimation_factors: Vec<usize>,
}

impl Default for ClassSweepDefinition {
    fn default() -> Self {
        ClassSweepDefinition {
            classes: CLASSES.iter().map(|(c, _)| c.to_string()).collect(),
            deltas_mm: vec![0.05, 0.1, 0.2, 0.3, 0.4],
            wavelengths_m: vec![0.05, 0.1, 0.2, 0.3],
            speeds_kmh: vec![60.0, 100.0, 160.0, 220.0, 280.0, 340.0, 400.0, 450.0],
            // 51.2 kHz, and through whole factors the common logger rates down to 2.048 kHz.
            base_rate_hz: 51_200.0,
            decimation_factors: vec![1, 2, 4, 5, 8, 10, 20, 25],
        }
    }
}

impl ClassSweepDefinition {
    /// The swept sample rates, Hz, falling.
    pub fn rates_hz(&self) -> Vec<f64> {
        self.decimation_factors.iter().map(|&k| self.base_rate_hz / k as f64).collect()
    }

    /// The runs' (class, λ, δ, speed), class-major, then λ, δ, speed.
    pub fn grid(&self) -> Vec<(String, f64, f64, f64)> {
        let mut g = vec![];
        for c in &self.classes {
            for &l in &self.wavelengths_m {
                for &d in &self.deltas_mm {
                    for &v in &self.speeds_kmh {
                        g.push((c.clone(), l, d, v));
                    }
                }
            }
        }
        g
    }
}

/// One run of the class sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassRun {
    pub class: String,
    pub wavelength_m: f64,
    /// Weld height magnitude, mm.
    pub delta_mm: f64,
    pub speed_kmh: f64,
    /// Max contact force over the pass (integration rate), kN, [left, right].
    pub max_force_kn: [f64; 2],
    /// Per swept rate (definition order): the mean over sampling phases of the sampled max
    /// upward ABA, m/s², [left, right].
    pub max_up_aba: Vec<[f64; 2]>,
}

/// The mean over the `factor` sampling phases of the max of `signal` (at the base rate)
/// low-passed by the solver's anti-alias filter for decimation by `factor` and sampled every
/// `factor`-th sample. Only the samples near the raw peak are filtered: the filtered peak lies
/// within the filter's span of it.
pub fn sampled_peak(signal: &[f64], factor: usize) -> f64 {
    let n = signal.len();
    let peak_at = (0..n).max_by(|&a, &b| signal[a].total_cmp(&signal[b])).unwrap_or(0);
    if factor <= 1 {
        return signal.get(peak_at).copied().unwrap_or(0.0).max(0.0);
    }
    let taps = antialias_taps(factor);
    let half = (taps.len() / 2) as isize;
    let reach = taps.len() as isize;
    let last = n as isize - 1;
    let lo = (peak_at as isize - reach).max(0);
    let hi = (peak_at as isize + reach).min(last);
    let mut best = vec![f64::NEG_INFINITY; factor];
    for c in lo..=hi {
        let y: f64 = taps.iter().enumerate().map(|(i, t)| t * signal[(c + i as isize - half).clamp(0, last) as usize]).sum();
        let phase = c as usize % factor;
        best[phase] = best[phase].max(y);
    }
    (best.iter().sum::<f64>() / factor as f64).max(0.0)
}

/// One run: the class's welds at height `delta_mm` and length λ on `base` at `speed_kmh`.
pub fn class_run(base: &RunParams, def: &ClassSweepDefinition, class: &str, wavelength_m: f64, delta_mm: f64, speed_kmh: f64) -> Result<ClassRun, AssessError> {
    let signs = Class::parse(class).and_then(class_signs).ok_or_else(|| AssessError::Param { name: "class sweep".into(), why: format!("class {class}: expected one of the swept classes") })?;
    let mut p = base.clone();
    p.speed_kmh = speed_kmh;
    p.numerics.sample_rate_hz = def.base_rate_hz;
    for (rail, s) in [&mut p.left, &mut p.right].into_iter().zip(signs) {
        rail.weld_mm = s * delta_mm;
        rail.wavelength_m = wavelength_m;
    }
    let valid = p.validate().map_err(weldcheck_solver::SolverError::from)?;
    let sim = simulate(&valid)?;
    let max_up_aba = def.decimation_factors.iter().map(|&k| [sampled_peak(&sim.aba[0], k), sampled_peak(&sim.aba[1], k)]).collect();
    Ok(ClassRun {
        class: class.into(),
        wavelength_m,
        delta_mm,
        speed_kmh,
        max_force_kn: [sim.summary.left.max_force_kn, sim.summary.right.max_force_kn],
        max_up_aba,
    })
}

/// Every run of the class sweep, in the definition's order (in parallel on rayon's pool).
pub fn class_sweep(base: &RunParams, def: &ClassSweepDefinition, tick: &(dyn Fn(usize) + Sync)) -> Result<Vec<ClassRun>, AssessError> {
    let grid = def.grid();
    grid.par_iter()
        .map(|(c, l, d, v)| {
            let r = class_run(base, def, c, *l, *d, *v);
            tick(grid.len());
            r
        })
        .collect()
}

/// The speed bands the per-class master lines are fitted in, km/h: conventional lines, the
/// upgraded-line range, high speed. Ends inclusive: a run at a shared end is in both bands.
pub const SPEED_BANDS_KMH: [(f64, f64); 3] = [(60.0, 160.0), (160.0, 300.0), (300.0, 450.0)];

/// The rate the per-class master lines are drawn at, Hz (the solver's default output rate).
pub const MASTER_LINE_RATE_HZ: f64 = 25_600.0;

/// A master line of one class in one speed band: max force on the weld's rail (the convex one
/// for mixed) against its max upward ABA at [`MASTER_LINE_RATE_HZ`], over every swept λ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassMasterLine {
    pub class: String,
    pub speed_band_kmh: (f64, f64),
    pub intercept_kn: f64,
    pub slope_kn_per_ms2: f64,
    pub r2: f64,
    pub residual_sd_kn: f64,
    /// The ABA the band's runs reach, m/s²: lowest and highest (where the data run out).
    pub aba_range_ms2: (f64, f64),
    pub n: usize,
}

/// The per-class, per-band master lines of a class sweep.
pub fn class_master_lines(def: &ClassSweepDefinition, runs: &[ClassRun]) -> Result<Vec<ClassMasterLine>, AssessError> {
    let Some(r) = def.rates_hz().iter().position(|&f| f == MASTER_LINE_RATE_HZ) else {
        return Ok(vec![]);
    };
    let mut lines = vec![];
    for class in &def.classes {
        for &(lo, hi) in &SPEED_BANDS_KMH {
            let pts: Vec<&ClassRun> = runs.iter().filter(|p| &p.class == class && p.speed_kmh >= lo && p.speed_kmh <= hi).collect();
            let x: Vec<f64> = pts.iter().map(|p| p.max_up_aba[r][0]).collect();
            let y: Vec<f64> = pts.iter().map(|p| p.max_force_kn[0]).collect();
            let f = LineFit::fit(&x, &y)?;
            let range = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            lines.push(ClassMasterLine {
                class: class.clone(),
                speed_band_kmh: (lo, hi),
                intercept_kn: f.intercept,
                slope_kn_per_ms2: f.slope,
                r2: f.r2,
                residual_sd_kn: f.residual_sd,
                aba_range_ms2: range,
                n: f.n,
            });
        }
    }
    Ok(lines)
}

/// One rail's relation at one class, λ and rate: max up ABA and max force over δ × speed.
#[derive(Clone, Debug)]
pub struct Relation {
    pub deltas: Vec<f64>,
    pub speeds: Vec<f64>,
    /// `aba[i][j]`, `force[i][j]` at `deltas[i]`, `speeds[j]`.
    pub aba: Vec<Vec<f64>>,
    pub force: Vec<Vec<f64>>,
}

/// What a relation reads off an ABA peak.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The class's weld height magnitude, mm.
    pub delta_mm: f64,
    pub force_kn: f64,
    /// Below the smallest swept weld's ABA at this speed.
    pub below: bool,
    /// Above the largest swept weld's ABA: extrapolated.
    pub above: bool,
}

/// Linear interpolation weight of `x` between the nodes of increasing `axis`, held at the ends.
fn bracket(axis: &[f64], x: f64) -> (usize, usize, f64) {
    if axis.len() == 1 || x <= axis[0] {
        return (0, 0, 0.0);
    }
    let last = axis.len() - 1;
    if x >= axis[last] {
        return (last, last, 0.0);
    }
    let j = axis.windows(2).position(|w| x >= w[0] && x <= w[1]).unwrap_or(0);
    (j, j + 1, (x - axis[j]) / (axis[j + 1] - axis[j]))
}

/// Linear interpolation weight of `x` between the nodes of increasing `axis`, continued along
/// the first and last segments beyond the ends (a weight below 0 or above 1 there).
fn segment(axis: &[f64], x: f64) -> (usize, usize, f64) {
    if axis.len() == 1 {
        return (0, 0, 0.0);
    }
    let j = axis.windows(2).position(|w| x <= w[1]).unwrap_or(axis.len() - 2);
    (j, j + 1, (x - axis[j]) / (axis[j + 1] - axis[j]))
}

/// The least-squares slope of force against ABA through a relation's (δ, ABA, force) nodes at
/// one speed, kN per m/s² (0 when the ABA does not vary).
fn master_slope(nodes: &[(f64, f64, f64)]) -> f64 {
    let n = nodes.len() as f64;
    let (ma, mf) = (nodes.iter().map(|x| x.1).sum::<f64>() / n, nodes.iter().map(|x| x.2).sum::<f64>() / n);
    let sxx: f64 = nodes.iter().map(|x| (x.1 - ma).powi(2)).sum();
    let sxy: f64 = nodes.iter().map(|x| (x.1 - ma) * (x.2 - mf)).sum();
    if sxx > 0.0 { sxy / sxx } else { 0.0 }
}

impl Relation {
    /// Weld height and force at max upward ABA `aba` and speed v (speeds held at the swept
    /// ends): the ABA against δ at v is inverted piecewise linearly, the largest δ taken where
    /// it is not monotone (the conservative answer), then the force read at (δ, v).
    pub fn read(&self, aba: f64, speed_kmh: f64) -> Reading {
        let (j0, j1, w) = bracket(&self.speeds, speed_kmh);
        let at = |t: &Vec<Vec<f64>>, i: usize| (1.0 - w) * t[i][j0] + w * t[i][j1];
        let nodes: Vec<(f64, f64, f64)> = (0..self.deltas.len()).map(|i| (self.deltas[i], at(&self.aba, i), at(&self.force, i))).collect();
        let lerp = |a: (f64, f64, f64), b: (f64, f64, f64), t: f64| (a.0 + t * (b.0 - a.0), a.2 + t * (b.2 - a.2));
        let t_of = |a: (f64, f64, f64), b: (f64, f64, f64)| if b.1 == a.1 { 1.0 } else { (aba - a.1) / (b.1 - a.1) };
        for k in (0..nodes.len() - 1).rev() {
            let (a, b) = (nodes[k], nodes[k + 1]);
            if (a.1 <= aba && aba <= b.1) || (b.1 <= aba && aba <= a.1) {
                let (d, f) = lerp(a, b, t_of(a, b));
                return Reading { delta_mm: d, force_kn: f, below: false, above: false };
            }
        }
        let (first, second) = (nodes[0], nodes[1]);
        let (top, below_top) = (nodes[nodes.len() - 1], nodes[nodes.len() - 2]);
        let lowest = nodes.iter().map(|n| n.1).fold(f64::INFINITY, f64::min);
        if aba < lowest {
            let (d, f) = lerp(first, second, t_of(first, second));
            Reading { delta_mm: d.max(0.0), force_kn: f, below: true, above: false }
        } else {
            // Above the largest swept weld. Where the ABA saturates in δ (a short sunk weld the
            // wheel flies over, whatever its depth) the last segment is near vertical and
            // extrapolating along it runs the force away; the force is extrapolated instead
            // along the master line of this relation's own nodes at this speed (force linear
            // in ABA, the study's finding), and the height is the one whose force, continued
            // along the last segment in δ, is that force.
            let k = master_slope(&nodes).max(0.0);
            let force = top.2 + k * (aba - top.1);
            let df = top.2 - below_top.2;
            let d = if df > 0.0 { top.0 + (force - top.2) / df * (top.0 - below_top.0) } else { top.0 };
            Reading { delta_mm: d, force_kn: force, below: false, above: true }
        }
    }

    /// The lowest force any height of this relation reads off max upward ABA `aba` at speed
    /// v, kN: over every segment whose ABA spans it (the ABA need not rise with δ: a dip's
    /// saturates), the least; outside the swept welds' ABA, the reading's ([`Relation::read`]:
    /// above the largest, along the master line of the relation's own nodes).
    pub fn lowest_force(&self, aba: f64, speed_kmh: f64) -> f64 {
        let (j0, j1, w) = bracket(&self.speeds, speed_kmh);
        let at = |t: &Vec<Vec<f64>>, i: usize| (1.0 - w) * t[i][j0] + w * t[i][j1];
        let nodes: Vec<(f64, f64)> = (0..self.deltas.len()).map(|i| (at(&self.aba, i), at(&self.force, i))).collect();
        let crossing = nodes.windows(2).filter(|p| p[0].0.min(p[1].0) <= aba && aba <= p[0].0.max(p[1].0));
        let lowest = crossing
            .map(|p| if p[1].0 == p[0].0 { p[0].1.min(p[1].1) } else { p[0].1 + (aba - p[0].0) / (p[1].0 - p[0].0) * (p[1].1 - p[0].1) })
            .fold(f64::INFINITY, f64::min);
        if lowest.is_finite() { lowest } else { self.read(aba, speed_kmh).force_kn }
    }

    /// The max upward ABA of the smallest swept weld at speed v, m/s².
    pub fn smallest_weld_aba(&self, speed_kmh: f64) -> f64 {
        let (j0, j1, w) = bracket(&self.speeds, speed_kmh);
        (1.0 - w) * self.aba[0][j0] + w * self.aba[0][j1]
    }

    /// The force at height δ and speed v, kN: bilinear, the speeds held at the swept ends and
    /// the heights beyond them continued along the end segments (as [`Relation::read`]
    /// continues the height of an ABA above the largest swept weld's: the force read there
    /// is the force at that height); above the largest, a segment whose force falls with δ
    /// (a dip flown over) is held instead, so a deeper weld is never read as a gentler one.
    pub fn force_at(&self, delta_mm: f64, speed_kmh: f64) -> f64 {
        let (i0, i1, u) = segment(&self.deltas, delta_mm);
        let (j0, j1, w) = bracket(&self.speeds, speed_kmh);
        let row = |i: usize| (1.0 - w) * self.force[i][j0] + w * self.force[i][j1];
        let (f0, f1) = (row(i0), row(i1));
        if u > 1.0 { f1 + (f1 - f0).max(0.0) * (u - 1.0) } else { (1.0 - u) * f0 + u * f1 }
    }

    /// The height whose force at speed v is `force_kn` (piecewise linear in δ, the end
    /// segments extended), mm, not below 0.
    pub fn delta_for_force(&self, force_kn: f64, speed_kmh: f64) -> f64 {
        let nodes: Vec<(f64, f64)> = self.deltas.iter().map(|&d| (d, self.force_at(d, speed_kmh))).collect();
        let k = nodes.windows(2).position(|w| force_kn <= w[1].1.max(w[0].1)).unwrap_or(nodes.len() - 2);
        let ((d0, f0), (d1, f1)) = (nodes[k], nodes[k + 1]);
        let d = if f1 == f0 { d1 } else { d0 + (force_kn - f0) / (f1 - f0) * (d1 - d0) };
        d.max(0.0)
    }

    fn without(&self, row: Option<usize>, col: Option<usize>) -> Relation {
        let r: Vec<usize> = (0..self.deltas.len()).filter(|&i| Some(i) != row).collect();
        let c: Vec<usize> = (0..self.speeds.len()).filter(|&j| Some(j) != col).collect();
        let pick = |t: &Vec<Vec<f64>>| r.iter().map(|&i| c.iter().map(|&j| t[i][j]).collect()).collect();
        Relation { deltas: r.iter().map(|&i| self.deltas[i]).collect(), speeds: c.iter().map(|&j| self.speeds[j]).collect(), aba: pick(&self.aba), force: pick(&self.force) }
    }

    /// Cross-validated residuals (true − read force, kN): leave out each interior speed
    /// column, then each interior height row, and read the left-out points.
    pub fn cross_validate(&self) -> Vec<f64> {
        let (nd, ns) = (self.deltas.len(), self.speeds.len());
        let mut resid = vec![];
        for j in 1..ns.saturating_sub(1) {
            let t = self.without(None, Some(j));
            resid.extend((0..nd).map(|i| self.force[i][j] - t.read(self.aba[i][j], self.speeds[j]).force_kn));
        }
        for i in 1..nd.saturating_sub(1) {
            let t = self.without(Some(i), None);
            resid.extend((0..ns).map(|j| self.force[i][j] - t.read(self.aba[i][j], self.speeds[j]).force_kn));
        }
        resid
    }
}

/// The lowest of the increasing swept `speeds` (km/h) at which `excess(v)` (a force over a
/// limit, kN, read at each swept speed and linear between them) reaches 0: `Some(v)`;
/// `Some(0)` when reached already at the lowest swept speed (no speed the sweep knows is
/// safe); `None` when not reached by the top one.
pub fn first_speed_reaching(speeds: &[f64], excess: &dyn Fn(f64) -> f64) -> Option<f64> {
    if excess(*speeds.first()?) >= 0.0 {
        return Some(0.0);
    }
    speeds.windows(2).find(|w| excess(w[1]) >= 0.0).map(|w| {
        let (a, b) = (excess(w[0]), excess(w[1]));
        w[0] + (w[1] - w[0]) * (-a / (b - a))
    })
}

/// The lowest of the increasing swept `speeds` (km/h) above `from_kmh`, a speed at which
/// `excess` has reached 0 ([`first_speed_reaching`]), where it falls back below 0 (linear
/// between the swept speeds): `None` when it stays at or above 0 to the top swept speed.
pub fn first_speed_leaving(speeds: &[f64], excess: &dyn Fn(f64) -> f64, from_kmh: f64) -> Option<f64> {
    let j = (1..speeds.len()).find(|&j| speeds[j] > from_kmh && excess(speeds[j]) < 0.0)?;
    let (a, b) = (excess(speeds[j - 1]), excess(speeds[j]));
    // The crossing up lies at or before speeds[j - 1], so a ≥ 0 > b.
    let v = if a > b { speeds[j - 1] + (speeds[j] - speeds[j - 1]) * (a / (a - b)) } else { speeds[j - 1] };
    Some(v.max(from_kmh))
}

/// Every stretch of the increasing swept `speeds` (km/h) over which `excess` (a force over a
/// limit, kN, read at each swept speed and linear between them) is at or above 0, in order:
/// each from where it reaches 0 ([`first_speed_reaching`]; 0 when it is at the lowest swept
/// speed) to where it falls back below ([`first_speed_leaving`]; the top swept speed when it
/// does not). Empty when it stays below 0.
pub fn speed_ranges_reaching(speeds: &[f64], excess: &dyn Fn(f64) -> f64) -> Vec<(f64, f64)> {
    let e: Vec<f64> = speeds.iter().map(|&v| excess(v)).collect();
    let (Some(&e0), Some(&top)) = (e.first(), speeds.last()) else { return vec![] };
    let mut out = Vec::new();
    let mut start = (e0 >= 0.0).then_some(0.0);
    for j in 1..speeds.len() {
        let (a, b, (v0, v1)) = (e[j - 1], e[j], (speeds[j - 1], speeds[j]));
        match start {
            None if b >= 0.0 => start = Some(v0 + (v1 - v0) * (-a / (b - a))),
            Some(from) if b < 0.0 => {
                let to = if a > b { v0 + (v1 - v0) * (a / (a - b)) } else { v0 };
                out.push((from, to.max(from)));
                start = None;
            }
            _ => {}
        }
    }
    out.extend(start.map(|from| (from, top)));
    out
}

/// Two ranges closer than this are one, km/h: where a side over the limit enters it (at its
/// own speed at the latest, by its status) and where the recomputed force curve does can
/// differ in the last bits.
pub const RANGE_TOUCH_KMH: f64 = 1e-6;

/// A side's ranges over the limit: `first` (the side's own first range, from where its status
/// places it), then each of `all` ([`speed_ranges_reaching`]) that ends after it, a range
/// beginning within [`RANGE_TOUCH_KMH`] of the last one's end continuing it. Empty without
/// `first`.
pub fn over_limit_ranges(first: Option<(f64, f64)>, all: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let Some(mut current) = first else { return vec![] };
    let mut out = Vec::new();
    for &r in all {
        if r.1 <= current.1 {
            continue;
        }
        if r.0 <= current.1 + RANGE_TOUCH_KMH {
            current.1 = r.1;
        } else {
            out.push(current);
            current = r;
        }
    }
    out.push(current);
    out
}

/// Which rail of the swept class's run a record's rail `k` (0 left, 1 right) is: the run's
/// own rail for the classes on both rails, else the run's left (the weld, or the convex
/// weld of a mixed pair) for the detected side and its right for the other.
pub fn run_rail(class: Class, side: DefectSide, k: usize) -> usize {
    match (class, side) {
        (Class::Convex | Class::Concave, _) | (_, DefectSide::Both | DefectSide::None) => k,
        (_, DefectSide::Left) => k,
        (_, DefectSide::Right) => 1 - k,
    }
}

/// The relations of a class sweep, built on demand from its runs.
#[derive(Clone, Debug)]
pub struct ClassRelations<'a> {
    pub def: &'a ClassSweepDefinition,
    pub runs: &'a [ClassRun],
}

impl ClassRelations<'_> {
    /// The relation of `class`'s run rail `rail` at the swept λ index `l` and rate index `r`.
    pub fn relation(&self, class: &str, l: usize, r: usize, rail: usize) -> Option<Relation> {
        let c = self.def.classes.iter().position(|x| x == class)?;
        let (nl, nd, ns) = (self.def.wavelengths_m.len(), self.def.deltas_mm.len(), self.def.speeds_kmh.len());
        let at = |i: usize, j: usize| &self.runs[((c * nl + l) * nd + i) * ns + j];
        let table = |f: &dyn Fn(&ClassRun) -> f64| (0..nd).map(|i| (0..ns).map(|j| f(at(i, j))).collect()).collect();
        Some(Relation {
            deltas: self.def.deltas_mm.clone(),
            speeds: self.def.speeds_kmh.clone(),
            aba: table(&|p| p.max_up_aba[r][rail]),
            force: table(&|p| p.max_force_kn[rail]),
        })
    }

    /// The force the relations of `class`'s run rail `rail` around λ and fs read off max upward
    /// ABA `aba` (m/s²) at speed v, at the calibration's load, kN: their blend; None where no
    /// swept relation is around.
    pub fn force_kn(&self, class: &str, rail: usize, wavelength_m: f64, rate_hz: f64, aba: f64, speed_kmh: f64) -> Option<f64> {
        let used = self.around(class, rail, wavelength_m, rate_hz);
        (!used.is_empty()).then(|| used.iter().map(|(w, r)| w * r.read(aba, speed_kmh).force_kn).sum())
    }

    /// The up to four relations around weld length λ and rate fs, with their bilinear weights
    /// in (ln λ, ln fs) (held at the swept ends).
    pub fn around(&self, class: &str, rail: usize, wavelength_m: f64, rate_hz: f64) -> Vec<(f64, Relation)> {
        let ln_l: Vec<f64> = self.def.wavelengths_m.iter().map(|l| l.ln()).collect();
        // Rates as increasing ln fs, with the index back into the definition.
        let mut rates: Vec<(f64, usize)> = self.def.rates_hz().iter().enumerate().map(|(i, f)| (f.ln(), i)).collect();
        rates.sort_by(|a, b| a.0.total_cmp(&b.0));
        let ln_r: Vec<f64> = rates.iter().map(|r| r.0).collect();
        let (l0, l1, u) = bracket(&ln_l, wavelength_m.ln());
        let (r0, r1, w) = bracket(&ln_r, rate_hz.ln());
        let mut out = vec![];
        for (l, wl) in [(l0, 1.0 - u), (l1, u)] {
            for (r, wr) in [(r0, 1.0 - w), (r1, w)] {
                if wl * wr > 0.0 {
                    if let Some(rel) = self.relation(class, l, rates[r].1, rail) {
                        out.push((wl * wr, rel));
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lowest_force_is_the_least_over_every_height_whose_aba_it_is() {
        // The ABA rises then falls with δ (a dip's saturates): 175 m/s² is both 0.175 and
        // 0.25 mm, whose forces are 137.5 and 175 kN.
        let r = Relation { deltas: vec![0.1, 0.2, 0.3], speeds: vec![300.0], aba: vec![vec![100.0], vec![200.0], vec![150.0]], force: vec![vec![100.0], vec![150.0], vec![200.0]] };
        assert!((r.lowest_force(175.0, 300.0) - 137.5).abs() < 1e-9);
        assert!((r.read(175.0, 300.0).force_kn - 175.0).abs() < 1e-9, "read takes the taller");
        // Outside the swept ABA, the reading's.
        for aba in [50.0, 400.0] {
            assert_eq!(r.lowest_force(aba, 300.0), r.read(aba, 300.0).force_kn);
        }
    }

    #[test]
    fn sampled_peak_of_a_slow_tone_is_its_amplitude_and_factor_one_is_the_max() {
        let fs = 51_200.0;
        let x: Vec<f64> = (0..4096).map(|i| (std::f64::consts::TAU * 200.0 * i as f64 / fs).sin()).collect();
        assert!((sampled_peak(&x, 1) - 1.0).abs() < 1e-3);
        // 200 Hz at 2048 Hz: the filter passes it, sampling misses the crest by under half
        // a period (cos(π·200/2048) ≥ 0.95).
        let p = sampled_peak(&x, 25);
        assert!(p > 0.95 && p <= 1.0 + 1e-3, "{p}");
    }

    #[test]
    fn a_relation_reads_its_own_nodes_and_is_conservative_where_not_monotone() {
        let rel = Relation {
            deltas: vec![0.1, 0.2, 0.3],
            speeds: vec![100.0, 200.0],
            aba: vec![vec![10.0, 20.0], vec![20.0, 40.0], vec![30.0, 60.0]],
            force: vec![vec![100.0, 110.0], vec![120.0, 140.0], vec![140.0, 170.0]],
        };
        let r = rel.read(20.0, 100.0);
        assert!((r.delta_mm - 0.2).abs() < 1e-12 && (r.force_kn - 120.0).abs() < 1e-12);
        let r = rel.read(30.0, 150.0);
        assert!((r.delta_mm - 0.2).abs() < 1e-12 && (r.force_kn - 130.0).abs() < 1e-12, "{r:?}");
        assert!(rel.read(5.0, 100.0).below && rel.read(80.0, 200.0).above);
        // The lowest speed at which the force at height δ plus a margin reaches a limit.
        let speed_reaching = |d: f64, limit: f64, margin: &dyn Fn(f64) -> f64| first_speed_reaching(&rel.speeds, &|v| rel.force_at(d, v) + margin(v) - limit);
        assert_eq!(speed_reaching(0.3, 155.0, &|_| 0.0), Some(150.0));
        // A margin read at each swept speed (10 kN at 100 km/h, none at 200): 125 km/h, not
        // the 116.7 a margin of 10 kN at every speed gives.
        assert_eq!(speed_reaching(0.3, 155.0, &|v| if v < 150.0 { 10.0 } else { 0.0 }), Some(125.0));
        assert!((speed_reaching(0.3, 155.0, &|_| 10.0).unwrap() - 350.0 / 3.0).abs() < 1e-9);
        assert_eq!(speed_reaching(0.3, 130.0, &|_| 0.0), Some(0.0));
        assert!((rel.delta_for_force(130.0, 100.0) - 0.25).abs() < 1e-12);
        assert_eq!(speed_reaching(0.1, 500.0, &|_| 0.0), None);
    }

    #[test]
    fn a_force_over_the_limit_between_two_speeds_is_left_where_it_falls_back() {
        // Over 0 from 150 km/h (half way from −10 at 100 to +10 at 200) to 250 (half way back
        // from +10 at 200 to −10 at 300): a dip's force, rising then falling with speed.
        let speeds = [100.0, 200.0, 300.0, 400.0];
        let excess = |v: f64| 10.0 - (v - 200.0).abs() / 5.0;
        let from = first_speed_reaching(&speeds, &excess).unwrap();
        assert!((from - 150.0).abs() < 1e-9, "{from}");
        assert!((first_speed_leaving(&speeds, &excess, from).unwrap() - 250.0).abs() < 1e-9);
        // Over from the lowest speed on and never back: reached at 0, not left.
        assert_eq!(first_speed_reaching(&speeds, &|_| 1.0), Some(0.0));
        assert_eq!(first_speed_leaving(&speeds, &|_| 1.0, 0.0), None);
        // Every range: the first is the one the two functions give.
        let ranges = speed_ranges_reaching(&speeds, &excess);
        assert_eq!(ranges[0], (from, first_speed_leaving(&speeds, &excess, from).unwrap()));
        assert_eq!(speed_ranges_reaching(&speeds, &|_| 1.0), [(0.0, *speeds.last().unwrap())]);
        assert!(speed_ranges_reaching(&speeds, &|_| -1.0).is_empty());
        // Over, under and over again (+5, −5, +5, +5 kN at the swept speeds): two ranges.
        let twice = |v: f64| if v < 250.0 { 5.0 - (v - 100.0) / 10.0 } else { 5.0 };
        assert_eq!(speed_ranges_reaching(&speeds, &twice), [(0.0, 150.0), (250.0, 400.0)]);
    }

    #[test]
    fn a_sides_ranges_start_with_its_own_and_join_where_they_touch() {
        let all = [(0.0, 150.0), (250.0, 400.0)];
        assert!(over_limit_ranges(None, &all).is_empty());
        // Its own first range, then the later one.
        assert_eq!(over_limit_ranges(Some((0.0, 150.0)), &all), all);
        // A side over the limit at 120 km/h entered at its own speed: the curve's first range,
        // ending where its own does, is not repeated.
        assert_eq!(over_limit_ranges(Some((120.0, 150.0)), &all), [(120.0, 150.0), (250.0, 400.0)]);
        // Entered at its speed (300) by its status, where the curve, differing in the last bits,
        // enters just above: one range, not a zero-width one and then the curve's.
        let curve = [(300.0 + 1e-9, 400.0)];
        assert_eq!(over_limit_ranges(Some((300.0, 300.0)), &curve), [(300.0, 400.0)]);
    }

    #[test]
    fn above_the_largest_weld_the_force_follows_the_master_line_not_a_saturated_segment() {
        // The ABA saturates over the last two heights (a short sunk weld flown over).
        let rel = Relation {
            deltas: vec![0.1, 0.2, 0.3],
            speeds: vec![300.0],
            aba: vec![vec![100.0], vec![190.0], vec![200.0]],
            force: vec![vec![70.0], vec![80.0], vec![85.0]],
        };
        let r = rel.read(240.0, 300.0);
        assert!(r.above);
        // The slope of the nodes' least-squares line of force on ABA, kN/(m/s²).
        let k = (((100.0 - 163.333f64) * (70.0 - 78.333)) + ((190.0 - 163.333) * (80.0 - 78.333)) + ((200.0 - 163.333) * (85.0 - 78.333)))
            / ((100.0 - 163.333f64).powi(2) + (190.0 - 163.333f64).powi(2) + (200.0 - 163.333f64).powi(2));
        assert!((r.force_kn - (85.0 + k * 40.0)).abs() < 1e-2, "{r:?}");
        // Along the last segment it would have been 85 + 40·(5/10) = 105 kN.
        assert!(r.force_kn < 95.0);
        // The height whose force, continued along the last segment (50 kN/mm), is that force.
        assert!((r.delta_mm - (0.3 + (r.force_kn - 85.0) / 50.0)).abs() < 1e-9, "{r:?}");
        // The force at that height is the force read (the allowable speed's curve passes
        // through it), and below the smallest height the first segment is continued too.
        assert!((rel.force_at(r.delta_mm, 300.0) - r.force_kn).abs() < 1e-9);
        assert!((rel.force_at(0.05, 300.0) - 65.0).abs() < 1e-9);
        // Where the last segment's force falls with δ it is held above the largest height.
        let falling = Relation { force: vec![vec![70.0], vec![90.0], vec![85.0]], ..rel.clone() };
        assert_eq!(falling.force_at(0.5, 300.0), 85.0);
    }

    #[test]
    fn the_run_rail_follows_the_detected_side() {
        assert_eq!((run_rail(Class::OneSidedConvex, DefectSide::Left, 0), run_rail(Class::OneSidedConvex, DefectSide::Left, 1)), (0, 1));
        assert_eq!((run_rail(Class::OneSidedConvex, DefectSide::Right, 0), run_rail(Class::OneSidedConvex, DefectSide::Right, 1)), (1, 0));
        assert_eq!(run_rail(Class::Mixed, DefectSide::Right, 1), 0);
        assert_eq!(run_rail(Class::Convex, DefectSide::Both, 1), 1);
    }
}
