//! Where a model's errors are: accuracy by weld severity (the weld's slope |δ|/λ, which sets
//! the impact), by the impact's strength over the record's noise floor, by speed and by
//! sensor noise; and the goal metrics restricted to welds above a detectability threshold.

use std::fmt::Write as _;

use crate::features::feature_names;
use crate::label::Class;
use crate::model::{CvReport, Prediction, Sample, score};

/// What a held-out record was made with, beyond its labels (NaN where unknown).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordInfo {
    pub speed_kmh: f64,
    /// Sensor noise added, m/s² rms (the record's `label.noise_rms_mps2`).
    pub noise_rms: f64,
    pub sample_rate_hz: f64,
    /// ABA channels the record has (1 or 2).
    pub channels: usize,
    /// A triggered clip's length, s (its `label.clip_s`); NaN for a whole pass.
    pub clip_s: f64,
    /// The record was made with a rigid wheelset (its `label.rigid_wheelset`; false if unknown).
    pub rigid_wheelset: bool,
}

/// The weakest defective side's slope |δ|/λ, mm/m (the weld a class needs to see); None for a
/// smooth record.
pub fn severity_mm_per_m(s: &Sample) -> Option<f64> {
    (0..2)
        .filter(|&k| s.delta_mm[k] != 0.0 && s.lambda_m[k] > 0.0)
        .map(|k| s.delta_mm[k].abs() / s.lambda_m[k])
        .min_by(f64::total_cmp)
}

/// The weakest defective side's height |δ|, mm; None for a smooth record.
fn min_height_mm(s: &Sample) -> Option<f64> {
    s.delta_mm.iter().filter(|d| **d != 0.0).map(|d| d.abs()).min_by(f64::total_cmp)
}

/// Default detectability threshold on the weakest side's slope, mm/m.
pub const DETECTABLE_SLOPE_MM_PER_M: f64 = 1.0;

struct Tally {
    n: usize,
    right: usize,
    called_smooth: usize,
    other_wrong: usize,
    /// Squared relative δ errors summed, and their count, over the defective sides of
    /// |δ| ≥ 0.1 mm of the records whose class and side are right (as the set's δ RMS).
    delta_err2: f64,
    delta_sides: usize,
}

fn tally<'a>(rows: impl Iterator<Item = (&'a Sample, &'a Prediction)>) -> Tally {
    let mut t = Tally { n: 0, right: 0, called_smooth: 0, other_wrong: 0, delta_err2: 0.0, delta_sides: 0 };
    for (s, p) in rows {
        t.n += 1;
        if s.label == p.label {
            t.right += 1;
            for e in crate::model::delta_errors2(s, p) {
                t.delta_err2 += e;
                t.delta_sides += 1;
            }
        } else if p.label.class == Class::Smooth {
            t.called_smooth += 1;
        } else {
            t.other_wrong += 1;
        }
    }
    t
}

/// `n` of `d` in per cent with `decimals` decimals; `-` when `d` is 0.
fn share(n: usize, d: usize, decimals: usize) -> String {
    if d == 0 { "-".to_string() } else { format!("{:.*} %", decimals, 100.0 * n as f64 / d as f64) }
}

/// One bin's row: its records, the shares of them and the δ RMS of the right ones; `-` for a
/// share of an empty bin (and for smooth records called smooth, which is right, and their δ).
fn line(out: &mut String, name: &str, t: &Tally, smooth_row: bool) {
    let pct = |k: usize| share(k, t.n, 1);
    let called_smooth = if smooth_row { "-".to_string() } else { pct(t.called_smooth) };
    let delta = if t.delta_sides == 0 { "-".to_string() } else { format!("{:.1} %", 100.0 * (t.delta_err2 / t.delta_sides as f64).sqrt()) };
    let _ = writeln!(out, "  {name:>22} {:>5} {:>10} {:>12} {:>10} {:>10}", t.n, pct(t.right), called_smooth, pct(t.other_wrong), delta);
}

type Row<'a> = (&'a Sample, &'a Prediction, &'a RecordInfo);

/// A bin's two rows, its smooth records and its defective ones.
fn smooth_and_defective(out: &mut String, name: &str, rows: &[Row], inside: impl Fn(&Row) -> bool) {
    let of = |smooth: bool| tally(rows.iter().filter(|r| inside(r) && (r.0.label.class == Class::Smooth) == smooth).map(|r| (r.0, r.1)));
    line(out, &format!("{name} smooth"), &of(true), true);
    line(out, &format!("{name} defective"), &of(false), false);
}

fn header(out: &mut String, title: &str) {
    let _ = writeln!(out, "{title}");
    let _ = writeln!(out, "  {:>22} {:>5} {:>10} {:>12} {:>10} {:>10}", "bin", "n", "right", "called smooth", "other wrong", "δ RMS");
}

/// Index of a feature by name.
fn feature(name: &str) -> usize {
    feature_names().iter().position(|n| n == name).expect("feature in schema")
}

/// The breakdown as text: rows = bins, columns = records, right (class and side), defective
/// records called smooth (missed), other wrong labels (for smooth rows: false alarms), and the
/// δ RMS relative error where the class and side are right (sides of |δ| ≥ 0.1 mm).
pub fn breakdown(truth: &[Sample], preds: &[Prediction], info: &[RecordInfo]) -> String {
    let truth: Vec<Sample> = truth.iter().map(Sample::as_recorded).collect();
    let mut out = String::new();
    let rows: Vec<Row> =
        truth.iter().zip(preds).zip(info).map(|((s, p), i)| (s, p, i)).collect();
    // Severity.
    header(&mut out, "by the weakest defective side's slope |δ|/λ (mm/m):");
    line(&mut out, "smooth", &tally(rows.iter().filter(|r| severity_mm_per_m(r.0).is_none()).map(|r| (r.0, r.1))), true);
    let edges = [0.0, 0.5, 1.0, 2.0, 4.0, f64::INFINITY];
    for w in edges.windows(2) {
        let t = tally(
            rows.iter()
                .filter(|r| severity_mm_per_m(r.0).is_some_and(|v| v >= w[0] && v < w[1]))
                .map(|r| (r.0, r.1)),
        );
        line(&mut out, &format!("{}–{}", w[0], w[1]), &t, false);
    }
    // Height alone: against roughness of a few µm per band at the weld's own wavelengths, a
    // low weld hides whatever its length.
    header(&mut out, "by the weakest defective side's height |δ| (mm):");
    let edges = [0.05, 0.1, 0.2, 0.3, 0.5 + 1e-9];
    for w in edges.windows(2) {
        let t = tally(
            rows.iter()
                .filter(|r| min_height_mm(r.0).is_some_and(|v| v >= w[0] && v < w[1]))
                .map(|r| (r.0, r.1)),
        );
        line(&mut out, &format!("{:.2}–{:.2}", w[0], w[1]), &t, false);
    }
    // Impact strength over the floor (the detector's score: envelope peak / envelope median).
    let si = feature("log10_score");
    header(&mut out, "defective records by impact score (envelope peak / record median; the detector needs ≥ 6 and 12 MAD):");
    let edges = [0.0, 3.0, 6.0, 12.0, 30.0, 100.0, f64::INFINITY];
    for w in edges.windows(2) {
        let t = tally(
            rows.iter()
                .filter(|r| r.0.label.class != Class::Smooth)
                .filter(|r| {
                    let v = 10f64.powf(r.0.values[si]);
                    v >= w[0] && v < w[1]
                })
                .map(|r| (r.0, r.1)),
        );
        line(&mut out, &format!("{}–{}", w[0], w[1]), &t, false);
    }
    // Speed, sample rate and noise, smooth and defective apart: the bands of the training
    // sets' draws (docs/training-sets.md), conventional to high-speed lines, the recording
    // systems' 2 kHz to 51.2 kHz, and clean records (no noise) apart.
    type Bands = (&'static str, fn(&RecordInfo) -> f64, &'static [f64]);
    let bands: [Bands; 3] = [
        ("by speed (km/h):", |i| i.speed_kmh, &[60.0, 100.0, 160.0, 225.0, 290.0, 355.0, 450.01]),
        ("by sample rate (Hz):", |i| i.sample_rate_hz, &[1900.0, 4000.0, 8000.0, 16000.0, 32000.0, 52500.01]),
        ("by sensor noise (m/s² rms):", |i| i.noise_rms, &[0.0, 0.01, 1.625, 2.75, 3.875, 5.01]),
    ];
    for (title, get, edges) in bands {
        header(&mut out, title);
        for w in edges.windows(2) {
            smooth_and_defective(&mut out, &format!("{:.1}–{:.1}", w[0], w[1] - 0.01), &rows, |r| (w[0]..w[1]).contains(&get(r.2)));
        }
    }
    // Triggered clips by length: the draws' 5–40 ms, log-uniform.
    header(&mut out, "triggered clips by length (ms):");
    for w in [5.0, 10.0, 20.0, 40.01].windows(2) {
        smooth_and_defective(&mut out, &format!("{:.0}–{:.0}", w[0], w[1]), &rows, |r| (w[0]..w[1]).contains(&(1e3 * r.2.clip_s)));
    }
    // What the record is: one channel or two (a one-channel record is scored on the rail it
    // has), a triggered clip or a whole pass, an elastic or a rigid wheelset.
    type Kinds = (&'static str, fn(&RecordInfo) -> bool, [&'static str; 2]);
    let kinds: [Kinds; 3] = [
        ("by channels:", |i| i.channels == 1, ["two channels", "one channel"]),
        ("by record:", |i| i.clip_s.is_finite(), ["whole pass", "triggered clip"]),
        ("by wheelset:", |i| i.rigid_wheelset, ["elastic", "rigid"]),
    ];
    for (title, is, names) in kinds {
        header(&mut out, title);
        for (value, name) in [false, true].into_iter().zip(names) {
            smooth_and_defective(&mut out, name, &rows, |r| is(r.2) == value);
        }
    }
    out
}

/// The goal metrics over smooth records and the defective records whose every defective side
/// has a slope of at least `min_slope` mm/m.
pub fn score_above(truth: &[Sample], preds: &[Prediction], min_slope: f64) -> (CvReport, usize) {
    // The slope of what the record shows; `score` folds the samples it is given itself.
    let keep: Vec<usize> = (0..truth.len()).filter(|&i| severity_mm_per_m(&truth[i].as_recorded()).is_none_or(|v| v >= min_slope)).collect();
    let t: Vec<Sample> = keep.iter().map(|&i| truth[i].clone()).collect();
    let p: Vec<Prediction> = keep.iter().map(|&i| preds[i].clone()).collect();
    (score(&t, &p), keep.len())
}

/// How the sign check does on a labelled set (`verdict::SIGN_CONFIDENCE`): over every rail a
/// defective prediction names (the label the record can show), how many the check leaves
/// not assessable, and how many have the wrong sign (against the truth as recorded, a smooth
/// rail counting as wrong) of all and of those it lets through.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SignCheck {
    pub rails: usize,
    pub uncertain: usize,
    pub wrong: usize,
    pub wrong_relied_on: usize,
}

/// The [`SignCheck`] of predictions against their truth.
pub fn sign_check(truth: &[Sample], preds: &[Prediction]) -> SignCheck {
    let mut c = SignCheck::default();
    for (s, p) in truth.iter().zip(preds) {
        let true_signs = s.recorded_label().signs();
        for k in 0..2 {
            let Some(q) = p.sign_probability(k) else { continue };
            let wrong = true_signs[k] != p.label.signs()[k];
            let uncertain = q < crate::verdict::SIGN_CONFIDENCE;
            c.rails += 1;
            c.uncertain += usize::from(uncertain);
            c.wrong += usize::from(wrong);
            c.wrong_relied_on += usize::from(wrong && !uncertain);
        }
    }
    c
}

impl SignCheck {
    /// The check's lines of a report.
    pub fn text(&self) -> String {
        let pct = |n: usize, d: usize| share(n, d, 2);
        let relied = self.rails - self.uncertain;
        format!(
            "sign check (a rail's sign relied on where the model gives it ≥ {}):\n  rails named defective: {}; sign uncertain (not assessable): {} ({})\n  wrong sign: {} of all ({}), {} of those relied on ({})\n",
            crate::verdict::SIGN_CONFIDENCE,
            self.rails,
            self.uncertain,
            pct(self.uncertain, self.rails),
            self.wrong,
            pct(self.wrong, self.rails),
            self.wrong_relied_on,
            pct(self.wrong_relied_on, relied),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::label::{DefectSide, Label};

    /// The sign check counts each named rail once, a wrong sign (or a smooth rail named) as
    /// wrong, and what it lets through apart.
    #[test]
    fn the_sign_check_counts_rails_flagged_and_wrong() {
        let all = Label::all();
        let at = |l: Label| all.iter().position(|x| *x == l).unwrap();
        let convex = Label { class: Class::Convex, side: DefectSide::Both };
        let left = Label { class: Class::OneSidedConvex, side: DefectSide::Left };
        let values = vec![1.0; feature_names().len()];
        let sample = |label: Label, d: [f64; 2]| Sample { values: values.clone(), label, delta_mm: d, lambda_m: [0.1; 2] };
        let pred = |label: Label, q: &[(Label, f64)]| {
            let mut probabilities = vec![0.0; all.len()];
            q.iter().for_each(|(l, p)| probabilities[at(*l)] = *p);
            Prediction { label, probabilities, delta_mm: [0.0; 2], lambda_m: [f64::NAN; 2] }
        };
        // A sure convex pair that is one; a convex pair, unsure, that is a left weld only (its
        // right rail is wrong and flagged); a sure convex pair that is a left weld only (its
        // right rail wrong and relied on).
        let truth = [sample(convex, [0.3, 0.3]), sample(left, [0.3, 0.0]), sample(left, [0.3, 0.0])];
        let preds = [pred(convex, &[(convex, 1.0)]), pred(convex, &[(convex, 0.6), (left, 0.4)]), pred(convex, &[(convex, 0.99), (left, 0.01)])];
        let c = sign_check(&truth, &preds);
        assert_eq!(c, SignCheck { rails: 6, uncertain: 1, wrong: 2, wrong_relied_on: 1 });
        assert!(c.text().contains("wrong sign: 2 of all (33.33 %), 1 of those relied on (20.00 %)"), "{}", c.text());
    }

    /// A bin without records shows `-`, not `NaN %`; a full one its shares.
    #[test]
    fn empty_bins_show_a_dash() {
        let mut values = vec![0.0; feature_names().len()];
        values[feature("log10_score")] = 0.5;
        let smooth = Label { class: Class::Smooth, side: DefectSide::None };
        let convex = Label { class: Class::Convex, side: DefectSide::Both };
        let truth = vec![
            Sample { values: values.clone(), label: smooth, delta_mm: [0.0; 2], lambda_m: [0.1; 2] },
            Sample { values, label: convex, delta_mm: [0.3; 2], lambda_m: [0.1; 2] },
        ];
        let predicted = |label, d| Prediction { label, probabilities: vec![0.0; 9], delta_mm: [d; 2], lambda_m: [0.1; 2] };
        let preds = vec![predicted(smooth, 0.0), predicted(smooth, 0.0)];
        let info = vec![RecordInfo { speed_kmh: 200.0, sample_rate_hz: 25_600.0, noise_rms: 1.0, channels: 2, clip_s: f64::NAN, rigid_wheelset: false }; 2];
        let text = breakdown(&truth, &preds, &info);
        assert!(!text.contains("NaN"), "{text}");
        let row = |name: &str| text.lines().find(|l| l.trim_start().starts_with(name)).unwrap_or_else(|| panic!("{name} in {text}")).to_string();
        assert_eq!(row("30–100").split_whitespace().collect::<Vec<_>>(), ["30–100", "0", "-", "-", "-", "-"]);
        // The convex record (slope 3 mm/m) called smooth; the smooth one right.
        assert_eq!(row("2–4").split_whitespace().collect::<Vec<_>>(), ["2–4", "1", "0.0", "%", "100.0", "%", "0.0", "%", "-"]);
        assert_eq!(row("smooth").split_whitespace().collect::<Vec<_>>(), ["smooth", "1", "100.0", "%", "-", "0.0", "%", "-"]);
        // Called convex, right, δ 0.36 and 0.24 mm against 0.3: 20 % RMS over its two sides.
        let preds = vec![predicted(smooth, 0.0), Prediction { delta_mm: [0.36, 0.24], ..predicted(convex, 0.0) }];
        let text = breakdown(&truth, &preds, &info);
        let row = |name: &str| text.lines().find(|l| l.trim_start().starts_with(name)).unwrap().to_string();
        assert_eq!(row("2–4").split_whitespace().collect::<Vec<_>>(), ["2–4", "1", "100.0", "%", "0.0", "%", "0.0", "%", "20.0", "%"]);
    }
}
