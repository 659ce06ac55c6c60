//! Drawing the cases of a synthetic training set: defect class, weld and track parameters,
//! background roughness and sensor noise. Pure sampling (no physics): `weldcheck generate`
//! turns a [`Case`] into a solver run.
//!
//! Case *i* of a set depends only on (seed, i): its generator is ChaCha8 seeded with the set's
//! seed on stream *i*, so any case can be made without the ones before it.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use weldcheck_solver::params::{ContactModel, RunParams, SEAT_SPACING_M};

use crate::label::{Class, DefectSide};

/// Version of what a case draws and how it is rolled, named in a set's `generator`: bumped
/// whenever a seed's records change, so a folder made before is not resumed or joined as the
/// same set. 2: clean records, one channel, clips, 60–450 km/h, 2–52 kHz, wider systems.
/// 3: the same cases, each rolled in steady rolling after a run-up, its roughness along the
/// whole track (`weldcheck generate`'s `pass`).
pub const DRAWS_VERSION: u32 = 3;

/// The six defect classes in the order case *i* cycles through them (class = i mod 6).
pub const CLASS_CYCLE: [Class; 6] =
    [Class::Smooth, Class::Convex, Class::Concave, Class::OneSidedConvex, Class::OneSidedConcave, Class::Mixed];

/// Sample rates of common measuring systems, Hz: 2 kHz (track-recording cars and the
/// conventional-line field recordings), 5 and 10 kHz (on-board condition monitoring), 10.24,
/// 12.8, 25.6 and 51.2 kHz (IEPE data-acquisition cards, 2ⁿ·100 Hz), 20 kHz. Half the cases
/// take one of these ([`draw_sample_rate_hz`]).
pub const SAMPLE_RATES_HZ: [f64; 8] = [2_000.0, 5_000.0, 10_000.0, 10_240.0, 12_800.0, 20_000.0, 25_600.0, 51_200.0];

/// Range of the drawn sample rates, Hz: from the 2 kHz of the slowest recording systems to
/// 52 kHz, inside what a record may hold (1.9–52.5 kHz, `weldcheck_record::limits`).
pub const SAMPLE_RATE_RANGE_HZ: (f64, f64) = (2_000.0, 52_000.0);

/// Range of a weld's drawn height |δ|, mm (uniform, per welded rail): from 0.05 mm, about where
/// a weld stops standing out of the ISO 3095 roughness (data/synthetic/README.md), to 0.5 mm,
/// beyond the 0.2–0.4 mm the study's welds span. The detector's δ is learnt over it (its
/// trees hold at the tallest height they saw: `weldcheck_assess`'s `height-above-trained`).
pub const HEIGHT_RANGE_MM: (f64, f64) = (0.05, 0.5);

/// Range of the drawn train speeds, km/h: 60 km/h (conventional lines, the field recordings
/// run at 67 km/h) to 450 km/h (above the 350–400 km/h of today's fastest commercial
/// services, which trials exceed). Drawn log-uniformly, as many cases per speed ratio: the
/// wheelset's response stretches on the track with speed, and the low speeds, where a weld
/// rings least, are not thinned out.
pub const SPEED_RANGE_KMH: (f64, f64) = (60.0, 450.0);

/// Sensor noise of a rough case, m/s² rms (white, drawn uniformly). The low end is the
/// recording chain's own floor: an IEPE axle-box accelerometer of 10 mV/g (a ±500 g sensor,
/// the range weld impacts of hundreds of m/s² need) read by a 24-bit IEPE input whose noise
/// is under 18 ppm of its 20 V range rms without filtering (Beckhoff ELM3602, IEPE 0–20 V
/// mode: 0.36 mV, 0.35 m/s²); the top, ten times that floor, stands for the interference
/// cables pick up along a powered train.
pub const NOISE_RMS_RANGE_MPS2: (f64, f64) = (0.5, 5.0);

/// Share of clean cases: no roughness, no sensor noise (what `weldcheck simulate` gives
/// without options, and the limit a ground rail with a good sensor approaches).
pub const CLEAN_SHARE: f64 = 0.2;

/// Share of cases recorded on one side only (half left, half right): loggers with one
/// axle-box accelerometer.
pub const ONE_CHANNEL_SHARE: f64 = 0.2;

/// Share of cases cut to a triggered clip ([`Clip`]) instead of the whole run.
pub const CLIP_SHARE: f64 = 0.25;

/// Range of a clip's length, s: 5 ms (the shortest a record may span,
/// `weldcheck_record::MIN_DURATION_S`: the impact and two periods of the axle boxes' 400–800 Hz
/// ringing) to 40 ms (a triggered logger's usual 10–40 ms). Drawn log-uniformly.
pub const CLIP_RANGE_S: (f64, f64) = (0.005, 0.040);

/// ISO 3095:2013 rail roughness limit spectrum: one-third-octave band centre wavelength, m →
/// level, dB re 1 µm.
pub const ISO3095_LIMIT: [(f64, f64); 17] = [
    (0.4, 17.1), (0.315, 15.0), (0.25, 13.0), (0.2, 11.0), (0.16, 9.0), (0.125, 7.0), (0.1, 4.9), (0.08, 2.9),
    (0.063, 0.9), (0.05, -1.1), (0.04, -3.2), (0.0315, -5.0), (0.025, -5.6), (0.02, -6.2), (0.016, -6.8),
    (0.0125, -7.4), (0.01, -8.0),
];

/// Length of the raised-cosine taper at the start of a roughness profile, m: the profile is
/// zero where the wheel starts (in static equilibrium on a flat rail) and reaches full level
/// over this length.
pub const ROUGHNESS_TAPER_M: f64 = 0.3;
pub const ROUGHNESS_STEP_M: f64 = 0.002;

/// One case of a training set: everything a solver run and its sensor need.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    pub index: u64,
    pub class: Class,
    pub side: DefectSide,
    /// Signed weld height per rail, mm, [left, right] (0 on a smooth rail).
    pub delta_mm: [f64; 2],
    /// Weld length per rail, m, [left, right] (drawn for smooth rails too, unused there).
    pub lambda_m: [f64; 2],
    pub speed_kmh: f64,
    /// Weld centre from the nearest sleeper, m, over the reference bay ([`SEAT_SPACING_M`]:
    /// ±0.325; `generate` scales it to another seat spacing).
    pub weld_position_m: f64,
    pub fastener_stiffness_n_per_m: f64,
    /// Factor on the reference sprung mass (wheel load), [`LOAD_FACTOR_RANGE`].
    pub load_factor: f64,
    /// Background roughness per rail, a draw along the track in metres from the weld centre;
    /// None for a clean case (see [`CLEAN_SHARE`]).
    pub roughness: Option<[Roughness; 2]>,
    /// White sensor noise, m/s² rms (0 for a clean case).
    pub noise_rms: f64,
    pub sample_rate_hz: f64,
    /// The ABA channels recorded.
    pub channels: Channels,
    /// The triggered clip the record is cut to; None: the whole run.
    pub clip: Option<Clip>,
    /// Seed of this case's sensor-noise generator.
    pub noise_seed: u64,
    /// Factors on the base vehicle and track (all 1 in a set made with a fixed system).
    pub system: SystemFactors,
}

/// The axle-box channels a case records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channels {
    Both,
    LeftOnly,
    RightOnly,
}

impl Channels {
    pub fn as_str(self) -> &'static str {
        match self {
            Channels::Both => "both",
            Channels::LeftOnly => "left",
            Channels::RightOnly => "right",
        }
    }
}

/// A triggered logger's clip: `length_s` of record holding the weld centre, `before` of it
/// (a fraction, 0.2–0.6: the logger's pre-trigger share) before the wheel reaches the centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clip {
    pub length_s: f64,
    pub before: f64,
}

impl Clip {
    /// The clip's time span, s, for a run whose wheel reaches the weld centre at `weld_time_s`.
    pub fn span_s(&self, weld_time_s: f64) -> (f64, f64) {
        let start = weld_time_s - self.before * self.length_s;
        (start, start + self.length_s)
    }
}

/// Factors on the base file's vehicle and track that each case draws, so that a classifier
/// trained on the set learns the weld and not one wheelset on one track (domain
/// randomisation). Each is dimensionless, a multiplier on the base value; the ranges, in
/// [`SystemFactors::draw`], span what high-speed hardware in service shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SystemFactors {
    pub axle_box_mass: f64,
    pub wheel_web_stiffness: f64,
    /// On the Hertz contact constant G (of the base contact model at the drawn radius).
    pub contact_constant: f64,
    pub wheel_radius: f64,
    pub wheelset_mass: f64,
    pub suspension_stiffness: f64,
    pub suspension_damping: f64,
    pub fastener_damping: f64,
    pub mortar_modulus: f64,
    /// The rigid-wheelset limit of the solver (`vehicle.elastic = false`) instead of the
    /// elastic axle and wheels.
    pub rigid_wheelset: bool,
}

impl SystemFactors {
    /// The base system itself.
    pub const NOMINAL: SystemFactors = SystemFactors {
        axle_box_mass: 1.0,
        wheel_web_stiffness: 1.0,
        contact_constant: 1.0,
        wheel_radius: 1.0,
        wheelset_mass: 1.0,
        suspension_stiffness: 1.0,
        suspension_damping: 1.0,
        fastener_damping: 1.0,
        mortar_modulus: 1.0,
        rigid_wheelset: false,
    };

    /// Draws the factors; about the reference system (a high-speed trailer wheelset on slab
    /// track) they span high-speed and conventional stock (the axle box, contact constant and
    /// fastener damping as absolute ranges, so the factors are those ranges over the reference
    /// system's values):
    /// - axle box 60–200 kg: a bare housing with a 130 mm tapered-roller unit up to
    ///   boxes carrying covers, sensors, earthing gear and a gearbox's share on powered axles;
    /// - wheel web 0.35–2.8 × 10 GN/m (log-uniform): straight to curved webs, from 920 mm
    ///   conventional wheels to small wheels' stiff webs, the range the default is known within;
    /// - contact constant 0.8–1.4 × Zhai's worn-type G at the reference radius: his conical-tread constant is 1.22 ×
    ///   at R = 0.43 m, and tread and rail-head curvatures change with wear and grinding (G goes
    ///   as the curvature sum to the 1/3: ±20 % is a factor 0.5–1.7 on it);
    /// - wheel radius 0.85–1.07 × 0.43 m (730–920 mm wheels: a small wheel turned down to a
    ///   conventional wheel new);
    /// - wheelset mass 0.8–1.35 × 1168 kg (light trailer axles to powered axles with discs
    ///   or a gear wheel);
    /// - primary suspension stiffness 0.5–2 × 880 kN/m a box side (log-uniform: soft high-speed
    ///   springs to stiff conventional and freight-type primaries) and damping 0.25–4 × 4 kN·s/m
    ///   (log-uniform, undamped rubber springs to hydraulic dampers);
    /// - fastener damping 60–400 kN·s/m (pad type, temperature, frequency);
    /// - CA mortar modulus 0.5–1.25 × (4–10 GPa, the high-modulus mortars of slab track);
    /// - one system in ten with a rigid wheelset, the limit the elastic model tends to with
    ///   stiff webs and the model many simulators use.
    pub fn draw(rng: &mut ChaCha8Rng) -> SystemFactors {
        let reference = RunParams::default();
        let box_kg = reference.vehicle.wheelset.axle_box_mass_kg;
        let radius_m = reference.vehicle.wheel_radius_m;
        let zhai_worn = ContactModel::ZhaiWorn.g_m_per_n23(radius_m) / reference.contact.model.g_m_per_n23(radius_m);
        let damping = reference.track.fastener_damping_ns_per_m;
        SystemFactors {
            axle_box_mass: rng.gen_range(60.0..=200.0) / box_kg,
            wheel_web_stiffness: log_uniform(rng, (0.35, 2.8)),
            contact_constant: rng.gen_range(0.8..=1.4) * zhai_worn,
            wheel_radius: rng.gen_range(0.85..=1.07),
            wheelset_mass: rng.gen_range(0.8..=1.35),
            suspension_stiffness: log_uniform(rng, (0.5, 2.0)),
            suspension_damping: log_uniform(rng, (0.25, 4.0)),
            fastener_damping: rng.gen_range(60e3..=400e3) / damping,
            mortar_modulus: rng.gen_range(0.5..=1.25),
            rigid_wheelset: rng.gen_bool(0.1),
        }
    }
}

/// The generator of case `index` of the set with this seed.
pub fn case_rng(seed: u64, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    rng
}

/// Draws case `index` of the set `seed`; `vary_system`: also draw [`SystemFactors`] (else
/// nominal). The system is drawn after everything else, so the other draws of a case are the
/// same either way.
pub fn draw(seed: u64, index: u64, vary_system: bool) -> Case {
    let mut rng = case_rng(seed, index);
    let class = CLASS_CYCLE[(index % CLASS_CYCLE.len() as u64) as usize];
    let mag = |rng: &mut ChaCha8Rng| rng.gen_range(HEIGHT_RANGE_MM.0..=HEIGHT_RANGE_MM.1);
    let left_first = rng.gen_bool(0.5);
    let (a, b) = (mag(&mut rng), mag(&mut rng));
    let (delta_mm, side) = match class {
        Class::Smooth => ([0.0, 0.0], DefectSide::None),
        Class::Convex => ([a, b], DefectSide::Both),
        Class::Concave => ([-a, -b], DefectSide::Both),
        Class::OneSidedConvex | Class::OneSidedConcave => {
            let s = if class == Class::OneSidedConvex { a } else { -a };
            if left_first { ([s, 0.0], DefectSide::Left) } else { ([0.0, s], DefectSide::Right) }
        }
        Class::Mixed => {
            if left_first { ([a, -b], DefectSide::Left) } else { ([-a, b], DefectSide::Right) }
        }
    };
    let lambda_m = [rng.gen_range(0.05..=0.3), rng.gen_range(0.05..=0.3)];
    let speed_kmh = log_uniform(&mut rng, SPEED_RANGE_KMH);
    let half_bay = 0.5 * SEAT_SPACING_M;
    let weld_position_m = rng.gen_range(-half_bay..=half_bay);
    let fastener_stiffness_n_per_m = log_uniform(&mut rng, FASTENER_STIFFNESS_RANGE_N_PER_M);
    let load_factor = rng.gen_range(LOAD_FACTOR_RANGE.0..=LOAD_FACTOR_RANGE.1);
    let clean = rng.gen_bool(CLEAN_SHARE);
    let roughness = (!clean).then(|| [Roughness::draw(&mut rng), Roughness::draw(&mut rng)]);
    let noise_rms = if clean { 0.0 } else { rng.gen_range(NOISE_RMS_RANGE_MPS2.0..=NOISE_RMS_RANGE_MPS2.1) };
    let sample_rate_hz = draw_sample_rate_hz(&mut rng);
    let noise_seed = rng.gen_range(0..u64::MAX);
    let channels = match rng.gen_bool(ONE_CHANNEL_SHARE) {
        false => Channels::Both,
        true if rng.gen_bool(0.5) => Channels::LeftOnly,
        true => Channels::RightOnly,
    };
    let clip = rng
        .gen_bool(CLIP_SHARE)
        .then(|| Clip { length_s: log_uniform(&mut rng, CLIP_RANGE_S), before: rng.gen_range(0.2..=0.6) });
    let system = if vary_system { SystemFactors::draw(&mut rng) } else { SystemFactors::NOMINAL };
    Case {
        index,
        class,
        side,
        delta_mm,
        lambda_m,
        speed_kmh,
        weld_position_m,
        fastener_stiffness_n_per_m,
        load_factor,
        roughness,
        noise_rms,
        sample_rate_hz,
        channels,
        clip,
        noise_seed,
        system,
    }
}

/// Range of the drawn fastener stiffness, N/m (log-uniform): the soft, highly elastic
/// fasteners of slab track (10–30 MN/m) to the stiff pads of ballasted conventional track
/// (150–200 MN/m).
pub const FASTENER_STIFFNESS_RANGE_N_PER_M: (f64, f64) = (10e6, 200e6);

/// Range of the factor on the reference sprung mass (8000 kg a wheelset): axle loads of about
/// 6.8 t (an empty high-speed trailer) to 17 t (conventional coaches and locomotives).
pub const LOAD_FACTOR_RANGE: (f64, f64) = (0.7, 2.0);

/// A number drawn uniformly in log over `(lo, hi)`.
fn log_uniform(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    rng.gen_range(lo.ln()..=hi.ln()).exp().clamp(lo, hi)
}

/// A case's sample rate, Hz: half the cases one of the common [`SAMPLE_RATES_HZ`], half drawn
/// log-uniformly over [`SAMPLE_RATE_RANGE_HZ`] and rounded to 1 Hz (a logger of any rate).
pub fn draw_sample_rate_hz(rng: &mut ChaCha8Rng) -> f64 {
    if rng.gen_bool(0.5) {
        SAMPLE_RATES_HZ[rng.gen_range(0..SAMPLE_RATES_HZ.len())]
    } else {
        log_uniform(rng, SAMPLE_RATE_RANGE_HZ).round()
    }
}

/// Sinusoids drawn per one-third-octave band of the roughness profile. Each has its own
/// wavelength, drawn uniformly in log over the band, so the profile's spectrum is continuous
/// over a set of records (a handful of fixed lines would give every record the same few
/// wavelengths, and a detector could learn to null them: a background no rail has). 30, as in
/// the detectability study behind the matched filters (data/synthetic/README.md).
pub const ROUGHNESS_LINES_PER_BAND: usize = 30;

/// One rail's background roughness: a random profile whose one-third-octave band levels are
/// those of the ISO 3095:2013 limit, per band [`ROUGHNESS_LINES_PER_BAND`] random-phase
/// sinusoids of equal amplitude at wavelengths drawn log-uniformly over the band
/// (centre·2^(−1/6) … centre·2^(1/6)), together of rms 1 µm·10^(L/20). The draw is of the rail,
/// not of a sampled stretch: [`Roughness::along`] samples it wherever the wheel rolls.
#[derive(Clone, Debug, PartialEq)]
pub struct Roughness {
    lines: Vec<Line>,
}

impl Roughness {
    pub fn draw(rng: &mut ChaCha8Rng) -> Roughness {
        Roughness { lines: iso3095_lines(rng) }
    }

    /// Heights, mm, at every [`ROUGHNESS_STEP_M`] from `start_m` (m in the draw's own
    /// positions: where the wheel starts) to at least `length_m` on, zero at `start_m` (the
    /// static start is on flat rail) and at full level from [`ROUGHNESS_TAPER_M`] on. Past the
    /// taper, a profile started earlier holds the same heights at the same positions.
    pub fn along(&self, start_m: f64, length_m: f64) -> Vec<f64> {
        let n = (length_m / ROUGHNESS_STEP_M).ceil() as usize + 1;
        let mut h = vec![0.0; n];
        for lines in self.lines.chunks(LINES_AT_ONCE) {
            add_sinusoids(&mut h, start_m, ROUGHNESS_STEP_M, lines);
        }
        for (i, hi) in h.iter_mut().enumerate() {
            *hi *= taper(i as f64 * ROUGHNESS_STEP_M);
        }
        h
    }
}

/// One sinusoid of a roughness draw.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Line {
    wavelength_m: f64,
    phase: f64,
    amp_mm: f64,
}

/// The sinusoids of one ISO 3095 roughness draw (see [`Roughness`]), band by band.
fn iso3095_lines(rng: &mut ChaCha8Rng) -> Vec<Line> {
    let mut lines = Vec::with_capacity(ISO3095_LIMIT.len() * ROUGHNESS_LINES_PER_BAND);
    for &(centre, level_db) in &ISO3095_LIMIT {
        let band_rms_mm = 1e-3 * 10f64.powf(level_db / 20.0);
        // K sinusoids of equal amplitude A: rms = A·sqrt(K/2).
        let amp_mm = band_rms_mm * (2.0 / ROUGHNESS_LINES_PER_BAND as f64).sqrt();
        for _ in 0..ROUGHNESS_LINES_PER_BAND {
            let wavelength_m = centre * 2f64.powf(rng.gen_range(-1.0..=1.0) / 6.0);
            let phase = rng.gen_range(0.0..std::f64::consts::TAU);
            lines.push(Line { wavelength_m, phase, amp_mm });
        }
    }
    lines
}

/// Raised-cosine weight at `d` m inside a profile's end: 0 at or beyond it, 1 from
/// [`ROUGHNESS_TAPER_M`] in.
fn taper(d: f64) -> f64 {
    if d <= 0.0 {
        0.0
    } else if d >= ROUGHNESS_TAPER_M {
        1.0
    } else {
        0.5 - 0.5 * (std::f64::consts::PI * d / ROUGHNESS_TAPER_M).cos()
    }
}

/// A whole run's roughness: one [`Roughness`] draw sampled from `start_m` (where the wheel
/// starts: the start of its run-up, m along the track) for `length_m` ([`Roughness::along`]).
pub fn iso3095_run_profile(rng: &mut ChaCha8Rng, start_m: f64, length_m: f64) -> Vec<f64> {
    Roughness::draw(rng).along(start_m, length_m)
}

/// Sinusoids a run's profile rotates together: their phasor recurrences are independent, so
/// the processor overlaps them instead of waiting on one (a long run's profile has 10⁶ steps).
const LINES_AT_ONCE: usize = 8;

/// Adds amp·sin(2πx/wavelength + phase) of up to [`LINES_AT_ONCE`] lines to `h`, sampled at
/// x = x0 + i·step (m), by rotating a phasor per line one step at a time: no sine per sample,
/// and exact to rounding (an error of order 10⁻¹⁶ a step: still 10⁻¹⁰ of the amplitude after
/// a run's 10⁶).
fn add_sinusoids(h: &mut [f64], x0_m: f64, step_m: f64, lines: &[Line]) {
    let k = lines.len().min(LINES_AT_ONCE);
    let (mut s, mut c, mut ss, mut sc, mut a) = ([0.0; LINES_AT_ONCE], [0.0; LINES_AT_ONCE], [0.0; LINES_AT_ONCE], [1.0; LINES_AT_ONCE], [0.0; LINES_AT_ONCE]);
    for (j, l) in lines.iter().take(k).enumerate() {
        (ss[j], sc[j]) = (std::f64::consts::TAU * step_m / l.wavelength_m).sin_cos();
        (s[j], c[j]) = (std::f64::consts::TAU * x0_m / l.wavelength_m + l.phase).sin_cos();
        a[j] = l.amp_mm;
    }
    for hi in h.iter_mut() {
        let mut sum = 0.0;
        for j in 0..LINES_AT_ONCE {
            sum += a[j] * s[j];
            (s[j], c[j]) = (s[j] * sc[j] + c[j] * ss[j], c[j] * sc[j] - s[j] * ss[j]);
        }
        *hi += sum;
    }
}

/// Adds white Gaussian noise of `rms` to a signal (Box–Muller on ChaCha8).
pub fn add_noise(x: &mut [f64], rms: f64, rng: &mut ChaCha8Rng) {
    for v in x {
        let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
        let u2: f64 = rng.gen_range(0.0..1.0);
        *v += rms * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn case_depends_only_on_seed_and_index() {
        assert_eq!(draw(7, 123, true), draw(7, 123, true));
        assert_ne!(draw(7, 123, true), draw(8, 123, true));
        assert_ne!(draw(7, 123, true).speed_kmh, draw(7, 124, true).speed_kmh);
    }

    #[test]
    fn the_system_is_drawn_last_and_only_when_asked() {
        for i in 0..50 {
            let (fixed, varied) = (draw(5, i, false), draw(5, i, true));
            assert_eq!(fixed.system, SystemFactors::NOMINAL);
            assert_ne!(varied.system, SystemFactors::NOMINAL);
            assert_eq!(Case { system: SystemFactors::NOMINAL, ..varied }, fixed, "the other draws are the same");
            let f = varied.system;
            let reference = RunParams::default();
            let box_kg = f.axle_box_mass * reference.vehicle.wheelset.axle_box_mass_kg;
            let damping = f.fastener_damping * reference.track.fastener_damping_ns_per_m;
            let radius_m = reference.vehicle.wheel_radius_m;
            let g = f.contact_constant * reference.contact.model.g_m_per_n23(radius_m) / ContactModel::ZhaiWorn.g_m_per_n23(radius_m);
            assert!((60.0 - 1e-9..=200.0 + 1e-9).contains(&box_kg) && (60e3 - 1e-6..=400e3 + 1e-6).contains(&damping), "{box_kg} kg, {damping} N·s/m");
            assert!((0.8 - 1e-12..=1.4 + 1e-12).contains(&g), "{g} × Zhai's worn-type G");
            assert!((0.35..=2.8).contains(&f.wheel_web_stiffness) && (0.85..=1.07).contains(&f.wheel_radius));
            assert!((0.25..=4.0).contains(&f.suspension_damping) && (0.5..=1.25).contains(&f.mortar_modulus));
        }
        let rigid = (0..500).filter(|&i| draw(5, i, true).system.rigid_wheelset).count();
        assert!((25..=80).contains(&rigid), "{rigid} rigid wheelsets in 500");
    }

    /// What users record: clean and rough records, one channel or two, clips and whole runs,
    /// 60–450 km/h, 2–52 kHz with the common rates among them; each in about its share.
    #[test]
    fn cases_cover_what_users_record() {
        let cases: Vec<Case> = (0..2000).map(|i| draw(2, i, true)).collect();
        let share = |f: &dyn Fn(&Case) -> bool| cases.iter().filter(|c| f(c)).count() as f64 / cases.len() as f64;
        let near = |got: f64, want: f64| (got - want).abs() < 0.04;
        assert!(near(share(&|c| c.roughness.is_none()), CLEAN_SHARE));
        for c in &cases {
            assert_eq!(c.roughness.is_none(), c.noise_rms == 0.0, "a clean case has neither roughness nor noise");
            assert!((SPEED_RANGE_KMH.0..=SPEED_RANGE_KMH.1).contains(&c.speed_kmh));
            assert!((SAMPLE_RATE_RANGE_HZ.0..=SAMPLE_RATE_RANGE_HZ.1).contains(&c.sample_rate_hz));
            if let Some(clip) = c.clip {
                assert!((CLIP_RANGE_S.0..=CLIP_RANGE_S.1).contains(&clip.length_s) && (0.2..=0.6).contains(&clip.before));
            }
        }
        assert!(near(share(&|c| c.channels != Channels::Both), ONE_CHANNEL_SHARE));
        assert!(share(&|c| c.channels == Channels::LeftOnly) > 0.05 && share(&|c| c.channels == Channels::RightOnly) > 0.05);
        assert!(near(share(&|c| c.clip.is_some()), CLIP_SHARE));
        assert!(share(&|c| c.clip.is_some_and(|k| k.length_s < 0.01)) > 0.03, "clips down to 5 ms");
        // Log-uniform speeds: as many cases below 164 km/h (the range's geometric middle) as above.
        assert!(near(share(&|c| c.speed_kmh < (SPEED_RANGE_KMH.0 * SPEED_RANGE_KMH.1).sqrt()), 0.5));
        assert!(share(&|c| c.speed_kmh < 100.0) > 0.15);
        for rate in [2_000.0, 5_000.0, 10_000.0, 25_600.0, 51_200.0] {
            assert!(share(&|c| c.sample_rate_hz == rate) > 0.03, "{rate} Hz");
        }
        assert!(share(&|c| c.sample_rate_hz < 4_000.0) > 0.1);
        assert!(share(&|c| !SAMPLE_RATES_HZ.contains(&c.sample_rate_hz)) > 0.4);
    }

    #[test]
    fn a_clip_holds_its_weld_centre() {
        let clip = Clip { length_s: 0.015, before: 0.4 };
        let (a, b) = clip.span_s(0.1);
        assert!((a - 0.094).abs() < 1e-12 && (b - 0.109).abs() < 1e-12);
    }

    #[test]
    fn classes_cycle_and_ranges_hold() {
        for i in 0..600u64 {
            let c = draw(1, i, true);
            assert_eq!(c.class, CLASS_CYCLE[(i % 6) as usize]);
            assert!((60.0..=450.0).contains(&c.speed_kmh));
            assert!(c.weld_position_m.abs() <= 0.325);
            for s in 0..2 {
                let d = c.delta_mm[s].abs();
                assert!(d == 0.0 || (HEIGHT_RANGE_MM.0..=HEIGHT_RANGE_MM.1).contains(&d));
                assert!((0.05..=0.3).contains(&c.lambda_m[s]));
            }
            let sides = c.delta_mm.map(|d| d.signum() as i32 * (d != 0.0) as i32);
            let expect = match c.class {
                Class::Smooth => vec![[0, 0]],
                Class::Convex => vec![[1, 1]],
                Class::Concave => vec![[-1, -1]],
                Class::OneSidedConvex => vec![[1, 0], [0, 1]],
                Class::OneSidedConcave => vec![[-1, 0], [0, -1]],
                Class::Mixed => vec![[1, -1], [-1, 1]],
            };
            assert!(expect.contains(&sides), "{c:?}");
        }
    }

    /// A draw over a training record's stretch, 1.8 m before the weld to 1.3 m after:
    /// positions (m from the weld) and heights (mm).
    fn clip_profile(rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>) {
        let h = Roughness::draw(rng).along(-1.8, 3.1);
        ((0..h.len()).map(|i| -1.8 + i as f64 * ROUGHNESS_STEP_M).collect(), h)
    }

    #[test]
    fn roughness_has_the_iso_rms() {
        let mut rng = case_rng(3, 0);
        let (x, h) = clip_profile(&mut rng);
        assert_eq!(x.len(), 1551);
        assert_eq!(h[0], 0.0);
        // Full level past the taper.
        let mid: Vec<f64> = x.iter().zip(&h).filter(|(x, _)| (-1.4..=0.9).contains(*x)).map(|(_, h)| *h).collect();
        let rms = (mid.iter().map(|v| v * v).sum::<f64>() / mid.len() as f64).sqrt();
        let expect = ISO3095_LIMIT.iter().map(|(_, l)| (1e-3 * 10f64.powf(l / 20.0)).powi(2)).sum::<f64>().sqrt();
        assert!((rms / expect - 1.0).abs() < 0.25, "{rms} vs {expect}");
    }

    #[test]
    fn roughness_spectrum_is_continuous_over_records() {
        // Mean periodogram of 40 profiles across the 0.02 m band, where a 2.3 m stretch
        // resolves ~27 wavenumbers: fixed lines would leave deep gaps between them (power
        // ratios of 1e-2), drawn wavelengths fill the band.
        let (lo, hi) = (1.0 / (0.02 * 2f64.powf(1.0 / 6.0)), 1.0 / (0.02 * 2f64.powf(-1.0 / 6.0)));
        let probes: Vec<f64> = (0..25).map(|i| lo + (hi - lo) * (0.1 + 0.8 * i as f64 / 24.0)).collect();
        let mut power = vec![0.0; probes.len()];
        for i in 0..40 {
            let (x, h) = clip_profile(&mut case_rng(11, i));
            for (p, &k) in power.iter_mut().zip(&probes) {
                let (mut re, mut im) = (0.0, 0.0);
                for (&xi, &hi) in x.iter().zip(&h).filter(|(x, _)| (-1.4..=0.9).contains(*x)) {
                    let (s, c) = (std::f64::consts::TAU * k * xi).sin_cos();
                    (re, im) = (re + hi * c, im + hi * s);
                }
                *p += re * re + im * im;
            }
        }
        let (min, max) = power.iter().fold((f64::MAX, 0f64), |(a, b), &p| (a.min(p), b.max(p)));
        assert!(min / max > 0.2, "{power:?}");
    }

    #[test]
    fn run_roughness_has_the_iso_rms_and_starts_flat() {
        let h = iso3095_run_profile(&mut case_rng(3, 0), 0.0, 50.0);
        assert_eq!(h.len(), 25_001);
        assert_eq!(h[0], 0.0);
        let full = &h[(ROUGHNESS_TAPER_M / ROUGHNESS_STEP_M) as usize + 1..];
        let rms = (full.iter().map(|v| v * v).sum::<f64>() / full.len() as f64).sqrt();
        let expect = ISO3095_LIMIT.iter().map(|(_, l)| (1e-3 * 10f64.powf(l / 20.0)).powi(2)).sum::<f64>().sqrt();
        assert!((rms / expect - 1.0).abs() < 0.25, "{rms} vs {expect}");
    }

    /// A run-up reaches back along the same rail: past the taper, a profile started 2 m
    /// earlier has the same heights at the same positions.
    #[test]
    fn a_run_profile_started_earlier_is_the_same_rail() {
        let here = iso3095_run_profile(&mut case_rng(3, 0), 0.0, 50.0);
        let earlier = iso3095_run_profile(&mut case_rng(3, 0), -2.0, 52.0);
        let shift = (2.0 / ROUGHNESS_STEP_M).round() as usize;
        let first_full = (ROUGHNESS_TAPER_M / ROUGHNESS_STEP_M) as usize + 1;
        for i in first_full..here.len() {
            assert!((here[i] - earlier[i + shift]).abs() < 1e-9, "{i}: {} vs {}", here[i], earlier[i + shift]);
        }
        // Within the taper they differ: there the later profile is still rising from zero.
        let taper_gap = (0..first_full).map(|i| (here[i] - earlier[i + shift]).abs()).fold(0.0, f64::max);
        assert!(taper_gap > 1e-4, "{taper_gap}");
    }

    #[test]
    fn lines_rotated_together_are_the_sines() {
        let lines: Vec<Line> = (0..5).map(|j| Line { wavelength_m: 0.011 + 0.07 * j as f64, phase: 0.3 * j as f64, amp_mm: 1e-3 * (j + 1) as f64 }).collect();
        let mut h = vec![0.0; 20_000];
        add_sinusoids(&mut h, 0.0, ROUGHNESS_STEP_M, &lines);
        for (i, v) in h.iter().enumerate() {
            let x = i as f64 * ROUGHNESS_STEP_M;
            let want: f64 = lines.iter().map(|l| l.amp_mm * (std::f64::consts::TAU * x / l.wavelength_m + l.phase).sin()).sum();
            assert!((v - want).abs() < 1e-12, "{i}");
        }
    }

    #[test]
    fn noise_has_its_rms() {
        let mut x = vec![0.0; 100_000];
        add_noise(&mut x, 2.0, &mut case_rng(1, 1));
        let rms = (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
        assert!((rms - 2.0).abs() < 0.03, "{rms}");
    }
}
