//! What a run will cost, worked out before it starts, and the limits past which it is refused:
//! a run inside every parameter's range can still ask for hours or gigabytes (a slow train at
//! a tiny step, a long fine mesh), and generate and calibrate make thousands of runs.

use crate::error::{ParamError, SolverError};
use crate::params::ValidParams;
use crate::system::System;

/// Integration limit, dof-steps (degrees of freedom × time steps). Zhai's explicit step costs a
/// few tens of floating-point operations per dof (the rail kernel, the links, the update), so
/// at about a billion operations a second on one core this is of the order of a minute.
pub const MAX_DOF_STEPS: f64 = 5e9;

/// Static-solve limit, multiply-adds: the banded Cholesky factorisation of the track's stiffness
/// costs about n·b² for n track dofs and bandwidth b; this is a few seconds on one core, so the
/// start never costs more than a fraction of the integration the limit above allows.
pub const MAX_STATIC_MULTIPLY_ADDS: f64 = 2e9;

/// Memory limit of one run, bytes (1 GiB): generate and calibrate run one pass per core, and
/// 1 GiB per core is what a common machine (16 GB, 8 cores) leaves beside its other programs.
pub const MAX_MEMORY_BYTES: f64 = 1024.0 * 1024.0 * 1024.0;

/// Bytes kept per integration step: ABA and contact force of both wheels (4 × f64), filtered
/// down to the output rate at the end.
const BYTES_PER_STEP: f64 = 32.0;
/// Bytes per output sample: time and four channels (5 × f64) in the run, again in its record,
/// and the record's CSV text (about 60 bytes a row) with the copy read back to check it.
const BYTES_PER_OUTPUT: f64 = 2.0 * 40.0 + 2.0 * 60.0 + 40.0;
/// Bytes per dof of the integration: mass, inverse mass, load, displacement, velocity, last
/// acceleration, force (7 × f64), with the static displacement.
const BYTES_PER_DOF: f64 = 64.0;

/// The integration step plan and the size of the run.
#[derive(Clone, Debug, PartialEq)]
pub struct Work {
    /// Degrees of freedom of the whole system, and of the track alone.
    pub dofs: usize,
    pub track_dofs: usize,
    /// Bandwidth of the track's stiffness in track order (the static solve).
    pub bandwidth: usize,
    /// Stability limit of the explicit method for this system, s.
    pub stable_step_s: f64,
    /// Integration step, s: the largest that is at most `numerics.dt_s` (or the stable step)
    /// and divides the output period.
    pub step_s: f64,
    /// Integration steps per output sample.
    pub factor: f64,
    /// Output samples, and integration steps (`outputs × factor`); floats, so an absurd count is
    /// held, not wrapped.
    pub outputs: f64,
    pub steps: f64,
    /// Duration of the pass, s.
    pub pass_s: f64,
    /// The step is bounded by the user's `numerics.dt_s` (not by the stable step).
    pub step_from_dt: bool,
}

impl Work {
    /// The plan of a run on `sys` (built from `p`): the stable step from the system's highest
    /// frequency (contacts at the static wheel loads), the step, and the sizes. Refuses a
    /// `numerics.dt_s` above the stable step.
    pub fn of(sys: &System, p: &ValidParams) -> Result<Work, SolverError> {
        let stable = sys.stable_step(sys.wheel_loads()?);
        let (cap, step_from_dt) = match p.numerics.dt_s {
            Some(dt) if dt > stable => {
                return Err(ParamError::OutOfRange {
                    name: "numerics.dt_s".into(),
                    unit: "s".into(),
                    value: dt,
                    lo: 1e-8,
                    hi: stable,
                }
                .into());
            }
            Some(dt) => (dt, true),
            None => (stable, false),
        };
        // The step divides the output period, so decimation is by a whole factor.
        let period = 1.0 / p.numerics.sample_rate_hz;
        let factor = (period / cap - 1e-9).ceil().max(1.0);
        let pass_s = (p.start_before_weld_m + p.end_after_weld_m) / p.speed_ms();
        let outputs = (pass_s / period).ceil();
        Ok(Work {
            dofs: sys.len(),
            track_dofs: sys.track.n_dofs,
            bandwidth: sys.static_bandwidth(),
            stable_step_s: stable,
            step_s: period / factor,
            factor,
            outputs,
            steps: outputs * factor,
            pass_s,
            step_from_dt,
        })
    }

    /// Integration work, dof-steps.
    pub fn dof_steps(&self) -> f64 {
        self.steps * self.dofs as f64
    }

    /// Work of the static solve, multiply-adds.
    pub fn static_multiply_adds(&self) -> f64 {
        self.track_dofs as f64 * (self.bandwidth as f64).powi(2)
    }

    /// Memory of the kept histories, bytes.
    fn history_bytes(&self) -> f64 {
        (self.steps + 1.0) * BYTES_PER_STEP + self.outputs * BYTES_PER_OUTPUT
    }

    /// Memory of the model and its static solve, bytes (the track's band, n·(b + 1) values).
    fn model_bytes(&self) -> f64 {
        self.dofs as f64 * BYTES_PER_DOF + self.track_dofs as f64 * (self.bandwidth as f64 + 1.0) * 8.0
    }

    /// Peak memory of the run, bytes (estimated from its largest arrays).
    pub fn memory_bytes(&self) -> f64 {
        self.history_bytes() + self.model_bytes()
    }

    /// Refuses a run past [`MAX_DOF_STEPS`], [`MAX_STATIC_MULTIPLY_ADDS`] or
    /// [`MAX_MEMORY_BYTES`], naming the parameters that drive it.
    pub fn check(&self) -> Result<(), ParamError> {
        let ratio = self.dof_steps() / MAX_DOF_STEPS;
        if ratio > 1.0 {
            return Err(self.refusal(format!(
                "{:.3e} time steps of {:.3e} s × {} dofs = {:.2e} dof-steps, {ratio:.3} times the limit of {MAX_DOF_STEPS:.0e} (about a minute on one core); the steps are the pass, {:.4} s = (start_before_weld_m + end_after_weld_m) / speed_kmh, over {}; the dofs grow with numerics.track_margin_m over numerics.element_length_m",
                self.steps,
                self.step_s,
                self.dofs,
                self.dof_steps(),
                self.pass_s,
                self.step_cause(ratio)
            )));
        }
        let ratio = self.static_multiply_adds() / MAX_STATIC_MULTIPLY_ADDS;
        if ratio > 1.0 {
            return Err(self.refusal(format!(
                "the static solve of {} track dofs with bandwidth {} needs {:.2e} multiply-adds, {ratio:.3} times the limit of {MAX_STATIC_MULTIPLY_ADDS:.0e}; the track dofs grow with numerics.track_margin_m and the bandwidth with track.seat_width_m, both over numerics.element_length_m",
                self.track_dofs,
                self.bandwidth,
                self.static_multiply_adds()
            )));
        }
        let ratio = self.memory_bytes() / MAX_MEMORY_BYTES;
        if ratio > 1.0 {
            let cause = if self.history_bytes() >= self.model_bytes() {
                format!(
                    "mostly the {:.3e} time steps of {:.3e} s kept for filtering to numerics.sample_rate_hz: the pass, {:.4} s = (start_before_weld_m + end_after_weld_m) / speed_kmh, over {}",
                    self.steps,
                    self.step_s,
                    self.pass_s,
                    self.step_cause(ratio)
                )
            } else {
                "mostly the track model: numerics.track_margin_m over numerics.element_length_m".to_string()
            };
            return Err(self.refusal(format!(
                "it needs about {:.2} GiB of memory, {ratio:.3} times the limit of 1 GiB, {cause}",
                self.memory_bytes() / MAX_MEMORY_BYTES
            )));
        }
        Ok(())
    }

    /// What sets the step, and what step would bring `ratio` (work / limit, from the step count)
    /// down to 1.
    fn step_cause(&self, ratio: f64) -> String {
        if self.step_from_dt {
            let needed = self.step_s * ratio;
            if needed <= self.stable_step_s {
                format!("numerics.dt_s (a step of at least {needed:.2e} s would be accepted, at most the stable {:.2e} s)", self.stable_step_s)
            } else {
                format!("numerics.dt_s (even the stable step {:.2e} s is too small: shorten the pass or raise speed_kmh)", self.stable_step_s)
            }
        } else {
            format!(
                "the stable step {:.2e} s (numerics.dt_s unset), set by the model's stiffest, lightest part: short rail elements (numerics.element_length_m), the wheel webs and axle elements, or a sprung mass near 0 kg",
                self.stable_step_s
            )
        }
    }

    fn refusal(&self, why: String) -> ParamError {
        ParamError::TooMuchWork { why }
    }
}

/// The plan of a run with parameters `p`: the system is built (cheap) but nothing is solved;
/// [`Work::check`] says whether [`crate::simulate`] would take it.
pub fn estimate(p: &ValidParams) -> Result<Work, SolverError> {
    Work::of(&System::new(p)?, p)
}
