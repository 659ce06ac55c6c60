//! The rules a record must meet, as numbers other crates can quote.

/// Lowest nominal sample rate, Hz.
pub const MIN_SAMPLE_RATE_HZ: f64 = 2000.0;
/// Highest nominal sample rate, Hz.
pub const MAX_SAMPLE_RATE_HZ: f64 = 50_000.0;
/// Relative slack on the sample-rate range: rates from 1900 Hz to 52.5 kHz are accepted
/// (the field recordings run at about 1988 Hz and 2092 Hz).
pub const SAMPLE_RATE_TOLERANCE: f64 = 0.05;
/// Lowest accepted sample rate, Hz.
pub const MIN_ACCEPTED_SAMPLE_RATE_HZ: f64 = MIN_SAMPLE_RATE_HZ * (1.0 - SAMPLE_RATE_TOLERANCE);
/// Highest accepted sample rate, Hz.
pub const MAX_ACCEPTED_SAMPLE_RATE_HZ: f64 = MAX_SAMPLE_RATE_HZ * (1.0 + SAMPLE_RATE_TOLERANCE);

/// A record needs at least this many samples: the fewest over which the detector's noise
/// floor (a median and a median absolute deviation of the envelope) and a spectrum mean
/// anything ...
pub const MIN_SAMPLES: usize = 16;
/// ... and at least this time span, s (first to last sample), to hold an impact: a triggered
/// logger's clip around it, the contact force's rise (under 1 ms) and two periods of the axle
/// boxes' 400–800 Hz ringing. At 2 kHz the sample count decides (8 ms), at 50 kHz the span
/// (251 samples).
pub const MIN_DURATION_S: f64 = 0.005;

/// A step longer than this times the median step is a gap (missing samples).
pub const MAX_STEP_RATIO: f64 = 1.5;
/// Each step may differ from the mean step by this fraction of it, plus one unit of the
/// time column's printed resolution (a file that prints 6 decimals may wobble by 1 µs). The
/// field recordings wobble by 0.2% (0.503–0.504 ms).
pub const STEP_TOLERANCE: f64 = 0.02;

/// A `speed_kmh` column may spread this fraction around its mean.
pub const SPEED_TOLERANCE: f64 = 0.05;

/// Static vertical load of one wheel a record's `wheel_load_kn` may state, kN: from 5 kN (a
/// 1 t axle: a track trolley) to 250 kN (a 51 t axle, above the 40 t axles of the heaviest
/// heavy-haul lines, 196 kN a wheel). Outside it the value is a typing or unit slip, not a
/// vehicle.
pub const WHEEL_LOAD_RANGE_KN: (f64, f64) = (5.0, 250.0);

/// Default size limit of a record file, bytes (512 MiB).
pub const DEFAULT_MAX_BYTES: u64 = 512 * 1024 * 1024;

/// Largest axle-box acceleration magnitude a record may hold, g (of 9.80665 m/s²).
/// Axle-box accelerometers measure up to a few hundred g, shock types up to about 2000 g,
/// and the impacts at welds and squats they record reach tens to hundreds of g: a sample
/// above 5000 g is past any such sensor's measuring range, a corrupt value and not a
/// measurement. Checked after the units are converted, on the magnitude.
pub const MAX_ABA_G: f64 = 5000.0;
/// [`MAX_ABA_G`] in m/s² (49,033 m/s²).
pub const MAX_ABA_MPS2: f64 = MAX_ABA_G * crate::units::STANDARD_GRAVITY;

/// Largest wheel–rail contact force magnitude a record may hold, kN (5 MN). Static wheel
/// loads are 50–200 kN (10 to 40 t axles, heavy haul included) and impacts at welds and
/// wheel flats reach a few times that, under 1 MN; 5 MN is 25 times the heaviest static
/// wheel load, a mean pressure above 25 GPa on a 1–2 cm² contact patch (tens of times the
/// rail steel's yield stress). A larger value is corrupt.
pub const MAX_FORCE_KN: f64 = 5000.0;

/// Highest train speed accepted, km/h: above the rail speed record (574.8 km/h, TGV V150,
/// 2007), so no train has run faster. A speed must also be above 0.
pub const MAX_SPEED_KMH: f64 = 600.0;
