//! What the wheelset's own past does not predict: the residual of a linear predictor of the
//! high-passed ABA, a scan channel that a weld's ring-down does not fill.
//!
//! After an impact the wheelset rings for metres (its bending modes are lightly damped: at
//! 300 km/h a +0.3 mm weld's ring still stands at 100 m/s² 5 m on, against 30–70 m/s² of
//! rough rail before it), so in a record with welds a few metres apart nearly every block of
//! the envelope rings and the quiet floor ([`super::floor`]) reads the ring as the floor: a
//! second weld in the first's ring adds little to the envelope. A free ring is the response
//! of a linear system to what came before, and so predictable from the signal's own past; a
//! weld's blow is new input. The predictor here reads each sample from the samples
//! [`HORIZON_S`] and more before it (a least-squares fit over the held track, by its
//! autocorrelation), and its residual is what the past did not announce: the rail's excitation
//! as the wheelset filters it over the last [`HORIZON_S`]. On that residual's 1 ms envelope a
//! ring-down is as quiet as rolling, and each weld's blow stands out on its own (the 9 m
//! record of three welds: each 3–4 times the residual's background).

use nalgebra::{DMatrix, DVector};

use crate::signal::{dot, moving_rms};

/// How far ahead the predictor reads, s: half the time a λ 0.1 m weld takes to pass at
/// 300 km/h (1.2 ms). Within it the weld's forced response is smooth and a shorter horizon
/// predicts part of the blow from its own start (on the 9 m three-weld record a one-sample
/// horizon left each weld 2.5 times the residual's background, 8–24 samples 3–4 times); a free
/// ring is predictable over any horizon.
pub const HORIZON_S: f64 = 0.625e-3;

/// The past the predictor reads, s: two and a half periods of the axle's bending mode
/// (about 640 Hz), the slowest ring above the scan's band that a record shows for metres; a
/// mode is known to a predictor from a couple of its periods.
pub const HISTORY_S: f64 = 3.75e-3;

/// Spacing of the predictor's taps, s (at least one sample): 156 µs, four samples at 25.6 kHz,
/// so 24 taps span the history. A predictor of a few lightly damped modes needs its taps to
/// span their periods, not to read every sample; taps half as far apart (48) left the
/// residual's contrast on the 9 m three-weld record the same (each weld 3–4 times the
/// background either way) at twice the cost.
pub const TAP_SPACING_S: f64 = 156.25e-6;

/// The diagonal loading of the normal equations, a fraction of the signal's power: a white
/// floor (a sensor's noise) that keeps them solvable when the record is nearly a pure tone.
const LOADING: f64 = 1e-6;

/// The predictor's geometry at sample rate `fs`: (horizon, tap spacing, taps), in samples.
fn geometry(fs: f64) -> (usize, usize, usize) {
    let horizon = ((HORIZON_S * fs).round() as usize).max(1);
    let spacing = ((TAP_SPACING_S * fs).round() as usize).max(1);
    let taps = ((HISTORY_S * fs / spacing as f64).round() as usize).max(1);
    (horizon, spacing, taps)
}

/// The residual of the [`HORIZON_S`]-ahead linear predictor of `x` (the high-passed ABA of
/// one side at sample rate `fs`), fitted over `x` itself: each sample less what the samples
/// [`HORIZON_S`] before it and over the [`HISTORY_S`] before that predict. NaN where the
/// predictor has no full past (the first samples), and where `x` has no power (a dead
/// channel) zero; all NaN should the normal equations not be positive definite (their
/// diagonal loading keeps them so for any finite record).
pub fn prediction_residual(x: &[f64], fs: f64) -> Vec<f64> {
    let (horizon, spacing, taps) = geometry(fs);
    let reach = horizon + (taps - 1) * spacing;
    let n = x.len();
    if n <= reach {
        return vec![f64::NAN; n];
    }
    // The autocorrelation at the lags the normal equations read: multiples of the tap spacing
    // (the Gram matrix) and the horizon beyond each tap (the right-hand side).
    let mut r = vec![f64::NAN; reach + 1];
    for lag in (0..taps).map(|k| k * spacing).chain((0..taps).map(|k| horizon + k * spacing)) {
        if r[lag].is_nan() {
            r[lag] = dot(&x[..n - lag], &x[lag..]) / n as f64;
        }
    }
    let mut e = vec![f64::NAN; n];
    if !(r[0] > 0.0 && r[0].is_finite()) {
        e[reach..].fill(0.0);
        return e;
    }
    let gram = DMatrix::from_fn(taps, taps, |i, j| r[i.abs_diff(j) * spacing] + if i == j { LOADING * r[0] } else { 0.0 });
    let rhs = DVector::from_fn(taps, |i, _| r[horizon + i * spacing]);
    let Some(coef) = gram.cholesky().map(|c| c.solve(&rhs)) else { return e };
    // e[i] = x[i] − Σₖ cₖ x[i − horizon − k·spacing], tap by tap over the whole span (each a
    // contiguous multiply-add, so it vectorises).
    let out = &mut e[reach..];
    out.copy_from_slice(&x[reach..]);
    for (k, &c) in coef.iter().enumerate() {
        let lag = horizon + k * spacing;
        for (o, &v) in out.iter_mut().zip(&x[reach - lag..n - lag]) {
            *o -= c * v;
        }
    }
    e
}

/// The first sample at which [`prediction_residual`] at rate `fs` has a value.
pub fn first_residual(fs: f64) -> usize {
    let (horizon, spacing, taps) = geometry(fs);
    horizon + (taps - 1) * spacing
}

/// The moving-RMS envelope (half window `half` samples, as the scan's ABA envelope) of a
/// [`prediction_residual`] at rate `fs`: NaN until the predictor and the window have a full
/// past.
pub fn envelope(residual: &[f64], fs: f64, half: usize) -> Vec<f64> {
    let filled: Vec<f64> = residual.iter().map(|&v| if v.is_finite() { v } else { 0.0 }).collect();
    let mut env = moving_rms(&filled, half);
    let unknown = (first_residual(fs) + half).min(env.len());
    env[..unknown].fill(f64::NAN);
    env
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// Noise-like rolling (a hash, ±1) and a 640 Hz ring, lightly damped, struck at `blows`
    /// (sample indices, each a 1.2 ms half-sine forcing of `strength`).
    fn rung(n: usize, fs: f64, blows: &[(usize, f64)]) -> Vec<f64> {
        let (w, zeta) = (TAU * 640.0, 0.005);
        let dt = 1.0 / fs;
        let (mut y, mut v) = (0.0f64, 0.0f64);
        (0..n)
            .map(|i| {
                let rough = ((i as f64 * 12.9898).sin() * 43_758.545).fract() - 0.5;
                let force: f64 = blows.iter().map(|&(at, s)| {
                    let t = (i as f64 - at as f64) * dt;
                    if (0.0..1.2e-3).contains(&t) { s * (std::f64::consts::PI * t / 1.2e-3).sin() } else { 0.0 }
                }).sum::<f64>() + 40.0 * rough;
                // Semi-implicit Euler of y'' + 2ζωy' + ω²y = f, read as its acceleration.
                let a = force * w * w * 1e-4 - 2.0 * zeta * w * v - w * w * y;
                v += a * dt;
                y += v * dt;
                a
            })
            .collect()
    }

    fn block_peaks(env: &[f64], block: usize) -> Vec<f64> {
        env.chunks(block).map(|c| c.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max)).collect()
    }

    #[test]
    fn a_ring_down_is_predicted_and_a_blow_within_it_is_not() {
        // 0.4 s at 25.6 kHz; a strong blow at 0.1 s, a blow a third as strong 60 ms later,
        // while the first still rings (ζ 0.5 %: the ring decays by e in 50 ms).
        let fs = 25_600.0;
        let (first, second) = (2_560, 2_560 + 1_536);
        let x = rung(10_240, fs, &[(first, 3000.0), (second, 1000.0)]);
        let block = 256; // 10 ms
        let (env, res) = (block_peaks(&moving_rms(&x, 13), block), block_peaks(&envelope(&prediction_residual(&x, fs), fs, 13), block));
        let quiet = |p: &[f64]| p[1..9].iter().copied().fold(0.0, f64::max);
        let (b1, b2) = (first / block, second / block);
        // On the signal, the second blow is lost in the first's ring: its block no louder
        // than the blocks of ring just before it.
        assert!(env[b2] < 1.5 * env[b2 - 1], "envelope: {:?}", &env[b1..b2 + 3]);
        // On the residual, the ring between them is as quiet as the rolling before the
        // first, and each blow stands well above it (the block before the second holds the
        // envelope's half window of it).
        let ring = res[b1 + 2..b2 - 1].iter().copied().fold(0.0, f64::max);
        assert!(ring < 2.0 * quiet(&res), "ring {ring} vs rolling {}", quiet(&res));
        assert!(res[b1] > 5.0 * quiet(&res) && res[b2] > 3.0 * ring.max(quiet(&res)), "{:?}", &res[b1 - 1..b2 + 2]);
    }

    #[test]
    fn the_predictor_needs_its_past_and_a_dead_channel_has_no_residual() {
        let fs = 2_048.0;
        let reach = first_residual(fs);
        assert_eq!(geometry(fs), (1, 1, 8));
        assert_eq!(reach, 8);
        let x = rung(400, fs, &[]);
        let e = prediction_residual(&x, fs);
        assert!(e[..reach].iter().all(|v| v.is_nan()) && e[reach..].iter().all(|v| v.is_finite()));
        assert!(prediction_residual(&x[..reach], fs).iter().all(|v| v.is_nan()));
        let dead = prediction_residual(&[0.0; 100], fs);
        assert!(dead[reach..].iter().all(|&v| v == 0.0));
        assert_eq!(geometry(25_600.0), (16, 4, 24));
    }
}
