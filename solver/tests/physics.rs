//! Physics checks of the solver against independent truth: analytic limits, symmetry,
//! convergence, the rigid-body force balance and the reference study.

use weldcheck_solver::beam::Section;
use weldcheck_solver::model::Model;
use weldcheck_solver::params::GRAVITY;
use weldcheck_solver::system::System;
use weldcheck_solver::track::rail_section;
use weldcheck_solver::{RunParams, Simulation, simulate};

fn run(p: RunParams) -> Simulation {
    simulate(&p.validate().expect("valid parameters")).expect("run")
}

fn welds(left: f64, right: f64, speed: f64) -> RunParams {
    let mut p = RunParams::default();
    p.left.weld_mm = left;
    p.right.weld_mm = right;
    p.speed_kmh = speed;
    p
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn static_start_each_wheel_carries_half_the_weight_with_hertz_compression() {
    let p = RunParams::default().validate().unwrap();
    let sys = System::new(&p).unwrap();
    let st = sys.static_state().unwrap();
    let half_weight = (p.vehicle.sprung_mass_kg + p.vehicle.wheelset_mass_kg) * GRAVITY / 2.0;
    for side in 0..2 {
        assert!(rel(st.force_n[side], half_weight) < 1e-9, "{} vs {half_weight}", st.force_n[side]);
        let g = sys.hertz.g;
        assert!(rel(st.compression_m[side], g * half_weight.powf(2.0 / 3.0)) < 1e-12);
    }
    // Solved, not rung out: every dof is in equilibrium at the start.
    let n = sys.len();
    let mut f = vec![0.0; n];
    let cs = sys.forces(0.0, &st.x, &vec![0.0; n], &mut Default::default(), &mut f);
    for side in 0..2 {
        assert!(rel(cs[side].force_n, half_weight) < 1e-6, "contact force at the start {}", cs[side].force_n);
    }
    let worst = (0..n).filter(|&i| sys.model.inv_mass[i] > 0.0).map(|i| f[i].abs()).fold(0.0, f64::max);
    assert!(worst < 1e-3 * half_weight, "largest residual force {worst} N");
}

#[test]
fn smooth_rail_aba_stays_within_10_g_after_one_metre() {
    let sim = run(welds(0.0, 0.0, 300.0));
    let settle_s = 1.0 / (300.0 / 3.6);
    for side in 0..2 {
        let worst = sim.time_s.iter().zip(&sim.aba[side]).filter(|(t, _)| **t > settle_s).map(|(_, a)| a.abs()).fold(0.0, f64::max);
        assert!(worst < 10.0 * GRAVITY, "side {side}: {worst} m/s²");
        assert!(worst > 0.0, "sleeper passing must show");
    }
}

#[test]
fn mirroring_the_welds_mirrors_the_outputs() {
    let a = run(welds(0.3, -0.1, 300.0));
    let mut p = welds(-0.1, 0.3, 300.0);
    p.left.wavelength_m = 0.1;
    let b = run(p);
    for (x, y) in [(&a.aba[0], &b.aba[1]), (&a.aba[1], &b.aba[0]), (&a.force_n[0], &b.force_n[1])] {
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = x.iter().zip(y.iter()).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(diff < 1e-9 * scale, "mirror mismatch {diff} of {scale}");
    }
    // And the asymmetric case is really asymmetric.
    assert!(rel(a.summary.left.max_force_kn, a.summary.right.max_force_kn) > 0.1);
}

fn peaks(s: &Simulation) -> [f64; 3] {
    [s.summary.left.max_force_kn, s.summary.left.max_up_aba, s.summary.left.max_down_aba]
}

#[test]
fn halving_the_time_step_changes_peaks_by_less_than_one_percent() {
    let base = run(welds(0.2, 0.2, 300.0));
    let mut p = welds(0.2, 0.2, 300.0);
    p.numerics.dt_s = Some(base.summary.dt_s / 2.0);
    let fine = run(p);
    assert!((fine.summary.dt_s - base.summary.dt_s / 2.0).abs() < 1e-15);
    for (a, b) in peaks(&base).into_iter().zip(peaks(&fine)) {
        assert!(rel(a, b) < 0.01, "{a} vs {b}");
    }
}

#[test]
fn halving_the_rail_element_length_changes_peaks_by_less_than_one_percent() {
    let base = run(welds(0.2, 0.2, 300.0));
    let mut p = welds(0.2, 0.2, 300.0);
    p.numerics.element_length_m /= 2.0;
    let fine = run(p);
    assert!(rel(fine.summary.element_length_m, base.summary.element_length_m / 2.0) < 1e-9);
    for (a, b) in peaks(&base).into_iter().zip(peaks(&fine)) {
        assert!(rel(a, b) < 0.01, "{a} vs {b}");
    }
}

#[test]
fn halving_the_rail_element_length_converges_for_a_deep_concave_weld_at_400_kmh() {
    // The wheel flies over a sunk weld and lands: the hardest impact to resolve in space.
    let base = run(welds(-0.5, -0.5, 400.0));
    assert_eq!(base.summary.left.min_force_kn, 0.0, "the wheel loses contact");
    let mut p = welds(-0.5, -0.5, 400.0);
    p.numerics.element_length_m /= 2.0;
    let fine = run(p);
    for (a, b) in peaks(&base).into_iter().zip(peaks(&fine)) {
        assert!(rel(a, b) < 0.01, "{a} vs {b}");
    }
}

#[test]
fn a_longer_track_changes_nothing_end_reflections_are_gone() {
    let base = run(welds(0.2, 0.2, 300.0));
    let mut p = welds(0.2, 0.2, 300.0);
    p.numerics.track_margin_m *= 2.0;
    let long = run(p);
    for (a, b) in peaks(&base).into_iter().zip(peaks(&long)) {
        assert!(rel(a, b) < 0.002, "{a} vs {b}");
    }
}

/// The pass holds the whole passage of the weld: a wheel that flies off the weld lands again
/// later at higher speed, and the landing is often the pass's largest upward ABA. Doubling the
/// distance run after the weld changes no peak, at the fastest speed users run with the
/// largest weld, and at the baseline, where a pass ending 0.5 m after the weld cuts the
/// landing off (its upward ABA falls by more than a fifth).
#[test]
fn a_longer_pass_after_the_weld_changes_no_peak() {
    for (delta, speed) in [(0.5, 450.0), (-0.5, 450.0), (0.2, 300.0)] {
        let base = run(welds(delta, delta, speed));
        let mut p = welds(delta, delta, speed);
        p.end_after_weld_m *= 2.0;
        let long = run(p);
        for (a, b) in peaks(&base).into_iter().zip(peaks(&long)) {
            assert!(rel(a, b) < 0.002, "δ {delta} at {speed}: {a} vs {b}");
        }
    }
    let base = run(welds(0.2, 0.2, 300.0));
    let mut p = welds(0.2, 0.2, 300.0);
    p.end_after_weld_m = 0.5;
    let short = run(p);
    assert!(base.summary.left.min_force_kn == 0.0, "the wheel loses contact on the baseline weld");
    assert!(short.summary.left.max_up_aba < 0.8 * base.summary.left.max_up_aba, "{} vs {}", short.summary.left.max_up_aba, base.summary.left.max_up_aba);
}

/// Welds and speeds for the checks of where the pass starts: the speeds where a
/// sleeper-passing harmonic (speed / 0.65 m, times 6, 5 and 4) meets the elastic axle's bending
/// mode near 644 Hz, and the fastest speed users run with the largest weld.
const START_CASES: [(f64, f64); 5] = [(0.2, 250.0), (0.2, 300.0), (0.2, 375.0), (-0.3, 300.0), (0.5, 450.0)];

fn started_at(delta: f64, speed: f64, start_before_weld_m: f64, element_length_m: f64) -> Simulation {
    let mut p = welds(delta, delta, speed);
    p.start_before_weld_m = start_before_weld_m;
    p.numerics.element_length_m = element_length_m;
    run(p)
}

/// Each case's ABA peaks, started 1.8 and 10 m before the weld on rail elements of `le`, within 1 %.
fn aba_peaks_keep_a_longer_start(cases: &[(f64, f64)], le: f64) {
    for &(delta, speed) in cases {
        let (a, b) = (started_at(delta, speed, 1.8, le), started_at(delta, speed, 10.0, le));
        for (a, b) in peaks(&a).into_iter().zip(peaks(&b)).skip(1) {
            assert!(rel(a, b) < 0.01, "δ {delta} at {speed}: {a} vs {b} m/s²");
        }
    }
}

/// The pass starts from static equilibrium `start_before_weld_m` (1.8 m) before the weld.
/// Starting 10 m before it instead moves no wheel–rail force peak by 1 % (the standard of the
/// time-step and element checks).
#[test]
fn starting_further_before_the_weld_moves_no_force_peak() {
    let le = RunParams::default().numerics.element_length_m;
    for (delta, speed) in START_CASES {
        let (a, b) = (started_at(delta, speed, 1.8, le), started_at(delta, speed, 10.0, le));
        let (a, b) = (a.summary.left.max_force_kn, b.summary.left.max_force_kn);
        assert!(rel(a, b) < 0.01, "δ {delta} at {speed}: {a} vs {b} kN");
    }
}

/// On a rail mesh half as long, where no element under the wheel's path is longer than
/// 0.065 m, starting 10 m before the weld moves no ABA peak by 1 % either, where the default
/// mesh's does (the ignored check below).
#[test]
fn starting_further_before_the_weld_on_a_finer_mesh_moves_no_aba_peak() {
    aba_peaks_keep_a_longer_start(&[(-0.3, 300.0), (0.2, 375.0)], 0.5 * RunParams::default().numerics.element_length_m);
}

/// The same on the default mesh, whose elements under the wheel's path grow to 0.065 m away
/// from the weld (over `track::COARSE_BAYS_UNDER_PATH` seat bays, fine again beyond): at the start cases, and at 150 km/h,
/// where those elements pass at 641 Hz, on the axle's ~644 Hz mode. (Elements of 0.13 m
/// under the path, as the mesh had, passed there at 300 km/h and moved ABA peaks by up to
/// 4.7 %.)
#[test]
fn starting_further_before_the_weld_moves_no_aba_peak() {
    let le = RunParams::default().numerics.element_length_m;
    aba_peaks_keep_a_longer_start(&START_CASES, le);
    aba_peaks_keep_a_longer_start(&[(0.2, 150.0), (-0.3, 150.0)], le);
}

#[test]
fn rigid_wheelset_acceleration_is_the_force_balance() {
    let mut p = welds(0.2, 0.2, 300.0);
    p.vehicle.elastic = false;
    let sim = run(p.clone());
    let (mc, mw) = (p.vehicle.sprung_mass_kg, p.vehicle.wheelset_mass_kg);
    // Heave of the rigid body: Mw·z̈ = F_L + F_R − (Mw + Mc)·g, the suspension force staying at
    // Mc·g over milliseconds (its own frequency is about 2 Hz).
    let mut worst: f64 = 0.0;
    for i in 0..sim.time_s.len() {
        let heave = 0.5 * (sim.aba[0][i] + sim.aba[1][i]);
        let balance = (sim.force_n[0][i] + sim.force_n[1][i] - (mw + mc) * GRAVITY) / mw;
        worst = worst.max((heave - balance).abs());
    }
    assert!(worst < 2.0, "heave acceleration differs from the force balance by {worst} m/s²");
    // Loss of contact: free fall under the sprung load.
    let fall = (mc + mw) * GRAVITY / mw;
    assert!(sim.summary.left.min_force_kn == 0.0, "the baseline weld lifts the wheel off");
    assert!(rel(sim.summary.left.max_down_aba, fall) < 0.02, "{} vs {fall}", sim.summary.left.max_down_aba);
}

#[test]
fn bare_wheelset_zero_sprung_mass_carries_its_own_weight_and_balances_exactly() {
    // A zero sprung mass is a legitimate limit: the wheelset alone on the rails.
    let mut p = welds(0.2, 0.2, 300.0);
    p.vehicle.sprung_mass_kg = 0.0;
    let mw = p.vehicle.wheelset_mass_kg;
    let valid = p.clone().validate().unwrap();
    let st = System::new(&valid).unwrap().static_state().unwrap();
    for side in 0..2 {
        assert!(rel(st.force_n[side], mw * GRAVITY / 2.0) < 1e-9, "{} N", st.force_n[side]);
    }
    let started = std::time::Instant::now();
    let elastic = run(p.clone());
    assert!(started.elapsed().as_secs_f64() < 5.0, "a bare wheelset runs like a loaded one");
    assert!(rel(elastic.static_force_n[0], mw * GRAVITY / 2.0) < 1e-9);
    assert!(elastic.summary.left.max_force_kn > mw * GRAVITY / 2.0 * 1e-3, "the weld still hits");

    // Rigid: nothing but the contacts and gravity act, so Mw·z̈ = F_L + F_R − Mw·g at every
    // sample, and the wheelset falls at g when the wheels lift off.
    p.vehicle.elastic = false;
    let sim = run(p);
    let mut worst: f64 = 0.0;
    for i in 0..sim.time_s.len() {
        let heave = 0.5 * (sim.aba[0][i] + sim.aba[1][i]);
        let balance = (sim.force_n[0][i] + sim.force_n[1][i]) / mw - GRAVITY;
        worst = worst.max((heave - balance).abs());
    }
    assert!(worst < 1e-3, "heave acceleration differs from the force balance by {worst} m/s²");
    if sim.summary.left.min_force_kn == 0.0 {
        assert!(rel(sim.summary.left.max_down_aba, GRAVITY) < 0.02, "{}", sim.summary.left.max_down_aba);
    }
}

/// Deflection under a static point load on an elastically supported Euler beam:
/// w = P·β/(2k), β = (k/(4EI))^(1/4) (Hetényi), with k the fastener stiffness per metre.
#[test]
fn track_static_deflection_matches_the_beam_on_elastic_foundation() {
    let p = RunParams::default().validate().unwrap();
    let sys = System::new(&p).unwrap();
    let st = sys.static_state().unwrap();
    let t = &p.track;
    let k = t.fastener_stiffness_n_per_m / t.seat_spacing_m;
    let ei = t.rail_youngs_modulus_pa * t.rail_inertia_m4;
    let beta = (k / (4.0 * ei)).powf(0.25);
    let load = st.force_n[0];
    // Rail self-weight adds m'g/k uniformly.
    let w_exact = load * beta / (2.0 * k) + t.rail_mass_kg_per_m * GRAVITY / k;
    let (e, w) = sys.track.locate(sys.wheel_x(0.0), &mut 0);
    let d = sys.track.element_dofs(0, e);
    let rail: f64 = (0..4).map(|q| w[q] * st.x[d[q]]).sum();
    // Discrete supports and shear make a few per cent; the slab and mortar add microns.
    assert!(rel(-rail, w_exact) < 0.06, "{} mm vs {} mm", -rail * 1e3, w_exact * 1e3);
}

/// Natural frequencies of a simply supported Timoshenko beam against the exact
/// (Timoshenko 1921) frequency equation.
#[test]
fn rail_beam_frequencies_match_timoshenko_theory() {
    let t = RunParams::default().track;
    let s: Section = rail_section(&t);
    let length = 3.0;
    let n_el = 120;
    let le = length / n_el as f64;
    let mut m = Model::default();
    let nodes: Vec<usize> = (0..=n_el).map(|_| {
        let w = m.add_dof(0.0);
        m.add_dof(0.0);
        w
    }).collect();
    for e in 0..n_el {
        m.add_beam(nodes[e], nodes[e + 1], &s, le);
    }
    m.fix(nodes[0]);
    m.fix(nodes[n_el]);
    m.finish();
    let free: Vec<usize> = (0..m.len()).filter(|&i| !m.is_fixed(i)).collect();
    let idx = |d: usize| free.iter().position(|&f| f == d);
    let n = free.len();
    let mut k = nalgebra::DMatrix::<f64>::zeros(n, n);
    for (i, j, v) in m.stiffness_triplets() {
        if let (Some(a), Some(b)) = (idx(i), idx(j)) {
            k[(a, b)] += v / (m.mass[i] * m.mass[j]).sqrt();
        }
    }
    let mut fe: Vec<f64> = nalgebra::SymmetricEigen::new(k).eigenvalues.iter().map(|l| l.sqrt()).collect();
    fe.sort_by(f64::total_cmp);
    // Exact: for mode n, kₙ = nπ/L, ω solves
    // (ρI)(ρA/κGA)ω⁴ − (ρA + ρI·k²·(1 + EI/(κGA)·ρA/ρI·… )) — written as the standard quadratic:
    // a·ω⁴ − b·ω² + c = 0 with a = ρI·m/κGA, b = m + k²(ρI + EI·m/κGA), c = EI·k⁴.
    for mode in 1..=6 {
        let kn = mode as f64 * std::f64::consts::PI / length;
        let a = s.rotary_per_m * s.mass_per_m / s.kga;
        let b = s.mass_per_m + kn * kn * (s.rotary_per_m + s.ei * s.mass_per_m / s.kga);
        let c = s.ei * kn.powi(4);
        let w2 = (b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
        let exact = w2.sqrt();
        assert!(rel(fe[mode - 1], exact) < 0.01, "mode {mode}: {} vs {exact} rad/s", fe[mode - 1]);
    }
}

#[test]
fn reference_baseline_force_within_10_percent() {
    let sim = run(welds(0.2, 0.2, 300.0));
    let f = sim.summary.left.max_force_kn;
    assert!(rel(f, 158.22) < 0.10, "max force {f} kN vs the study's 158.22 kN");
}

#[test]
fn force_rises_with_speed_and_height_and_falls_with_length_over_convex_welds() {
    let f = |d: f64, v: f64, lambda: f64| {
        let mut p = welds(d, d, v);
        p.left.wavelength_m = lambda;
        p.right.wavelength_m = lambda;
        run(p).summary
    };
    let (v200, v300, v400) = (f(0.2, 200.0, 0.1), f(0.2, 300.0, 0.1), f(0.2, 400.0, 0.1));
    assert!(v200.left.max_force_kn < v300.left.max_force_kn && v300.left.max_force_kn < v400.left.max_force_kn);
    let (d1, d3) = (f(0.1, 300.0, 0.1), f(0.3, 300.0, 0.1));
    assert!(d1.left.max_force_kn < v300.left.max_force_kn && v300.left.max_force_kn < d3.left.max_force_kn);
    assert!(d1.left.max_up_aba < v300.left.max_up_aba && v300.left.max_up_aba < d3.left.max_up_aba);
    let long = f(0.2, 300.0, 0.2);
    assert!(long.left.max_force_kn < v300.left.max_force_kn);
    // The ABA is far more sensitive to λ than the force.
    let drop_force = 1.0 - long.left.max_force_kn / v300.left.max_force_kn;
    let drop_aba = 1.0 - long.left.max_up_aba / v300.left.max_up_aba;
    assert!(drop_aba > drop_force, "ABA drop {drop_aba} vs force drop {drop_force}");
}

/// Time of the first sample whose |ABA| exceeds `level`.
fn onset(sim: &Simulation, side: usize, level: f64) -> f64 {
    let i = sim.aba[side].iter().position(|a| a.abs() > level).expect("an excursion");
    sim.time_s[i]
}

#[test]
fn one_sided_weld_smooth_side_force_barely_moves_its_aba_rises_and_lags() {
    let smooth = run(welds(0.0, 0.0, 300.0));
    let one = run(welds(0.2, 0.0, 300.0));
    let f_smooth = smooth.summary.right.max_force_kn;
    let f_one = one.summary.right.max_force_kn;
    // "Barely moves": the smooth side's dynamic increment is an order of magnitude below the
    // weld side's (the study gives no number).
    let weld_increment = one.summary.left.max_force_kn - f_smooth;
    assert!(f_one - f_smooth < 0.1 * weld_increment, "smooth side force {f_one} vs {f_smooth} kN, weld side +{weld_increment} kN");
    assert!(one.summary.left.max_force_kn > 2.0 * f_one);
    assert!(one.summary.right.max_up_aba > 3.0 * smooth.summary.right.max_up_aba);
    // The signal travels along the axle: the smooth side's box responds later.
    let level = 30.0;
    let (t_weld, t_smooth) = (onset(&one, 0, level), onset(&one, 1, level));
    assert!(t_smooth > t_weld, "smooth side at {t_smooth} s, weld side at {t_weld} s");
}

/// The track's lowest natural frequency against the rail on its fasteners as a continuous
/// elastic support: ω² = k/m' + EI·(π/L)⁴/m' (k the fastener stiffness per metre, L the track).
/// Found by inverse iteration on the track's own stiffness and lumped masses.
#[test]
fn track_lowest_frequency_is_the_rail_on_its_fasteners() {
    use weldcheck_solver::banded::Banded;
    let p = RunParams::default().validate().unwrap();
    let sys = System::new(&p).unwrap();
    let nt = sys.track.n_dofs;
    let order = &sys.track.banded_order;
    let m = &sys.model.mass;
    let free: Vec<bool> = (0..nt).map(|d| !sys.model.is_fixed(d)).collect();
    let trip: Vec<(usize, usize, f64)> = sys
        .stiffness_triplets()
        .into_iter()
        .filter(|t| t.0 < nt && t.1 < nt)
        .map(|(i, j, v)| (order[i], order[j], v))
        .collect();
    let mut k = Banded::zeros(nt, Banded::bandwidth(&trip, nt));
    for &(i, j, v) in &trip {
        if i >= j {
            k.add(i, j, v);
        }
    }
    for d in 0..nt {
        if !free[d] {
            k.fix(order[d]);
        }
    }
    let chol = k.cholesky().unwrap();
    // Inverse iteration for K·φ = ω²·M·φ, in banded numbering.
    let mass: Vec<f64> = {
        let mut mm = vec![0.0; nt];
        for d in 0..nt {
            mm[order[d]] = if free[d] { m[d] } else { 0.0 };
        }
        mm
    };
    let mut x: Vec<f64> = (0..nt).map(|i| 1.0 + 0.1 * ((i % 7) as f64)).collect();
    let mut omega2 = 0.0;
    for _ in 0..200 {
        let mut y: Vec<f64> = x.iter().zip(&mass).map(|(a, b)| a * b).collect();
        chol.solve(&mut y);
        let mx: f64 = y.iter().zip(&mass).map(|(a, b)| a * a * b).sum();
        let xy: f64 = x.iter().zip(&y).zip(&mass).map(|((a, b), c)| a * b * c).sum();
        omega2 = xy / mx;
        let norm = mx.sqrt();
        x = y.iter().map(|v| v / norm).collect();
    }
    let t = &p.track;
    let length = sys.track.node_x[sys.track.node_x.len() - 1] - sys.track.node_x[0];
    let ei = t.rail_youngs_modulus_pa * t.rail_inertia_m4;
    let kf = t.fastener_stiffness_n_per_m / t.seat_spacing_m;
    let mr = t.rail_mass_kg_per_m;
    let exact = (kf / mr + ei * (std::f64::consts::PI / length).powi(4) / mr).sqrt();
    let fe = omega2.sqrt();
    println!("lowest track frequency {:.2} Hz, continuous-support value {:.2} Hz", fe / std::f64::consts::TAU, exact / std::f64::consts::TAU);
    assert!(rel(fe, exact) < 0.03, "{:.1} Hz vs {:.1} Hz", fe / std::f64::consts::TAU, exact / std::f64::consts::TAU);
}

/// Frequency (Hz) of the largest amplitude between `lo` and `hi`, by a direct Fourier sum over
/// the 10 ms after the weld (Hann window), in 5 Hz steps.
fn dominant_hz(sim: &Simulation, side: usize, lo: f64, hi: f64) -> f64 {
    let (t0, t1) = (sim.weld_time_s - 0.002, sim.weld_time_s + 0.008);
    let pts: Vec<(f64, f64)> =
        sim.time_s.iter().zip(&sim.aba[side]).filter(|(t, _)| **t >= t0 && **t <= t1).map(|(t, a)| (*t, *a)).collect();
    let mean = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
    let n = pts.len() as f64;
    let mut best = (0.0, lo);
    let mut f = lo;
    while f <= hi {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, (t, a)) in pts.iter().enumerate() {
            let w = 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / (n - 1.0)).cos();
            let ph = std::f64::consts::TAU * f * t;
            re += w * (a - mean) * ph.cos();
            im += w * (a - mean) * ph.sin();
        }
        let amp = re.hypot(im);
        if amp > best.0 {
            best = (amp, f);
        }
        f += 5.0;
    }
    best.1
}

#[test]
fn one_sided_weld_moves_the_smooth_sides_band_down() {
    // The study: the smooth side's high band moves down, about 600 → 500 Hz.
    let one = run(welds(0.2, 0.0, 300.0));
    let (weld_side, smooth_side) = (dominant_hz(&one, 0, 300.0, 1000.0), dominant_hz(&one, 1, 300.0, 1000.0));
    println!("dominant ABA frequency: weld side {weld_side} Hz, smooth side {smooth_side} Hz");
    assert!((500.0..=800.0).contains(&weld_side), "{weld_side} Hz");
    assert!(smooth_side < 0.9 * weld_side, "{smooth_side} Hz vs {weld_side} Hz");
}

#[test]
fn stiffening_the_elastic_wheelset_approaches_the_rigid_one() {
    let mut rigid = welds(0.2, 0.2, 300.0);
    rigid.vehicle.elastic = false;
    let r = peaks(&run(rigid));
    let stiffened = |scale: f64| {
        let mut p = welds(0.2, 0.2, 300.0);
        p.vehicle.wheelset.stiffness_scale = scale;
        peaks(&run(p))
    };
    let (s100, s1000) = (stiffened(100.0), stiffened(1000.0));
    println!("rigid {r:?}, ×100 {s100:?}, ×1000 {s1000:?}");
    for k in 0..3 {
        // Closer at ×1000 than at ×100, and close.
        assert!((s1000[k] - r[k]).abs() <= (s100[k] - r[k]).abs(), "quantity {k}");
    }
    assert!(rel(s1000[0], r[0]) < 0.002, "force {} vs {}", s1000[0], r[0]);
    assert!(rel(s1000[1], r[1]) < 0.02, "up ABA {} vs {}", s1000[1], r[1]);
    assert!(rel(s1000[2], r[2]) < 0.08, "down ABA {} vs {}", s1000[2], r[2]);
}

/// The reference study's baseline ABA (max upward 250.67 m/s², max downward about 248 m/s²)
/// within 25 %: an acceptance criterion this model does not meet yet (README, "Where it
/// differs"). Run it with `cargo test -p weldcheck-solver -- --ignored`.
#[test]
#[ignore = "open: the baseline ABA is +20 % (up) / +64 % (down) above the study's"]
fn reference_baseline_aba_within_25_percent() {
    let s = run(welds(0.2, 0.2, 300.0)).summary;
    assert!(rel(s.left.max_up_aba, 250.67) < 0.25, "max up ABA {} m/s²", s.left.max_up_aba);
    assert!(rel(s.left.max_down_aba, 248.0) < 0.25, "max down ABA {} m/s²", s.left.max_down_aba);
}

/// The earlier beam model (data/synthetic/systems/beam_model_v1.toml's mechanisms): both
/// mechanisms, on by default since the fit to the study, switched off — the rail head on its web
/// and the contact patch's filter — so the checks keep covering both forms of the model.
fn with_mechanisms_off(mut p: RunParams) -> RunParams {
    p.track.rail_head.enabled = false;
    p.contact.patch_filter = false;
    p
}

#[test]
fn mechanisms_off_static_start_is_solved_not_rung_out() {
    let p = with_mechanisms_off(RunParams::default()).validate().unwrap();
    let sys = System::new(&p).unwrap();
    let st = sys.static_state().unwrap();
    let n = sys.len();
    let mut f = vec![0.0; n];
    let mut ws = Default::default();
    // Primed as the integrator primes it: the first evaluation sizes the patch.
    sys.forces(0.0, &st.x, &vec![0.0; n], &mut ws, &mut f);
    let cs = sys.forces(0.0, &st.x, &vec![0.0; n], &mut ws, &mut f);
    for side in 0..2 {
        assert!(rel(cs[side].force_n, st.force_n[side]) < 1e-6, "{} vs {}", cs[side].force_n, st.force_n[side]);
    }
    let worst = (0..n).filter(|&i| sys.model.inv_mass[i] > 0.0).map(|i| f[i].abs()).fold(0.0, f64::max);
    assert!(worst < 1e-3 * st.force_n[0], "largest residual force {worst} N");
}

#[test]
fn mechanisms_off_halving_the_time_step_changes_peaks_by_less_than_one_percent() {
    let base = run(with_mechanisms_off(welds(0.2, 0.2, 300.0)));
    let mut p = with_mechanisms_off(welds(0.2, 0.2, 300.0));
    p.numerics.dt_s = Some(base.summary.dt_s / 2.0);
    let fine = run(p);
    for (a, b) in peaks(&base).into_iter().zip(peaks(&fine)) {
        assert!(rel(a, b) < 0.01, "{a} vs {b}");
    }
}

#[test]
fn mechanisms_off_halving_the_rail_element_length_changes_peaks_by_less_than_one_percent() {
    for (weld, speed) in [(0.2, 300.0), (-0.5, 400.0)] {
        let base = run(with_mechanisms_off(welds(weld, weld, speed)));
        let mut p = with_mechanisms_off(welds(weld, weld, speed));
        p.numerics.element_length_m /= 2.0;
        let fine = run(p);
        for (a, b) in peaks(&base).into_iter().zip(peaks(&fine)) {
            assert!(rel(a, b) < 0.01, "δ {weld} mm, {speed} km/h: {a} vs {b}");
        }
    }
}

#[test]
fn mechanisms_off_mirroring_the_welds_mirrors_the_outputs() {
    let a = run(with_mechanisms_off(welds(0.3, -0.1, 300.0)));
    let b = run(with_mechanisms_off(welds(-0.1, 0.3, 300.0)));
    for (x, y) in [(&a.aba[0], &b.aba[1]), (&a.force_n[0], &b.force_n[1])] {
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = x.iter().zip(y.iter()).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(diff < 1e-9 * scale, "mirror mismatch {diff} of {scale}");
    }
}

#[test]
fn mechanisms_off_smooth_rail_aba_stays_within_10_g_after_one_metre() {
    let sim = run(with_mechanisms_off(welds(0.0, 0.0, 300.0)));
    let settle_s = 1.0 / (300.0 / 3.6);
    for side in 0..2 {
        let worst = sim.time_s.iter().zip(&sim.aba[side]).filter(|(t, _)| **t > settle_s).map(|(_, a)| a.abs()).fold(0.0, f64::max);
        assert!(worst < 10.0 * GRAVITY, "side {side}: {worst} m/s²");
    }
}

#[test]
fn mechanisms_on_are_the_default_bit_for_bit() {
    // On by default, and an explicit `true` is the default.
    let a = run(welds(0.2, 0.2, 300.0));
    let mut p = welds(0.2, 0.2, 300.0);
    p.track.rail_head.enabled = true;
    p.contact.patch_filter = true;
    let b = run(p);
    assert_eq!(a.force_n, b.force_n);
    assert_eq!(a.aba, b.aba);
}

#[test]
fn head_on_web_softens_the_contact_by_its_compliance_statically() {
    // With the wheel at rest the head adds its compliance c in series: the rim sits c·F lower.
    let mut p = RunParams::default();
    p.track.rail_head.enabled = false;
    let off = p.clone().validate().unwrap();
    p.track.rail_head.enabled = true;
    let on = p.validate().unwrap();
    let (so, sn) = (System::new(&off).unwrap(), System::new(&on).unwrap());
    let c = sn.track.local_compliance_m_per_n;
    assert!(c > 1e-10 && c < 5e-10, "{c}");
    let (xo, xn) = (so.static_state().unwrap(), sn.static_state().unwrap());
    for side in 0..2 {
        let drop = so.wheelset.rim[side].eval(&xo.x) - sn.wheelset.rim[side].eval(&xn.x);
        assert!(rel(drop, c * xo.force_n[side]) < 1e-9, "{drop} vs {}", c * xo.force_n[side]);
    }
}

#[test]
fn mechanisms_off_rigid_wheelset_is_the_force_balance_and_the_stiffened_limit() {
    let mut p = with_mechanisms_off(welds(0.2, 0.2, 300.0));
    p.vehicle.elastic = false;
    let sim = run(p.clone());
    let (mc, mw) = (p.vehicle.sprung_mass_kg, p.vehicle.wheelset_mass_kg);
    let mut worst: f64 = 0.0;
    for i in 0..sim.time_s.len() {
        let heave = 0.5 * (sim.aba[0][i] + sim.aba[1][i]);
        let balance = (sim.force_n[0][i] + sim.force_n[1][i] - (mw + mc) * GRAVITY) / mw;
        worst = worst.max((heave - balance).abs());
    }
    assert!(worst < 2.0, "heave acceleration differs from the force balance by {worst} m/s²");
    let r = peaks(&sim);
    let mut s = with_mechanisms_off(welds(0.2, 0.2, 300.0));
    s.vehicle.wheelset.stiffness_scale = 1000.0;
    let s1000 = peaks(&run(s));
    assert!(rel(s1000[0], r[0]) < 0.002, "force {} vs {}", s1000[0], r[0]);
    assert!(rel(s1000[1], r[1]) < 0.02, "up ABA {} vs {}", s1000[1], r[1]);
}
