//! The time column: increasing, uniform, at a sample rate and length the pipeline handles.

use crate::error::{Location, RecordError};
use crate::limits::{
    MAX_ACCEPTED_SAMPLE_RATE_HZ, MAX_STEP_RATIO, MIN_ACCEPTED_SAMPLE_RATE_HZ, MIN_DURATION_S,
    MIN_SAMPLES, STEP_TOLERANCE,
};

/// Checks, in this order: time strictly increasing; at least [`MIN_SAMPLES`] samples; no step
/// above [`MAX_STEP_RATIO`] × the median step (a gap); every step within [`STEP_TOLERANCE`] ×
/// mean step + `resolution_s` of the mean step (uniform); sample rate in the accepted range; span at
/// least [`MIN_DURATION_S`]. `at(i)` locates sample `i`; `name` names the whole input.
pub(crate) fn check_timebase(
    time_s: &[f64],
    resolution_s: f64,
    at: impl Fn(usize) -> Location,
    name: &str,
) -> Result<(), RecordError> {
    check_increasing(time_s, &at)?;
    let n = time_s.len();
    let span_s = match (time_s.first(), time_s.last()) {
        (Some(first), Some(last)) => last - first,
        _ => 0.0,
    };
    if n < MIN_SAMPLES.max(2) {
        return check_length(n, span_s, name);
    }
    check_gaps(time_s, &at)?;
    // Without gaps the mean step is the nominal one, also when the steps take two values
    // (0.503 / 0.504 ms), where the median would sit at one of them.
    let mean_s = span_s / (n - 1) as f64;
    check_uniform(time_s, mean_s, resolution_s, &at)?;
    check_rate(mean_s, resolution_s / (n - 1) as f64, name)?;
    check_length(n, span_s, name)
}

/// At least [`MIN_SAMPLES`] samples spanning [`MIN_DURATION_S`] (`n` samples over `span_s`,
/// first to last): a record read whole, and a stream at its end.
pub(crate) fn check_length(n: usize, span_s: f64, name: &str) -> Result<(), RecordError> {
    // Within rounding of the times' subtraction: 129 samples at 25.6 kHz span 5 ms exactly,
    // which 0.02609375 − 0.02109375 makes 4.9999999999999975 ms.
    if n < MIN_SAMPLES.max(2) || !(span_s >= MIN_DURATION_S * (1.0 - 1e-9)) {
        return Err(RecordError::TooShort {
            at: Location::file(name),
            samples: n,
            duration_s: span_s,
            min_samples: MIN_SAMPLES,
            min_duration_s: MIN_DURATION_S,
        });
    }
    Ok(())
}

/// Every time after the one before it.
fn check_increasing(time_s: &[f64], at: &impl Fn(usize) -> Location) -> Result<(), RecordError> {
    for i in 1..time_s.len() {
        let (previous_s, t) = (time_s[i - 1], time_s[i]);
        if t < previous_s {
            return Err(RecordError::TimeBackwards {
                at: at(i),
                time_s: t,
                previous_s,
            });
        }
        if t == previous_s {
            return Err(RecordError::TimeRepeats {
                at: at(i),
                time_s: t,
            });
        }
    }
    Ok(())
}

/// No step above [`MAX_STEP_RATIO`] × the median step (at least two samples).
fn check_gaps(time_s: &[f64], at: &impl Fn(usize) -> Location) -> Result<(), RecordError> {
    let mut steps: Vec<f64> = time_s.windows(2).map(|w| w[1] - w[0]).collect();
    let mid = steps.len() / 2;
    let median_s = *steps.select_nth_unstable_by(mid, f64::total_cmp).1;
    for i in 1..time_s.len() {
        let step_s = time_s[i] - time_s[i - 1];
        if step_s.is_nan() || step_s > MAX_STEP_RATIO * median_s {
            return Err(RecordError::TimeGap {
                at: at(i),
                step_s,
                median_s,
            });
        }
    }
    Ok(())
}

/// Every step within [`STEP_TOLERANCE`] × `mean_s` + `resolution_s` of the mean step.
fn check_uniform(time_s: &[f64], mean_s: f64, resolution_s: f64, at: &impl Fn(usize) -> Location) -> Result<(), RecordError> {
    let tolerance_s = STEP_TOLERANCE * mean_s + resolution_s;
    for i in 1..time_s.len() {
        let step_s = time_s[i] - time_s[i - 1];
        if (step_s - mean_s).abs() > tolerance_s {
            return Err(RecordError::TimeJitter {
                at: at(i),
                step_s,
                mean_s,
                tolerance_s,
            });
        }
    }
    Ok(())
}

/// The sample rate of a mean step `mean_s`, known to ± `step_uncertainty_s`, in the accepted
/// range. The rate comes from printed times: the span is known to ± the time resolution (each
/// end to half of it), so the mean step to ± resolution / (n − 1). A rate that reaches the
/// range within that is in it: a nominal 52.5 kHz written to 10 ns must read back.
pub(crate) fn check_rate(mean_s: f64, step_uncertainty_s: f64, name: &str) -> Result<(), RecordError> {
    let fastest_hz = 1.0 / (mean_s - step_uncertainty_s).max(f64::MIN_POSITIVE);
    let slowest_hz = 1.0 / (mean_s + step_uncertainty_s);
    if fastest_hz < MIN_ACCEPTED_SAMPLE_RATE_HZ || slowest_hz > MAX_ACCEPTED_SAMPLE_RATE_HZ {
        return Err(RecordError::SampleRate {
            at: Location::file(name),
            rate_hz: 1.0 / mean_s,
            min_hz: MIN_ACCEPTED_SAMPLE_RATE_HZ,
            max_hz: MAX_ACCEPTED_SAMPLE_RATE_HZ,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(t: &[f64], resolution_s: f64) -> Result<(), RecordError> {
        check_timebase(t, resolution_s, |i| Location::line("t", i), "t")
    }

    fn uniform(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|i| i as f64 * dt).collect()
    }

    #[test]
    fn accepts_uniform_and_small_jitter() {
        check(&uniform(100, 1.0 / 2000.0), 0.0).unwrap();
        // 1 % alternating jitter passes; the median is the nominal step.
        let t: Vec<f64> = (0..100)
            .map(|i| i as f64 * 5e-4 + if i % 2 == 1 { 5e-6 } else { 0.0 })
            .collect();
        check(&t, 0.0).unwrap();
    }

    #[test]
    fn rejects_gap_and_jitter() {
        let mut t = uniform(100, 5e-4);
        for v in &mut t[50..] {
            *v += 5e-4; // one missing sample: step 2x
        }
        assert!(matches!(
            check(&t, 0.0),
            Err(RecordError::TimeGap {
                at: Location { line: Some(50), .. },
                ..
            })
        ));
        let mut t = uniform(100, 5e-4);
        for v in &mut t[50..] {
            *v += 5e-5; // one step 10 % long
        }
        assert!(matches!(
            check(&t, 0.0),
            Err(RecordError::TimeJitter { .. })
        ));
        // ... unless the time column is printed so coarsely that 10 % is one digit.
        check(&t, 5e-5).unwrap();
    }

    #[test]
    fn rate_limits_are_inclusive_of_the_tolerance() {
        check(&uniform(200, 1.0 / 1901.0), 0.0).unwrap();
        check(&uniform(2000, 1.0 / 52_400.0), 0.0).unwrap();
        assert!(matches!(
            check(&uniform(200, 1.0 / 1899.0), 0.0),
            Err(RecordError::SampleRate { .. })
        ));
        assert!(matches!(
            check(&uniform(2000, 1.0 / 52_600.0), 0.0),
            Err(RecordError::SampleRate { .. })
        ));
    }

    #[test]
    fn rate_limits_hold_for_times_rounded_to_their_printed_resolution() {
        // 52.5 kHz and 1900 Hz exactly, times printed with 8 decimals as a written record is.
        let printed = |n: usize, rate: f64| -> Vec<f64> {
            (0..n).map(|i| (i as f64 / rate * 1e8).round() / 1e8).collect()
        };
        for n in [1448, 2000, 10_001] {
            check(&printed(n, 52_500.0), 1e-8).unwrap();
            check(&printed(n, 1900.0), 1e-8).unwrap();
        }
        // Beyond the rounding they are still refused.
        assert!(matches!(
            check(&printed(2000, 52_510.0), 1e-8),
            Err(RecordError::SampleRate { .. })
        ));
    }

    #[test]
    fn too_short_by_count_or_span() {
        assert!(matches!(
            check(&uniform(15, 5e-4), 0.0),
            Err(RecordError::TooShort { .. })
        ));
        check(&uniform(16, 5e-4), 0.0).unwrap();
        // 50 kHz: 64 samples are 1.26 ms, too short; 252 are 5.02 ms.
        assert!(matches!(
            check(&uniform(64, 2e-5), 0.0),
            Err(RecordError::TooShort { .. })
        ));
        check(&uniform(252, 2e-5), 0.0).unwrap();
        assert!(matches!(check(&[], 0.0), Err(RecordError::TooShort { .. })));
        // Exactly 5 ms, as a clip cut from a record prints it (25.6 kHz, 8 decimals): its
        // times' difference rounds below 5 ms.
        let clip: Vec<f64> = (0..129).map(|i| 0.02109375 + i as f64 / 25_600.0).map(|t| (t * 1e8_f64).round() / 1e8).collect();
        assert!(clip[128] - clip[0] < 0.005);
        check(&clip, 1e-8).unwrap();
        assert!(matches!(check(&clip[..128], 1e-8), Err(RecordError::TooShort { .. })));
    }
}
