//! A whole run: the wheelset rolling over many welds along a long track, on a track window
//! that moves with it, so a run costs in proportion to its length with memory that does not
//! grow with it.
//!
//! The window is `behind + 1 + ahead` seat bays of rail, every bay meshed alike at the fine
//! element length ([`track::bay_nodes`]), the wheel always in bay `behind`. When the wheel
//! crosses into the next bay the window moves one bay on: the state of every track dof moves
//! back by one bay (the model, the same for every bay, stays as it is), the rearmost bay is
//! dropped and a fresh bay at rest enters at the front. Both window ends are clamped, as the
//! single pass's rail ends are, and the window reaches at least `numerics.track_margin_m`
//! beyond the wheel on each side: as much rail as the single pass keeps beyond the ends of
//! its path, whose margin the convergence tests show long enough for the ends not to change
//! the peaks (`solver/tests/physics.rs`, a longer track changes nothing).
//!
//! The window's track carries no self-weight: the rail and slab weights sag every bay the
//! same, which moves rail and wheel together and changes no force or acceleration (the track
//! is linear); a fresh bay at rest is then exactly the undisturbed far track. What is left out
//! is the sag's ripple between seats, 5·q·L⁴/(384·EI) ≈ 0.2 µm for the reference rail, far
//! below the ISO 3095 roughness a run carries.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::{ParamError, SolverError};
use crate::integrate::Stepper;
use crate::irregularity::{Irregularity, RunWeld, UniformProfile};
use crate::output::{Peaks, SideSummary, StreamDecimator, Summary};
use crate::params::ValidParams;
use crate::system::System;
use crate::track::{self, IMPACT_ZONE_M, Path};
use crate::work::Work;

/// The rail a weld of a run lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WeldRail {
    Left,
    Right,
    Both,
}

impl WeldRail {
    pub fn as_str(self) -> &'static str {
        match self {
            WeldRail::Left => "left",
            WeldRail::Right => "right",
            WeldRail::Both => "both",
        }
    }

    /// Whether the weld is on rail `side` (0 left, 1 right).
    pub fn on(self, side: usize) -> bool {
        matches!((self, side), (WeldRail::Both, _) | (WeldRail::Left, 0) | (WeldRail::Right, 1))
    }
}

/// One cosine weld of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weld {
    /// Weld centre, m from the start of the run (where the record's first sample is taken).
    pub position_m: f64,
    pub rail: WeldRail,
    /// Height δ, mm: + convex (proud), − concave (sunk).
    pub height_mm: f64,
    /// Length λ, m.
    pub wavelength_m: f64,
}

/// A run: its length, its welds (in any order) and each rail's background roughness, on the
/// track's own positions (m from the start of the run; shared, not copied, by the run's
/// system: the table is the only part of a run that grows with its length, 8 bytes a sample).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunSpec {
    pub length_m: f64,
    pub welds: Vec<Weld>,
    pub roughness: [Option<Arc<UniformProfile>>; 2],
}

/// Shortest run, m: a weld lies at least [`MIN_WELD_START_M`] in and a record needs at least
/// 64 samples.
pub const MIN_RUN_LENGTH_M: f64 = 1.0;
/// Longest run, m. A run costs one window's dofs per step whatever its length; this bound is
/// the time: at the rate [`crate::work::MAX_DOF_STEPS`] is argued from (a few times 10⁹
/// dof-steps a minute on one core), 100 km at 300 km/h is some hours, past what one command
/// should be asked to do (split a longer stretch into runs).
pub const MAX_RUN_LENGTH_M: f64 = 100_000.0;
/// A weld starts at least this far into the run, m: the lower bound of a single pass's
/// `start_before_weld_m`, so that a run without a run-up (`numerics.run_up_s = 0`, the record
/// starting at the static start on flat rail) still has that much rail before its first weld.
pub const MIN_WELD_START_M: f64 = 0.3;

impl RunSpec {
    /// Checks the run against the parameters of its pass: length, every weld's range, welds on
    /// one rail not overlapping. Errors name `run_length_m` or `welds[i].field` (i from 0, in
    /// the order given).
    pub fn validate(&self) -> Result<(), ParamError> {
        let range = |name: &str, unit: &str, value: f64, lo: f64, hi: f64| {
            if value.is_finite() && value >= lo && value <= hi {
                Ok(())
            } else {
                Err(ParamError::OutOfRange { name: name.into(), unit: unit.into(), value, lo, hi })
            }
        };
        range("run_length_m", "m", self.length_m, MIN_RUN_LENGTH_M, MAX_RUN_LENGTH_M)?;
        for (i, w) in self.welds.iter().enumerate() {
            range(&format!("welds[{i}].height_mm"), "mm", w.height_mm, -2.0, 2.0)?;
            range(&format!("welds[{i}].wavelength_m"), "m", w.wavelength_m, 0.02, 2.0)?;
            let half = 0.5 * w.wavelength_m;
            range(&format!("welds[{i}].position_m"), "m", w.position_m, MIN_WELD_START_M + half, self.length_m - half)?;
        }
        for side in 0..2 {
            let mut on: Vec<(usize, &Weld)> = self.welds.iter().enumerate().filter(|(_, w)| w.rail.on(side)).collect();
            on.sort_by(|a, b| a.1.position_m.total_cmp(&b.1.position_m));
            for pair in on.windows(2) {
                let ((i, a), (j, b)) = (pair[0], pair[1]);
                if b.position_m - a.position_m < 0.5 * (a.wavelength_m + b.wavelength_m) {
                    return Err(ParamError::Profile {
                        name: format!("welds[{j}].position_m"),
                        why: format!(
                            "weld at {} m overlaps weld {i} at {} m on the {} rail (centres must be at least half the sum of their lengths apart)",
                            b.position_m,
                            a.position_m,
                            ["left", "right"][side]
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// The cosine welds of rail `side`, in order along the track.
    fn rail_welds(&self, side: usize) -> Vec<RunWeld> {
        let mut w: Vec<RunWeld> = self
            .welds
            .iter()
            .filter(|w| w.rail.on(side))
            .map(|w| RunWeld { centre_m: w.position_m, delta_m: w.height_mm * 1e-3, wavelength_m: w.wavelength_m })
            .collect();
        w.sort_by(|a, b| a.centre_m.total_cmp(&b.centre_m));
        w
    }
}

/// The size of a run's window and its step plan, worked out before anything is solved.
#[derive(Clone, Debug, PartialEq)]
pub struct RunPlan {
    /// Bays behind and ahead of the wheel's bay.
    pub bays_behind: usize,
    pub bays_ahead: usize,
    /// Degrees of freedom of the whole system (window and wheelset), fixed for the run.
    pub dofs: usize,
    /// Integration step, s, and steps per output sample.
    pub step_s: f64,
    pub factor: usize,
    /// Output samples of the record, and integration steps of the whole run (the run-up's
    /// included).
    pub outputs: u64,
    pub steps: u64,
    /// Duration of the record, s.
    pub duration_s: f64,
    /// Output periods rolled before the record's first sample (`numerics.run_up_s`, rounded up
    /// to whole periods; the rail they cover is [`run_up_m`]).
    pub run_up_samples: u64,
    /// Rail element length, m (the whole window).
    pub element_length_m: f64,
}

/// Bays of rail the window keeps on one side of the wheel's bay: at least
/// `numerics.track_margin_m` of rail, as the single pass keeps beyond its path.
fn window_bays(p: &ValidParams) -> usize {
    (p.numerics.track_margin_m / p.track.seat_spacing_m - 1e-9).ceil() as usize
}

/// Where a run's wheel starts, m (≤ 0): `numerics.run_up_s` rounded up to whole output
/// periods, at the run's speed. A run's roughness should reach back to here.
pub fn run_up_m(p: &ValidParams) -> f64 {
    run_up_samples(p) as f64 / p.numerics.sample_rate_hz * p.speed_ms()
}

fn run_up_samples(p: &ValidParams) -> u64 {
    (p.numerics.run_up_s * p.numerics.sample_rate_hz - 1e-9).ceil().max(0.0) as u64
}

/// The bay holding track position `x_m`.
fn bay_of(p: &ValidParams, x_m: f64) -> i64 {
    (x_m / p.track.seat_spacing_m).floor() as i64
}

/// Builds the window's system for the wheel at its start (`-run_up_m`), the track at rest
/// without self-weight. Returns the system, the bays either side of the wheel's and the
/// window's first bay.
fn window_system(p: &ValidParams, run: &RunSpec) -> Result<(System, usize, i64), SolverError> {
    let bays = window_bays(p);
    let le = p.numerics.element_length_m;
    let start_m = -run_up_m(p);
    let first_bay = bay_of(p, start_m) - bays as i64;
    let node_x = track::window_mesh(&p.track, le, first_bay, 2 * bays + 1);
    let path = Path { start_m, end_m: run.length_m, weld_m: 0.0, weld_reach_m: 0.0 };
    let irregularity = [0, 1].map(|side| Irregularity::run(&run.rail_welds(side), run.roughness[side].clone()));
    let mut sys = System::on(p, node_x, path, irregularity)?;
    let nt = sys.track.n_dofs;
    sys.model.load[..nt].fill(0.0);
    Ok((sys, bays, first_bay))
}

impl RunPlan {
    fn of(sys: &System, p: &ValidParams, run: &RunSpec, bays: usize) -> Result<RunPlan, SolverError> {
        let work = Work::of(sys, p)?;
        let duration_s = run.length_m / p.speed_ms();
        let period = 1.0 / p.numerics.sample_rate_hz;
        let outputs = (duration_s / period).ceil() as u64;
        let factor = work.factor as usize;
        let run_up_samples = run_up_samples(p);
        Ok(RunPlan {
            bays_behind: bays,
            bays_ahead: bays,
            dofs: sys.len(),
            step_s: work.step_s,
            factor,
            outputs,
            steps: (run_up_samples + outputs) * factor as u64,
            duration_s,
            run_up_samples,
            element_length_m: sys.track.fine_element_m,
        })
    }
}

/// The plan of a run: its window and steps (the system is built, nothing is solved).
pub fn plan(p: &ValidParams, run: &RunSpec) -> Result<RunPlan, SolverError> {
    run.validate()?;
    let (sys, bays, _) = window_system(p, run)?;
    RunPlan::of(&sys, p, run, bays)
}

/// One output sample of a run, at the record's rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time from the start of the run, s.
    pub time_s: f64,
    /// Axle-box acceleration, m/s², upward positive, [left, right].
    pub aba: [f64; 2],
    /// Contact force, N, [left, right].
    pub force_n: [f64; 2],
}

/// The peaks of a run around one of its welds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeldPeaks {
    pub weld: Weld,
    /// Peaks of each side while the wheel is within [`weld_stretch`] of the weld.
    pub left: SideSummary,
    pub right: SideSummary,
}

/// What a run reports: its peaks over the whole run and around each weld, and its window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    #[serde(flatten)]
    pub whole: Summary,
    /// Run length, m, and output samples written.
    pub length_m: f64,
    pub samples: u64,
    /// Dofs of the moving window with the wheelset (the same for any run length).
    pub window_dofs: usize,
    /// Rail kept behind and ahead of the wheel, m (at least).
    pub window_margin_m: f64,
    /// Per weld, in the order their stretches start along the track.
    pub welds: Vec<WeldPeaks>,
}

/// The stretch of wheel positions (m along the track) whose peaks are a weld's: from
/// [`IMPACT_ZONE_M`] before the weld (the single pass's fine zone, where nothing of the weld is
/// felt yet) to `end_after_weld_m` past its centre, where the single pass ends (1.0 m by
/// default: the impact, and the landing of a wheel that flew over the weld, are within it).
pub fn weld_stretch(w: &Weld, end_after_weld_m: f64) -> (f64, f64) {
    (w.position_m - 0.5 * w.wavelength_m - IMPACT_ZONE_M, w.position_m + end_after_weld_m)
}

/// Moves the window one bay on: every track dof's state one bay back, the rearmost bay
/// dropped, a fresh bay at rest at the front; the new rear end clamped where it is.
fn shift_window(sys: &mut System, st: &mut Stepper, bay_nodes: usize, first_bay: i64, p: &ValidParams) {
    let rails = &sys.track.rails;
    let n = rails.nodes;
    let nb = bay_nodes;
    let seats = sys.track.seat_x.len();
    let slab0 = 4 * n;
    for arr in [&mut st.x, &mut st.v, &mut st.a_prev] {
        for base in rails.base {
            for block in [base, base + n] {
                arr.copy_within(block + nb..block + n, block);
                arr[block + n - nb..block + n].fill(0.0);
            }
        }
        arr.copy_within(slab0 + 2..slab0 + 2 * seats, slab0);
        arr[slab0 + 2 * seats - 2..slab0 + 2 * seats].fill(0.0);
    }
    for base in rails.base {
        for d in [base, base + n] {
            st.v[d] = 0.0;
            st.a_prev[d] = 0.0;
        }
    }
    let bays = (n - 1) / nb;
    sys.track.node_x = track::window_mesh(&p.track, p.numerics.element_length_m, first_bay, bays);
    let s = p.track.seat_spacing_m;
    for (k, x) in sys.track.seat_x.iter_mut().enumerate() {
        *x = (first_bay + k as i64) as f64 * s;
    }
    for h in st.ws.hints.iter_mut() {
        *h = h.saturating_sub(nb);
    }
}

/// Runs a whole run, handing each output sample to `sink` as it is made (the integration-rate
/// history is never kept); returns the peaks. The record's first sample is the wheel at 0 m,
/// after the run-up ([`run_up_m`]), whose samples are neither written nor in the peaks (they
/// do feed the decimator's filter, so the first written sample is filtered as any other).
pub fn simulate_run(
    p: &ValidParams,
    run: &RunSpec,
    sink: &mut dyn FnMut(&Sample) -> std::io::Result<()>,
) -> Result<RunSummary, SolverError> {
    let started = std::time::Instant::now();
    run.validate()?;
    let (mut sys, bays, mut first_bay) = window_system(p, run)?;
    let plan = RunPlan::of(&sys, p, run, bays)?;
    let st0 = sys.static_state()?;
    let mut st = Stepper::new(&sys, st0.x, plan.step_s);
    let s = p.track.seat_spacing_m;
    let bay_nodes = track::bay_nodes(&p.track, p.numerics.element_length_m).len();
    let recorded_from = plan.run_up_samples * plan.factor as u64;

    // In the order their stretches start, so the wheel opens them one after another.
    let mut welds: Vec<Weld> = run.welds.clone();
    let end = p.end_after_weld_m;
    welds.sort_by(|a, b| weld_stretch(a, end).0.total_cmp(&weld_stretch(b, end).0));
    let stretches: Vec<(f64, f64)> = welds.iter().map(|w| weld_stretch(w, end)).collect();
    let mut weld_peaks = vec![[Peaks::default(); 2]; welds.len()];
    let mut first_open = 0;
    let mut whole = [Peaks::default(); 2];

    let period = 1.0 / p.numerics.sample_rate_hz;
    let mut decimator = StreamDecimator::<4>::new(plan.factor);
    // Output samples the decimator has made, the run-up's first (not written).
    let mut made = 0u64;
    let mut emit = |o: [f64; 4]| -> std::io::Result<()> {
        made += 1;
        let Some(k) = (made - 1).checked_sub(plan.run_up_samples) else { return Ok(()) };
        sink(&Sample { time_s: k as f64 * period, aba: [o[0], o[1]], force_n: [o[2], o[3]] })
    };
    let output = |e: std::io::Error| SolverError::Output(e);
    loop {
        let x_wheel = sys.wheel_x(st.time_s());
        // The wheel stays in the window's bay `bays`: past its end the window moves on.
        while x_wheel >= (first_bay + bays as i64 + 1) as f64 * s {
            first_bay += 1;
            shift_window(&mut sys, &mut st, bay_nodes, first_bay, p);
        }
        let r = st.evaluate(&sys)?;
        let force = [r.contact[0].force_n, r.contact[1].force_n];
        decimator.push([r.aba[0], r.aba[1], force[0], force[1]], &mut emit).map_err(output)?;
        if (st.step as u64) < recorded_from {
            st.advance(&sys);
            continue;
        }
        for side in 0..2 {
            whole[side].add(r.aba[side], force[side]);
        }
        while first_open < stretches.len() && stretches[first_open].1 < x_wheel {
            first_open += 1;
        }
        for (k, &(a, b)) in stretches.iter().enumerate().skip(first_open) {
            if a > x_wheel {
                break;
            }
            if x_wheel <= b {
                for side in 0..2 {
                    weld_peaks[k][side].add(r.aba[side], force[side]);
                }
            }
        }
        if st.step as u64 == plan.steps {
            break;
        }
        st.advance(&sys);
    }
    decimator.finish(&mut emit).map_err(output)?;
    Ok(RunSummary {
        whole: Summary {
            left: whole[0].summary(),
            right: whole[1].summary(),
            dt_s: plan.step_s,
            element_length_m: sys.track.fine_element_m,
            wall_time_s: started.elapsed().as_secs_f64(),
        },
        length_m: run.length_m,
        samples: made - plan.run_up_samples,
        window_dofs: plan.dofs,
        window_margin_m: bays as f64 * s,
        welds: welds
            .iter()
            .zip(&weld_peaks)
            .map(|(w, pk)| WeldPeaks { weld: *w, left: pk[0].summary(), right: pk[1].summary() })
            .collect(),
    })
}

/// The header of a run's record (no samples, the four channels empty): the source, speed,
/// step and mesh, the run's length and weld count, and every parameter as `param.*`. Its rows
/// follow as [`simulate_run`] makes them.
pub fn run_header(p: &ValidParams, plan: &RunPlan, run: &RunSpec) -> weldcheck_record::Record {
    let mut r = weldcheck_record::Record::new(Vec::new());
    r.set_meta("source", "weldcheck simulate");
    r.set_meta("speed_kmh", p.speed_kmh);
    r.set_meta("units", "m/s^2");
    r.set_meta("wheel_load_kn", p.vehicle.static_wheel_load_kn());
    r.set_meta("dt_s", format!("{:e}", plan.step_s));
    r.set_meta("element_length_m", plan.element_length_m);
    r.set_meta("run.length_m", run.length_m);
    r.set_meta("run.welds", run.welds.len());
    r.set_meta("run.window_margin_m", plan.bays_behind as f64 * p.track.seat_spacing_m);
    r.set_meta("run.run_up_m", format!("{:.6}", run_up_m(p)));
    let value = serde_json::to_value(p.get()).expect("parameters serialize");
    crate::run::flatten("", &value, &mut |k, v| r.set_meta(format!("param.{k}"), v));
    r.aba_left = Some(Vec::new());
    r.aba_right = Some(Vec::new());
    r.force_left_kn = Some(Vec::new());
    r.force_right_kn = Some(Vec::new());
    r.speed_kmh = Some(p.speed_kmh);
    r
}
