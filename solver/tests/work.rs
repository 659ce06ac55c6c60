//! The work estimate and its limits: runs inside every range that would take minutes or
//! gigabytes are refused before anything is solved, in well under 2 s.

use std::time::Instant;

use weldcheck_solver::params::Profile;
use weldcheck_solver::work::{MAX_DOF_STEPS, MAX_MEMORY_BYTES, Work};
use weldcheck_solver::{RunParams, SolverError, estimate, simulate};

/// The refusal of `simulate`, and how long it took, s.
fn refusal(p: RunParams) -> (String, f64) {
    let started = Instant::now();
    let err = simulate(&p.validate().expect("inside every range")).expect_err("refused");
    let took = started.elapsed().as_secs_f64();
    assert!(matches!(err, SolverError::Param(_)), "{err}");
    (err.to_string(), took)
}

#[test]
fn the_estimate_is_the_plan_the_run_follows() {
    let p = RunParams::default().validate().unwrap();
    let w = estimate(&p).unwrap();
    w.check().unwrap();
    let sim = simulate(&p).unwrap();
    assert_eq!(w.step_s, sim.summary.dt_s);
    assert_eq!(w.outputs as usize, sim.time_s.len() - 1);
    assert_eq!(w.steps, w.outputs * w.factor);
    assert_eq!(w.dof_steps(), w.steps * w.dofs as f64);
    assert!(w.step_s <= w.stable_step_s && !w.step_from_dt);
    // The reference pass is far inside the limits.
    assert!(w.dof_steps() < 1e-2 * MAX_DOF_STEPS && w.memory_bytes() < 1e-2 * MAX_MEMORY_BYTES);
}

#[test]
fn work_scales_with_the_pass_and_the_step() {
    let base = estimate(&RunParams::default().validate().unwrap()).unwrap();
    let mut p = RunParams::default();
    p.speed_kmh = 150.0;
    let slow = estimate(&p.validate().unwrap()).unwrap();
    // Twice the pass time, within the rounding of each pass up to a whole output sample.
    assert!((slow.steps / base.steps - 2.0).abs() <= 2.0 / base.outputs, "{} vs {}", slow.steps, base.steps);
    let mut p = RunParams::default();
    p.numerics.dt_s = Some(base.step_s / 4.0);
    let fine = estimate(&p.validate().unwrap()).unwrap();
    assert!(fine.step_from_dt && (fine.steps / base.steps - 4.0).abs() < 1e-3, "{} vs {}", fine.steps, base.steps);
    assert!(fine.memory_bytes() > base.memory_bytes());
}

#[test]
fn a_slow_pass_at_a_tiny_step_is_refused_naming_the_step() {
    let mut p = RunParams::default();
    p.speed_kmh = 10.0;
    p.numerics.dt_s = Some(1e-8);
    let (msg, took) = refusal(p);
    assert!(took < 2.0, "{took} s");
    assert!(msg.contains("run refused") && msg.contains("dof-steps"), "{msg}");
    assert!(msg.contains("numerics.dt_s") && msg.contains("speed_kmh"), "{msg}");
    assert!(!msg.contains('\n'));
}

#[test]
fn a_long_fine_track_is_refused_before_its_static_solve() {
    let mut p = RunParams::default();
    p.numerics.track_margin_m = 100.0;
    p.numerics.element_length_m = 0.002;
    let (msg, took) = refusal(p);
    assert!(took < 2.0, "{took} s");
    assert!(msg.contains("numerics.track_margin_m") && msg.contains("numerics.element_length_m"), "{msg}");
}

#[test]
fn a_near_zero_sprung_mass_is_refused_by_its_stable_step_not_run_unstable() {
    let mut p = RunParams::default();
    p.vehicle.sprung_mass_kg = 1e-9;
    let (msg, took) = refusal(p);
    assert!(took < 2.0, "{took} s");
    assert!(msg.contains("stable step") && msg.contains("sprung mass"), "{msg}");
}

#[test]
fn a_profile_reaching_far_off_the_rail_is_refused_at_validation() {
    let mut p = RunParams::default();
    let prof = Profile { position_m: vec![-1e6, 0.0, 1e6], height_mm: vec![0.0, 0.3, 0.0] };
    p.left.measured = Some(prof.clone());
    p.right.measured = Some(prof);
    let msg = p.validate().unwrap_err().to_string();
    assert!(msg.contains("left.measured") && msg.contains("off the rail"), "{msg}");
}

#[test]
fn memory_refusal_names_the_kept_steps() {
    // Few dofs and many steps: memory binds before the work does.
    let w = Work {
        dofs: 10,
        track_dofs: 8,
        bandwidth: 4,
        stable_step_s: 1e-6,
        step_s: 1e-8,
        factor: 100.0,
        outputs: 4e5,
        steps: 4e7,
        pass_s: 0.4,
        step_from_dt: true,
    };
    assert!(w.dof_steps() < MAX_DOF_STEPS);
    let msg = w.check().unwrap_err().to_string();
    assert!(msg.contains("GiB") && msg.contains("numerics.dt_s") && msg.contains("time steps"), "{msg}");
}
