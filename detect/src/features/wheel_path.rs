//! The axle box's vertical path over the weld: the ABA integrated twice and band-limited in
//! *space*, so the weld reads as what it is — a bump or a dip of the rail a fraction of a
//! millimetre high and λ long.
//!
//! Why: the ABA itself is dominated by the wheelset's ringing and by short-wave roughness
//! (acceleration grows with frequency squared), so a low weld slope hides below that floor in
//! the ABA envelope. Integrated twice, the same record weighs every wavelength by λ²: roughness
//! at the ISO 3095 limit is a few µm per third-octave band (7 µm at 0.4 m), so a weld of a
//! tenth of a millimetre stands well clear of it. Where the wheel follows the weld, the path's sign says
//! convex (up) or concave (down) and its width says λ; the other side's box moves the opposite
//! way and less when the weld is on one rail only (the wheelset rolls about the smooth wheel's
//! contact). Where it does not — a deep concave weld flown over, or a proud one whose impact
//! force pushes the rail down by as much as δ — the path's *order* (rise before fall or after)
//! and its profile around the event carry the sign instead, so those are features too.
//!
//! The band: a high-pass at `speed / PATH_HIGHPASS_WAVELENGTH_M` after the record's offset and
//! after each integration (zero-phase second-order Butterworth sections, run forward and back),
//! so slow car-body motion and integration drift go, and bumps up to about half a metre keep
//! their shape.

use crate::signal::{Biquad, robust_sigma};

/// Longest wavelength the path keeps, m: twice the longest weld of physics.md (0.5 m).
pub const PATH_HIGHPASS_WAVELENGTH_M: f64 = 1.0;
/// Half-length of the stretch of track whose path is read around its event, m: the longest
/// training weld (0.3 m) with the high-pass's side lobes either side.
pub const PATH_WINDOW_M: f64 = 0.4;
/// Track length at each end of the record left out of the event search, m (filter edges).
pub const PATH_EDGE_M: f64 = 0.1;
/// Least track a record must span for its paths to be read, m: the window either side of the
/// event and the edges, 1 m, which is also the longest wavelength the path keeps (a shorter
/// record's path is the filters' transients, not the track).
pub const PATH_MIN_TRACK_M: f64 = 2.0 * (PATH_WINDOW_M + PATH_EDGE_M);
/// Samples of the path its robust level is read from (at most; evenly spread).
pub const LEVEL_SAMPLES: usize = 4096;
/// Speed assumed for the band when the record has none, km/h.
pub const FALLBACK_SPEED_KMH: f64 = 300.0;

/// The vertical paths of the axle boxes, m, sample by sample, for each side with a channel.
pub fn box_paths(aba: [Option<&[f64]>; 2], sample_rate_hz: f64, speed_kmh: Option<f64>) -> [Option<Vec<f64>>; 2] {
    let v = speed_kmh.unwrap_or(FALLBACK_SPEED_KMH) / 3.6;
    let hp = Biquad::high_pass(sample_rate_hz, (v / PATH_HIGHPASS_WAVELENGTH_M).min(0.2 * sample_rate_hz));
    let dt = 1.0 / sample_rate_hz;
    // Offset off, then integrate and high-pass twice; both sides in one pass (two lanes).
    fn chain<const L: usize>(x: &mut [[f64; L]], hp: &Biquad, dt: f64) {
        hp.run(x, false, None);
        hp.run(x, true, None);
        for _ in 0..2 {
            hp.run(x, false, Some(dt));
            hp.run(x, true, None);
        }
    }
    match aba {
        [Some(l), Some(r)] if l.len() == r.len() => {
            let mut x: Vec<[f64; 2]> = l.iter().zip(r).map(|(&a, &b)| [a, b]).collect();
            chain(&mut x, &hp, dt);
            [Some(x.iter().map(|p| p[0]).collect()), Some(x.iter().map(|p| p[1]).collect())]
        }
        sides => sides.map(|side| {
            side.map(|a| {
                let mut x: Vec<[f64; 1]> = a.iter().map(|&v| [v]).collect();
                chain(&mut x, &hp, dt);
                x.into_iter().map(|[v]| v).collect()
            })
        }),
    }
}

/// The vertical path of one axle box, m, sample by sample.
pub fn box_path(aba: &[f64], sample_rate_hz: f64, speed_kmh: Option<f64>) -> Vec<f64> {
    let [p, _] = box_paths([Some(aba), None], sample_rate_hz, speed_kmh);
    p.unwrap_or_default()
}

/// Where the paths of the two boxes together move most: the sample of the largest
/// z_left² + z_right² inside `[lo, hi)` (clipped to the record less its edges).
pub fn path_event(paths: [Option<&[f64]>; 2], lo: usize, hi: usize, edge: usize) -> Option<usize> {
    let n = paths.iter().flatten().map(|p| p.len()).min()?;
    let (a, b) = (lo.max(edge), hi.min(n.saturating_sub(edge)));
    let e = |k: usize| paths.iter().flatten().map(|p| p[k] * p[k]).sum::<f64>();
    (a..b).map(|k| (k, e(k))).max_by(|x, y| x.1.total_cmp(&y.1)).map(|(k, _)| k)
}

/// What one box's path shows over the window around the event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathShape {
    /// Highest and (as a positive number) lowest point of the path in the window, µm.
    pub up_um: f64,
    pub down_um: f64,
    /// (up − down)/(up + down): +1 a pure bump, −1 a pure dip.
    pub asymmetry: f64,
    /// The larger excursion, signed, µm.
    pub main_um: f64,
    /// log10 of |main| over the record's robust path level (1.4826·MAD of the whole path).
    pub log_snr: f64,
    /// Width of the main excursion where it stays beyond half its height, m (a cosine weld's
    /// is about λ/2 when the wheel follows it).
    pub width_m: f64,
    /// Position of the lowest point less that of the highest, m: positive when the path rises
    /// before it falls (a convex weld followed; a concave one flown over reads the other way).
    pub order_m: f64,
    /// Position of the main excursion relative to the event, m (positive: later).
    pub offset_m: f64,
    /// The path at [`PROFILE_OFFSETS_M`] from the event over the larger of up and down: the
    /// shape of the passage, whatever its size.
    pub profile: [f64; PROFILE_POINTS],
}

/// Points of [`PathShape::profile`], at offsets of `PROFILE_STEP_M` from −0.2 to +0.2 m.
pub const PROFILE_POINTS: usize = 9;
/// Spacing of the profile points, m: the shortest weld's length, so ±0.2 m holds the longest
/// training weld (0.3 m) centred on the event.
pub const PROFILE_STEP_M: f64 = 0.05;

impl PathShape {
    pub const NAN: PathShape = PathShape {
        up_um: f64::NAN,
        down_um: f64::NAN,
        asymmetry: f64::NAN,
        main_um: f64::NAN,
        log_snr: f64::NAN,
        width_m: f64::NAN,
        order_m: f64::NAN,
        offset_m: f64::NAN,
        profile: [f64::NAN; PROFILE_POINTS],
    };
}

/// The shape of `path` over `[lo, hi)` around the event sample `event`; `metres_per_sample`
/// converts sample counts to track length (NaN when the speed is unknown: lengths are then
/// missing), `samples_per_m` places the profile points (from a fallback speed if need be).
pub fn shape(path: &[f64], lo: usize, hi: usize, event: usize, metres_per_sample: f64, samples_per_m: f64) -> PathShape {
    let hi = hi.min(path.len());
    if lo >= hi {
        return PathShape::NAN;
    }
    let w = &path[lo..hi];
    let (mut imax, mut imin) = (0, 0);
    for (i, &z) in w.iter().enumerate() {
        if z > w[imax] {
            imax = i;
        }
        if z < w[imin] {
            imin = i;
        }
    }
    let up = w[imax].max(0.0);
    let down = (-w[imin]).max(0.0);
    let (im, main) = if up >= down { (imax, w[imax]) } else { (imin, w[imin]) };
    // The path is smooth on the sample scale (its band ends far below the sample rate), so
    // every k-th sample of it gives the same robust level at a fraction of the cost.
    let stride = path.len().div_ceil(LEVEL_SAMPLES).max(1);
    let level = robust_sigma(&path.iter().step_by(stride).copied().collect::<Vec<_>>());
    let half = 0.5 * main;
    let beyond = |z: f64| if main >= 0.0 { z >= half } else { z <= half };
    let mut a = im;
    while a > 0 && beyond(w[a - 1]) {
        a -= 1;
    }
    let mut b = im + 1;
    while b < w.len() && beyond(w[b]) {
        b += 1;
    }
    PathShape {
        up_um: up * 1e6,
        down_um: down * 1e6,
        asymmetry: if up + down > 0.0 { (up - down) / (up + down) } else { f64::NAN },
        main_um: main * 1e6,
        log_snr: if level > 0.0 && main != 0.0 { (main.abs() / level).log10() } else { f64::NAN },
        width_m: (b - a) as f64 * metres_per_sample,
        order_m: (imin as f64 - imax as f64) * metres_per_sample,
        offset_m: (lo as f64 + im as f64 - event as f64) * metres_per_sample,
        profile: std::array::from_fn(|k| {
            let off = (k as f64 - (PROFILE_POINTS / 2) as f64) * PROFILE_STEP_M * samples_per_m;
            let i = event as f64 + off.round();
            if i >= 0.0 && (i as usize) < path.len() && up.max(down) > 0.0 { path[i as usize] / up.max(down) } else { f64::NAN }
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::high_pass_zero_phase;

    /// The height of a cosine weld of `delta_m` and `lambda_m` under a wheel at `v` m/s that
    /// reaches it at `t0`, sampled at `fs`.
    fn cosine_weld(fs: f64, v: f64, delta_m: f64, lambda_m: f64, t0: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let s = (i as f64 / fs - t0) * v;
                if (0.0..lambda_m).contains(&s) { 0.5 * delta_m * (1.0 - (std::f64::consts::TAU * s / lambda_m).cos()) } else { 0.0 }
            })
            .collect()
    }

    /// The acceleration of a box that follows `z` exactly: its second difference (a sampled
    /// record has no step in it, as the cosine's analytic second derivative has at the weld's
    /// ends, which the trapezoid rule would integrate half a sample off).
    fn second_difference(z: &[f64], fs: f64) -> Vec<f64> {
        (0..z.len())
            .map(|i| if i == 0 || i + 1 == z.len() { 0.0 } else { (z[i + 1] - 2.0 * z[i] + z[i - 1]) * fs * fs })
            .collect()
    }

    #[test]
    fn a_followed_cosine_weld_reads_as_its_bump() {
        let (fs, v) = (25_600.0, 300.0 / 3.6);
        let n = (0.06 * fs) as usize;
        for (delta, lambda) in [(0.2e-3, 0.1), (-0.1e-3, 0.25), (0.05e-3, 0.3)] {
            let profile = cosine_weld(fs, v, delta, lambda, 0.03, n);
            let aba = second_difference(&profile, fs);
            let z = box_path(&aba, fs, Some(300.0));
            let edge = (PATH_EDGE_M / v * fs) as usize;
            let ev = path_event([Some(&z), None], 0, n, edge).unwrap();
            let centre = 0.03 + 0.5 * lambda / v;
            assert!((ev as f64 / fs - centre).abs() * v < 0.02, "event {} m off", (ev as f64 / fs - centre) * v);
            let half = (PATH_WINDOW_M / v * fs) as usize;
            let s = shape(&z, ev - half, ev + half, ev, v / fs, fs / v);
            // Integrating twice undoes the differentiation: the path is the profile itself
            // through the same three high-passes (which take the bump's longest wavelengths,
            // so a long weld reads lower than its δ).
            let c = (v / PATH_HIGHPASS_WAVELENGTH_M).min(0.2 * fs);
            let hp = |x: &[f64]| high_pass_zero_phase(x, fs, c);
            let expect = hp(&hp(&hp(&profile)));
            let e = shape(&expect, ev - half, ev + half, ev, v / fs, fs / v);
            assert_eq!(s.main_um.signum(), delta.signum());
            assert!((s.main_um / e.main_um - 1.0).abs() < 0.01, "{} µm, filtered profile {} µm", s.main_um, e.main_um);
            assert!(s.main_um / (delta * 1e6) > 0.5, "{} µm for {} µm", s.main_um, delta * 1e6);
            assert!(s.asymmetry * delta.signum() > 0.3, "{}", s.asymmetry);
            assert!((s.width_m / (0.5 * lambda) - 1.0).abs() < 0.35, "width {} for λ {}", s.width_m, lambda);
            // The profile: ±1 at the event (the extreme), and point by point the filtered weld's.
            assert!((s.profile[PROFILE_POINTS / 2] - delta.signum()).abs() < 1e-9, "{:?}", s.profile);
            for k in 0..PROFILE_POINTS {
                assert!((s.profile[k] - e.profile[k]).abs() < 0.01, "{:?}\n{:?}", s.profile, e.profile);
            }
        }
    }

    /// A clip ends a metre past its weld, and a logger may cut it a sample sooner or later:
    /// the path over the weld must not hang on which sample is last (the filters' passes back
    /// from the end start from the record's level there, not from its last sample's ringing).
    #[test]
    fn the_path_over_a_weld_does_not_hang_on_the_records_last_sample() {
        use rand::SeedableRng;
        let (fs, v) = (25_600.0, 300.0 / 3.6);
        let n = (2.8 / v * fs) as usize;
        let (delta, lambda, start_m) = (0.1e-3, 0.2, 1.7);
        let profile = cosine_weld(fs, v, delta, lambda, start_m / v, n);
        let centre = ((start_m + 0.5 * lambda) / v * fs) as usize;
        let half = (PATH_WINDOW_M / v * fs) as usize;
        let mut worst = 0.0f64;
        for seed in 0..20 {
            // Roughness and ringing: 20 m/s² of white background, as a rough record has.
            let mut aba = second_difference(&profile, fs);
            crate::synth::add_noise(&mut aba, 20.0, &mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
            let main = |len: usize| {
                let z = box_path(&aba[..len], fs, Some(300.0));
                shape(&z, centre - half, centre + half, centre, v / fs, fs / v).main_um
            };
            let whole = main(n);
            assert!((whole / (delta * 1e6) - 0.75).abs() < 0.25, "{whole} µm for {} µm", delta * 1e6);
            for drop in 1..=4 {
                worst = worst.max((main(n - drop) / whole - 1.0).abs());
            }
        }
        assert!(worst < 0.005, "the weld's path moves {:.2} % with 1–4 samples less", 100.0 * worst);
    }

    #[test]
    fn offset_and_drift_do_not_make_a_path() {
        let fs = 10_000.0;
        let aba: Vec<f64> = (0..5000).map(|i| 9.81 + 1e-3 * i as f64 / fs).collect();
        let z = box_path(&aba, fs, Some(200.0));
        let peak = z[500..4500].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(peak < 1e-7, "{peak} m");
    }

}
