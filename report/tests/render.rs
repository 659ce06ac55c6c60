//! End-to-end tests: render reports to PNG files, decode them, and check size, panel content,
//! text, marks and errors.

use std::f64::consts::PI;
use std::fs;
use std::path::Path;

use image::RgbImage;
use weldcheck_assess::calibration::MasterLine;
use weldcheck_assess::fit::LineFit;
use weldcheck_assess::powerlaw::Law;
use weldcheck_assess::relation::ClassMasterLine;
use weldcheck_assess::study::{FORCE_LIMIT_KN, REFERENCE_LAW};
use weldcheck_record::Side;
use weldcheck_report::{
    CalibrationReport, Caption, ComparisonFit, CriticalSpeedCurve, MasterLinePanel, PanelKind,
    PointSet, PredictionBand, RecordReport, Rect, ReportError, render_calibration_report,
    render_record_report,
};

mod common;
use common::{decode, scratch};

/// Pixels in `rect` that are not (near) white.
fn inked(img: &RgbImage, rect: Rect) -> usize {
    count(img, rect, |p| p.iter().any(|c| *c < 235))
}

fn count(img: &RgbImage, rect: Rect, pred: impl Fn([u8; 3]) -> bool) -> usize {
    let mut n = 0;
    for y in rect.y..rect.bottom().min(img.height()) {
        for x in rect.x..rect.right().min(img.width()) {
            if pred(img.get_pixel(x, y).0) {
                n += 1;
            }
        }
    }
    n
}

fn only_file_is(dir: &Path, name: &str) {
    let names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        vec![name.to_string()],
        "temporary files left behind?"
    );
}

/// Damped 600 Hz burst at 0.5 s on noise-like background, both rails, with forces.
fn record(fs_hz: f64, seconds: f64, with_force: bool) -> RecordReport {
    let n = (fs_hz * seconds) as usize;
    let time: Vec<f64> = (0..n).map(|i| i as f64 / fs_hz).collect();
    let burst = |t: f64, a: f64| {
        if t < 0.5 {
            0.0
        } else {
            a * (-(t - 0.5) / 0.005).exp() * (2.0 * PI * 600.0 * (t - 0.5)).sin()
        }
    };
    let hiss = |i: usize| (((i * 7919 + 13) % 1009) as f64 / 1009.0 - 0.5) * 4.0;
    let left: Vec<f64> = time
        .iter()
        .enumerate()
        .map(|(i, t)| hiss(i) + burst(*t, 250.0))
        .collect();
    let right: Vec<f64> = time
        .iter()
        .enumerate()
        .map(|(i, t)| hiss(i + 5) + burst(*t, 60.0))
        .collect();
    let force = |a: f64| {
        time.iter()
            .map(|t| 70.0 + burst(*t, a))
            .collect::<Vec<f64>>()
    };
    RecordReport {
        aba_left_ms2: Some(left),
        aba_right_ms2: Some(right),
        force_left_kn: with_force.then(|| force(120.0)),
        force_right_kn: with_force.then(|| force(30.0)),
        windows_s: vec![(0.49, 0.53)],
        aba_limit_ms2: Some(180.0),
        caption: Caption {
            title: "Test record".into(),
            class: Some("convex".into()),
            confidence: Some(0.8),
            max_force_kn: Some(190.0),
            lines: vec!["free text line".into()],
            ..Caption::default()
        },
        ..RecordReport::new(fs_hz, time, "unused")
    }
}

/// The master line fitted to `p` at the study's force limit.
fn master_line(p: &PointSet) -> MasterLine {
    MasterLine::from_fit(&LineFit::fit(&p.aba_ms2, &p.force_kn).unwrap(), FORCE_LIMIT_KN, 0.95)
}

fn calibration() -> CalibrationReport {
    // Points ±5 kN about F = 60 kN + 0.5 kN/(m/s²)·ABA: the ABA limit near 220 m/s².
    let aba: Vec<f64> = (0..20).map(|i| 50.0 + 25.0 * i as f64).collect();
    let up = PointSet {
        force_kn: aba
            .iter()
            .enumerate()
            .map(|(i, a)| 60.0 + 0.5 * a + if i % 2 == 0 { 5.0 } else { -5.0 })
            .collect(),
        speed_kmh: (0..20).map(|i| 200.0 + 50.0 * (i % 4) as f64).collect(),
        aba_ms2: aba.clone(),
    };
    let down = PointSet {
        aba_ms2: aba.iter().map(|a| a * 0.8).collect(),
        ..up.clone()
    };
    let fit = master_line(&up);
    let line = fit.line();
    let band_x: Vec<f64> = (0..=10).map(|i| 60.0 * i as f64).collect();
    CalibrationReport {
        title: "Calibration".into(),
        lines: vec!["fit quality R² = 0.98".into()],
        master_line: MasterLinePanel {
            downward: Some(ComparisonFit {
                fit: master_line(&down),
                points: down,
            }),
            upward: up,
            fit,
            band: Some(PredictionBand {
                lower_kn: band_x.iter().map(|x| line.predict(*x) - 10.0).collect(),
                upper_kn: band_x.iter().map(|x| line.predict(*x) + 10.0).collect(),
                aba_ms2: band_x,
            }),
            force_limit_kn: FORCE_LIMIT_KN,
            this_record: Some((240.0, 180.0)),
            class_lines: vec![],
            spread: vec![],
        },
        critical_speed: CriticalSpeedCurve {
            points_mm_kmh: [0.1, 0.2, 0.3, 0.5]
                .iter()
                .map(|d| (*d, REFERENCE_LAW.speed_kmh(*d) * 1.05))
                .collect(),
            fit: Law {
                a: 2.2,
                ..REFERENCE_LAW
            },
            reference: REFERENCE_LAW,
            this_record: Some((0.25, 280.0)),
        },
    }
}

#[test]
fn record_report_with_forces_has_every_panel_drawn() {
    let tmp = scratch("full");
    let dir = tmp.path();
    let path = dir.join("record.png");
    let data = record(25_600.0, 1.0, true);
    render_record_report(&path, &data).unwrap();
    only_file_is(&dir, "record.png");

    let layout = data.layout();
    let img = decode(&path);
    assert_eq!(img.dimensions(), (layout.width, layout.height));
    assert_eq!(layout.width, 1600);
    assert_eq!(layout.panels.len(), 8);
    for panel in &layout.panels {
        let area = (panel.rect.width * panel.rect.height) as usize;
        let ink = inked(&img, panel.rect);
        assert!(
            ink > area / 50,
            "{:?} {:?}: only {ink} inked pixels",
            panel.kind,
            panel.side
        );
    }
    // The data itself is drawn, in the rail's colour, not just the axes.
    for side in Side::BOTH {
        let colour = match side {
            Side::Left => [0, 90, 181],
            Side::Right => [200, 70, 0],
        };
        for kind in [PanelKind::Aba, PanelKind::Force, PanelKind::Spectrum] {
            let rect = layout.panel(kind, Some(side)).unwrap().rect;
            let n = count(&img, rect, |p| p == colour);
            assert!(n > 300, "{kind:?} {side:?}: {n} trace pixels");
        }
    }
    // The spectrogram is mostly colour map.
    let sg = layout
        .panel(PanelKind::Spectrogram, Some(Side::Left))
        .unwrap()
        .rect;
    assert!(inked(&img, sg) > (sg.width * sg.height) as usize / 3);
    // The force limit is drawn in red on the force panels.
    let red = |p: [u8; 3]| p[0] > 150 && p[1] < 60 && p[2] < 60;
    for side in Side::BOTH {
        let force = layout.panel(PanelKind::Force, Some(side)).unwrap().rect;
        assert!(
            count(&img, force, red) > 200,
            "no limit line on the {side:?} force panel"
        );
    }
    // 25.6 kHz: Nyquist is far above the 3 kHz axis, so no greyed-out band.
    let spectrum = layout
        .panel(PanelKind::Spectrum, Some(Side::Left))
        .unwrap()
        .rect;
    // (A few such pixels occur in anti-aliased text.)
    assert!(count(&img, spectrum, |p| p == [225, 225, 225]) < 1000);
}

#[test]
fn caption_text_renders_with_the_embedded_font() {
    let tmp = scratch("font");
    let dir = tmp.path();
    let path = dir.join("r.png");
    let data = record(2_000.0, 1.0, false);
    render_record_report(&path, &data).unwrap();
    let img = decode(&path);
    let caption = data.layout().caption;
    // Title band: only text is drawn there.
    let title_band = Rect {
        height: 40,
        ..caption
    };
    let dark = count(&img, title_band, |p| p.iter().all(|c| *c < 100));
    assert!(dark > 500, "title text missing: {dark} dark pixels");
    // Anti-aliased glyph edges give grey levels, as rasterised text does.
    let grey = count(&img, title_band, |p| {
        p[0] > 100 && p[0] < 200 && p[0] == p[1] && p[1] == p[2]
    });
    assert!(grey > 50, "no anti-aliasing: is this text?");
    // Every caption line (facts and the free line) has ink.
    for line in 0..2 {
        let band = Rect {
            y: caption.y + 46 + 28 * line,
            height: 28,
            ..caption
        };
        assert!(inked(&img, band) > 200, "caption line {line} is blank");
    }
    // Blank caption area to the far right of a short line stays white.
    let right_of_text = Rect {
        x: caption.right() - 300,
        y: caption.y + 46 + 28,
        width: 290,
        height: 28,
    };
    assert_eq!(inked(&img, right_of_text), 0);
}

#[test]
fn record_without_forces_drops_the_force_row() {
    let tmp = scratch("noforce");
    let dir = tmp.path();
    let path = dir.join("r.png");
    let data = record(25_600.0, 0.8, false);
    let with = record(25_600.0, 0.8, true).layout();
    let layout = data.layout();
    assert!(layout.panel(PanelKind::Force, Some(Side::Left)).is_none());
    assert_eq!(layout.panels.len(), 6);
    assert!(layout.height < with.height);
    render_record_report(&path, &data).unwrap();
    let img = decode(&path);
    assert_eq!(img.dimensions(), (layout.width, layout.height));
    for panel in &layout.panels {
        assert!(inked(&img, panel.rect) > 1000, "{:?} empty", panel.kind);
    }
}

#[test]
fn one_sided_record_at_2_khz_spans_the_page_and_marks_nyquist() {
    let tmp = scratch("oneside");
    let dir = tmp.path();
    let path = dir.join("r.png");
    let mut data = record(2_000.0, 1.0, false);
    data.aba_left_ms2 = None;
    data.position_m = Some(data.time_s.iter().map(|t| 500.0 - 20.0 * t).collect()); // running backwards
    let layout = data.layout();
    assert_eq!(data.sides(), vec![Side::Right]);
    assert_eq!(layout.panels.len(), 3);
    assert!(layout.panels.iter().all(|p| p.rect.width == 1560));
    render_record_report(&path, &data).unwrap();
    let img = decode(&path);
    // Nyquist (1 kHz) lies inside the 3 kHz axis: the band above it is greyed.
    let spectrum = layout
        .panel(PanelKind::Spectrum, Some(Side::Right))
        .unwrap()
        .rect;
    let grey = count(&img, spectrum, |p| p == [225, 225, 225]);
    assert!(grey > 20_000, "{grey} grey pixels");
    for panel in &layout.panels {
        assert!(inked(&img, panel.rect) > 1000);
    }
}

#[test]
fn force_on_a_side_without_aba_gets_notes_not_a_crash() {
    let tmp = scratch("notes");
    let dir = tmp.path();
    let path = dir.join("r.png");
    let mut data = record(5_000.0, 1.0, true);
    data.aba_right_ms2 = None;
    render_record_report(&path, &data).unwrap();
    let layout = data.layout();
    assert_eq!(layout.panels.len(), 8);
    let img = decode(&path);
    for panel in &layout.panels {
        assert!(
            inked(&img, panel.rect) > 300,
            "{:?} {:?} empty",
            panel.kind,
            panel.side
        );
    }
}

#[test]
fn calibration_report_draws_both_panels() {
    let tmp = scratch("cal");
    let dir = tmp.path();
    let path = dir.join("cal.png");
    let data = calibration();
    render_calibration_report(&path, &data).unwrap();
    only_file_is(&dir, "cal.png");
    let layout = data.layout();
    let img = decode(&path);
    assert_eq!(img.dimensions(), (layout.width, layout.height));
    for kind in [PanelKind::MasterLine, PanelKind::CriticalSpeed] {
        let rect = layout.panel(kind, None).unwrap().rect;
        assert!(
            inked(&img, rect) > (rect.width * rect.height) as usize / 40,
            "{kind:?} empty"
        );
    }
    // Limit lines are red on the master line.
    let master = layout.panel(PanelKind::MasterLine, None).unwrap().rect;
    assert!(count(&img, master, |p| p[0] > 150 && p[1] < 60 && p[2] < 60) > 500);
}

/// A class line `F = f0 + k·ABA` in `band`, its runs covering `range` m/s².
fn class_line(class: &str, band: (f64, f64), f0: f64, k: f64, range: (f64, f64)) -> ClassMasterLine {
    ClassMasterLine { class: class.into(), speed_band_kmh: band, intercept_kn: f0, slope_kn_per_ms2: k, r2: 0.95, residual_sd_kn: 3.0, aba_range_ms2: range, n: 8 }
}

#[test]
fn class_lines_get_a_table_above_the_charts() {
    let tmp = scratch("caltable");
    let dir = tmp.path();
    let path = dir.join("cal.png");
    let mut data = calibration();
    let without = data.layout();
    assert!(without.panel(PanelKind::ClassTable, None).is_none());
    data.master_line.class_lines = vec![
        class_line("convex", (60.0, 160.0), 50.0, 0.4, (20.0, 500.0)),
        class_line("convex", (160.0, 300.0), 40.0, 0.5, (20.0, 600.0)),
        // Runs end at 200 m/s² (110 kN): this cell has no limit ABA.
        class_line("concave", (60.0, 160.0), 50.0, 0.3, (10.0, 200.0)),
        class_line("concave", (160.0, 300.0), 45.0, 0.35, (10.0, 450.0)),
    ];
    render_calibration_report(&path, &data).unwrap();
    let layout = data.layout();
    let img = decode(&path);
    assert_eq!(img.dimensions(), (layout.width, layout.height));
    let table = layout.panel(PanelKind::ClassTable, None).unwrap().rect;
    let master = layout.panel(PanelKind::MasterLine, None).unwrap().rect;
    assert!(table.y > layout.caption.bottom() && table.bottom() < master.y, "{table:?} {master:?}");
    assert!(layout.height > without.height);
    assert!(inked(&img, table) > (table.width * table.height) as usize / 50);
    // The limit column of each of the two bands is tinted over its header and two rows.
    let tint = count(&img, table, |p| p == [252, 236, 236]);
    assert!(tint > 2 * 100 * 3 * 20, "{tint} tinted pixels");
    // Each row's swatch is its class's chart colour.
    for c in 1..=2 {
        let colour = weldcheck_report::colormap::category(c);
        let swatch = count(&img, Rect { width: 40, ..table }, |p| p == [colour.0, colour.1, colour.2]);
        assert!(swatch >= 60, "class {c}: {swatch} swatch pixels");
    }
}

#[test]
fn class_line_with_a_backwards_aba_range_is_refused() {
    let path = Path::new("/tmp/never-written-caltable.png");
    let mut data = calibration();
    data.master_line.class_lines = vec![class_line("convex", (60.0, 160.0), 50.0, 0.4, (500.0, 20.0))];
    let e = render_calibration_report(path, &data).unwrap_err().to_string();
    assert!(e.contains("master_line.class_lines[0].aba_range_ms2") && !e.contains('\n'), "{e}");
    assert!(!path.exists());
}

#[test]
fn calibration_without_optional_parts_still_draws() {
    let tmp = scratch("calmin");
    let dir = tmp.path();
    let path = dir.join("cal.png");
    let mut data = calibration();
    data.master_line.band = None;
    data.master_line.downward = None;
    // A line that never reaches the force limit has no ABA limit.
    data.master_line.fit.aba_limit_ms2 = f64::NAN;
    data.master_line.this_record = None;
    data.critical_speed.points_mm_kmh.clear();
    data.critical_speed.this_record = None;
    data.lines.clear();
    render_calibration_report(&path, &data).unwrap();
    let img = decode(&path);
    let rect = data
        .layout()
        .panel(PanelKind::CriticalSpeed, None)
        .unwrap()
        .rect;
    assert!(inked(&img, rect) > 5000);
}

#[test]
fn nan_is_an_error_naming_path_field_and_index() {
    let tmp = scratch("nan");
    let dir = tmp.path();
    let path = dir.join("r.png");
    let mut data = record(2_000.0, 1.0, true);
    data.force_right_kn.as_mut().unwrap()[123] = f64::NAN;
    let err = render_record_report(&path, &data).unwrap_err();
    assert!(
        matches!(err, ReportError::NonFinite { index: 123, .. }),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("r.png") && msg.contains("force_right_kn[123]") && msg.contains("NaN"),
        "{msg}"
    );
    assert!(!msg.contains('\n'));
    assert!(!path.exists());

    let mut cal = calibration();
    cal.master_line.upward.force_kn[3] = f64::INFINITY;
    let err = render_calibration_report(&path, &cal).unwrap_err();
    assert!(
        err.to_string()
            .contains("master_line.upward.force_kn[3] is inf"),
        "{err}"
    );
}

#[test]
fn empty_and_mismatched_inputs_are_errors() {
    let path = Path::new("/tmp/never-written.png");
    let empty = RecordReport::new(1000.0, vec![], "empty");
    assert!(matches!(
        render_record_report(path, &empty),
        Err(ReportError::Empty { .. })
    ));

    let no_channels = RecordReport::new(1000.0, vec![0.0, 0.001, 0.002], "none");
    let err = render_record_report(path, &no_channels).unwrap_err();
    assert!(matches!(err, ReportError::Empty { .. }), "{err:?}");

    let mut short = record(2_000.0, 1.0, false);
    short.aba_left_ms2.as_mut().unwrap().pop();
    let err = render_record_report(path, &short).unwrap_err();
    assert!(
        matches!(
            err,
            ReportError::LengthMismatch {
                len: 1999,
                expected: 2000,
                ..
            }
        ),
        "{err:?}"
    );

    let mut window = record(2_000.0, 1.0, false);
    window.windows_s = vec![(0.6, 0.5)];
    assert!(matches!(
        render_record_report(path, &window),
        Err(ReportError::Invalid { .. })
    ));
    window.windows_s = vec![(3.0, 4.0)];
    let err = render_record_report(path, &window).unwrap_err();
    assert!(err.to_string().contains("outside the record"), "{err}");

    let mut backwards = record(2_000.0, 1.0, false);
    backwards.time_s.swap(10, 11);
    assert!(matches!(
        render_record_report(path, &backwards),
        Err(ReportError::Invalid { .. })
    ));

    let mut cal = calibration();
    cal.master_line.upward = PointSet::default();
    assert!(matches!(
        render_calibration_report(path, &cal),
        Err(ReportError::Empty { .. })
    ));
    assert!(!path.exists());
}

#[test]
fn unwritable_path_is_a_write_error_and_leaves_nothing() {
    let tmp = scratch("unwritable");
    let dir = tmp.path();
    let path = dir.join("no-such-folder").join("r.png");
    let err = render_record_report(&path, &record(2_000.0, 1.0, false)).unwrap_err();
    assert!(matches!(err, ReportError::Write { .. }), "{err:?}");
    assert!(
        err.to_string()
            .starts_with(&format!("{}: cannot write", path.display())),
        "{err}"
    );
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn rerender_replaces_the_file_whole() {
    let tmp = scratch("replace");
    let dir = tmp.path();
    let path = dir.join("r.png");
    fs::write(&path, b"not a png").unwrap();
    render_record_report(&path, &record(2_000.0, 1.0, false)).unwrap();
    assert_eq!(decode(&path).width(), 1600);
    only_file_is(&dir, "r.png");
}
