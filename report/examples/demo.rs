//! Renders sample reports from synthetic data (and from a field record, if one is given):
//!
//! ```text
//! cargo run -p weldcheck-report --example demo -- /tmp/report_demo [field_record.csv]
//! ```
//!
//! Writes `record.png` (simulated record with forces), `record_one_side.png` (right rail only,
//! no forces), `record_notes.png` (a rail with force but no ABA), `calibration.png`,
//! `calibration_minimal.png` (no optional parts), and `field.png` from the CSV if given (a weldcheck record with
//! `time_s`, `aba_left`, `aba_right` and optionally `position_km` columns).

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use weldcheck_assess::calibration::MasterLine;
use weldcheck_assess::fit::LineFit;
use weldcheck_assess::powerlaw::Law;
use weldcheck_assess::study::{FORCE_LIMIT_KN, REFERENCE_LAW};
use weldcheck_solver::params::SEAT_SPACING_M;
use weldcheck_report::{
    CalibrationReport, Caption, ComparisonFit, CriticalSpeedCurve, MasterLinePanel, PointSet,
    PredictionBand, RecordReport, render_calibration_report, render_record_report,
};

/// A small deterministic noise source (xorshift64*, then Box–Muller), so the demo needs no crate.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn gauss(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// A damped sinusoid starting at `t0`.
fn burst(t: f64, t0: f64, amplitude: f64, f: f64, decay_s: f64) -> f64 {
    if t < t0 {
        0.0
    } else {
        amplitude * (-(t - t0) / decay_s).exp() * (2.0 * PI * f * (t - t0)).sin()
    }
}

/// A one-second, two-rail simulated-looking record at 25.6 kHz, 300 km/h, a convex weld on the
/// left rail at 0.5 s.
pub fn synthetic_record() -> RecordReport {
    let fs = 25_600.0;
    let n = 25_600;
    let speed_ms = 300.0 / 3.6;
    let mut noise = Noise(0x5eed_1234_abcd_0001);
    let time: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let sleeper_hz = speed_ms / SEAT_SPACING_M;
    let mut aba_l = Vec::with_capacity(n);
    let mut aba_r = Vec::with_capacity(n);
    let mut f_l = Vec::with_capacity(n);
    let mut f_r = Vec::with_capacity(n);
    for &t in &time {
        let base = 4.0 * (2.0 * PI * sleeper_hz * t).sin();
        aba_l.push(
            base + 3.0 * noise.gauss()
                + burst(t, 0.5, 260.0, 600.0, 0.006)
                + burst(t, 0.5, 90.0, 1500.0, 0.003)
                + burst(t, 0.5, 40.0, 100.0, 0.02),
        );
        aba_r.push(
            base + 3.0 * noise.gauss()
                + burst(t, 0.5, 70.0, 600.0, 0.005)
                + burst(t, 0.5, 20.0, 150.0, 0.02),
        );
        let static_kn = 68.7;
        f_l.push(
            static_kn
                + 0.8 * (2.0 * PI * sleeper_hz * t).sin()
                + burst(t, 0.5, 120.0, 600.0, 0.004).max(-60.0)
                + 1.5 * noise.gauss(),
        );
        f_r.push(
            static_kn
                + 0.8 * (2.0 * PI * sleeper_hz * t).sin()
                + burst(t, 0.5, 30.0, 600.0, 0.004)
                + 1.5 * noise.gauss(),
        );
    }
    RecordReport {
        position_m: Some(time.iter().map(|t| 1000.0 + speed_ms * t).collect()),
        aba_left_ms2: Some(aba_l),
        aba_right_ms2: Some(aba_r),
        force_left_kn: Some(f_l),
        force_right_kn: Some(f_r),
        windows_s: vec![(0.49, 0.53)],
        aba_limit_ms2: Some(180.0),
        caption: Caption {
            title: "Simulated record: convex weld on the left rail, 300 km/h".into(),
            class: Some("one-sided convex".into()),
            side: Some("left".into()),
            confidence: Some(0.91),
            max_force_kn: Some(188.0),
            allowable_speed_kmh: Some(262.0),
            lines: vec![
                "Weld at km 1.042 (0.5 s). δ ≈ 0.25 mm, λ = 0.1 m. Master line: ABA 243 m/s² → 188 kN (95 % band 176–200 kN).".into(),
                "Recommendation: restrict speed to 262 km/h or grind the weld.".into(),
            ],
        },
        ..RecordReport::new(fs, time, "")
    }
}

/// A synthetic master line and critical-speed sweep.
pub fn synthetic_calibration() -> CalibrationReport {
    let mut noise = Noise(42);
    let speeds = [200.0, 250.0, 300.0, 350.0, 400.0];
    let heights = [0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5];
    // The sweep's points scatter about F = 62 kN + 0.52 kN/(m/s²)·ABA.
    let (intercept_kn, slope_kn_per_ms2) = (62.0, 0.52);
    let mut up = PointSet::default();
    let mut down = PointSet::default();
    for &v in &speeds {
        for &d in &heights {
            let aba = 40.0 + 900.0 * d * (v / 300.0f64).powf(1.6) + 8.0 * noise.gauss();
            let force = intercept_kn + slope_kn_per_ms2 * aba + 6.0 * noise.gauss();
            up.aba_ms2.push(aba);
            up.force_kn.push(force);
            up.speed_kmh.push(v);
            down.aba_ms2.push(aba * 0.9 + 20.0 + 15.0 * noise.gauss());
            down.force_kn.push(force);
            down.speed_kmh.push(v);
        }
    }
    let master_line = |p: &PointSet| {
        let f = LineFit::fit(&p.aba_ms2, &p.force_kn).expect("the synthetic sweep has a line");
        MasterLine::from_fit(&f, FORCE_LIMIT_KN, 0.95)
    };
    let (fit, fit_down) = (master_line(&up), master_line(&down));
    let (lo, hi) = (0.0, 600.0);
    let band_x: Vec<f64> = (0..=60).map(|i| lo + (hi - lo) * i as f64 / 60.0).collect();
    let band: Vec<(f64, f64)> = band_x.iter().map(|x| fit.line().prediction_interval(*x, 0.95)).collect();
    let reference = REFERENCE_LAW;
    let fitted = Law {
        a: 2.15,
        b: 1.95,
        ..reference
    };
    let points: Vec<(f64, f64)> = [0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5]
        .iter()
        .map(|&d| (d, fitted.speed_kmh(d) * (1.0 + 0.04 * noise.gauss())))
        .collect();
    CalibrationReport {
        title: "Calibration: master line and critical-speed law (synthetic sweep)".into(),
        lines: vec![
            "Solver sweep: convex welds on both rails, λ = 0.1 m, 5 speeds × 7 heights. R² = 0.97."
                .into(),
        ],
        master_line: MasterLinePanel {
            upward: up,
            fit,
            band: Some(PredictionBand {
                aba_ms2: band_x,
                lower_kn: band.iter().map(|b| b.0).collect(),
                upper_kn: band.iter().map(|b| b.1).collect(),
            }),
            force_limit_kn: FORCE_LIMIT_KN,
            downward: Some(ComparisonFit {
                points: down,
                fit: fit_down,
            }),
            this_record: Some((243.0, 188.0)),
            class_lines: vec![],
            spread: vec![],
        },
        critical_speed: CriticalSpeedCurve {
            points_mm_kmh: points,
            fit: fitted,
            reference,
            this_record: Some((0.25, 262.0)),
        },
    }
}

/// Reads a weldcheck record CSV just far enough for the demo (no quoting, `#` metadata lines).
fn read_field(path: &Path) -> Result<RecordReport, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .ok_or("no header")?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (it, il, ir, ip) = (
        col("time_s").ok_or("no time_s")?,
        col("aba_left"),
        col("aba_right"),
        col("position_km"),
    );
    let (mut t, mut l, mut r, mut p) = (vec![], vec![], vec![], vec![]);
    for line in lines {
        let f: Vec<f64> = line
            .split(',')
            .map(|v| v.trim().parse().unwrap_or(f64::NAN))
            .collect();
        t.push(f[it]);
        if let Some(i) = il {
            l.push(f[i]);
        }
        if let Some(i) = ir {
            r.push(f[i]);
        }
        if let Some(i) = ip {
            p.push(f[i] * 1000.0);
        }
    }
    let fs = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(RecordReport {
        position_m: ip.map(|_| p),
        aba_left_ms2: il.map(|_| l),
        aba_right_ms2: ir.map(|_| r),
        caption: Caption {
            title: format!("Field record {name}"),
            lines: vec![format!(
                "Sample rate {fs:.0} Hz, no weld labels. Frequency axes run to 3 kHz: above Nyquist there is no data."
            )],
            ..Caption::default()
        },
        ..RecordReport::new(fs, t, "")
    })
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = PathBuf::from(
        args.first()
            .map(String::as_str)
            .unwrap_or("/tmp/report_demo"),
    );
    std::fs::create_dir_all(&dir).expect("create output folder");

    let record = synthetic_record();
    let started = std::time::Instant::now();
    render_record_report(&dir.join("record.png"), &record).expect("record report");
    eprintln!(
        "record.png in {:.0} ms",
        started.elapsed().as_secs_f64() * 1e3
    );

    let one_side = RecordReport {
        aba_left_ms2: None,
        force_left_kn: None,
        force_right_kn: None,
        position_m: None,
        windows_s: vec![(0.49, 0.53), (0.8, 0.82)],
        caption: Caption::new("Right rail only, no forces, against time"),
        ..record
    };
    render_record_report(&dir.join("record_one_side.png"), &one_side).expect("one-sided report");

    let notes = RecordReport {
        aba_right_ms2: None,
        caption: Caption::new("Force on both rails, ABA on the left only"),
        ..synthetic_record()
    };
    render_record_report(&dir.join("record_notes.png"), &notes).expect("notes report");

    let calibration = synthetic_calibration();
    render_calibration_report(&dir.join("calibration.png"), &calibration)
        .expect("calibration report");
    let mut minimal = calibration;
    minimal.master_line.band = None;
    minimal.master_line.downward = None;
    minimal.master_line.fit.aba_limit_ms2 = f64::NAN; // as a line that never reaches the limit
    minimal.master_line.this_record = None;
    minimal.critical_speed.points_mm_kmh.clear();
    minimal.critical_speed.this_record = None;
    minimal.lines.clear();
    render_calibration_report(&dir.join("calibration_minimal.png"), &minimal)
        .expect("minimal calibration");

    if let Some(field) = args.get(1) {
        match read_field(Path::new(field)) {
            Ok(r) => render_record_report(&dir.join("field.png"), &r).expect("field report"),
            Err(e) => eprintln!("{e}"),
        }
    }
    eprintln!("wrote reports to {}", dir.display());
}
