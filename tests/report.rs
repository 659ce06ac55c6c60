//! `--png` on `detect`, `assess` and `calibrate`: the pictures are whole PNGs of the page size,
//! every panel has drawn content, folders get one picture per record, and a picture that cannot
//! be written is one line and exit 2 with nothing left behind.

use std::path::Path;

use image::RgbImage;
use weldcheck_assess::shipped_calibration;
use weldcheck_report::{
    CalibrationReport, CriticalSpeedCurve, MasterLinePanel, PageLayout, Panel, PanelKind, PointSet, RecordReport,
    Rect,
};

use crate::util::{path_str, repo_root, scratch, weldcheck};

const EXAMPLE: &str = "data/synthetic/example_weld.csv";

fn decode(path: &Path) -> RgbImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: not a decodable PNG: {e}", path.display())).to_rgb8()
}

fn count(img: &RgbImage, r: Rect, pred: impl Fn([u8; 3]) -> bool) -> usize {
    let mut n = 0;
    for y in r.y..r.bottom().min(img.height()) {
        for x in r.x..r.right().min(img.width()) {
            if pred(img.get_pixel(x, y).0) {
                n += 1;
            }
        }
    }
    n
}

fn inked(p: [u8; 3]) -> bool {
    p.iter().any(|c| *c < 230)
}

/// Saturated colour: traces, shading, spectrogram cells (not the black, grey and white of text,
/// axes and grid).
fn coloured(p: [u8; 3]) -> bool {
    let (lo, hi) = (*p.iter().min().unwrap(), *p.iter().max().unwrap());
    hi - lo > 40
}

fn limit_red(p: [u8; 3]) -> bool {
    p[0] > 150 && p[1] < 70 && p[2] < 70
}

/// The record report's layout for a two-rail record, shifted to the picture's caption height
/// (the caption's line count is the only thing that moves the panels).
fn record_panels(img: &RgbImage, with_force: bool) -> Vec<Panel> {
    let mut r = RecordReport::new(25_600.0, vec![0.0, 1.0 / 25_600.0], "t");
    r.aba_left_ms2 = Some(vec![0.0; 2]);
    r.aba_right_ms2 = Some(vec![0.0; 2]);
    if with_force {
        r.force_left_kn = Some(vec![0.0; 2]);
    }
    shifted(r.layout(), img)
}

fn calibration_panels(img: &RgbImage) -> Vec<Panel> {
    // The layout depends on the caption's line count and the class table's row count only; the
    // shipped calibration fills the rest (and has the class sweep's classes).
    let cal = shipped_calibration().unwrap();
    let c = CalibrationReport {
        title: "t".into(),
        lines: vec![],
        master_line: MasterLinePanel {
            upward: PointSet { aba_ms2: vec![1.0], force_kn: vec![1.0], speed_kmh: vec![1.0] },
            fit: cal.master_line,
            band: None,
            force_limit_kn: cal.force_limit_kn,
            downward: None,
            this_record: None,
            class_lines: cal.class_master_lines.clone(),
            spread: cal.spread.as_ref().unwrap().bands.clone(),
        },
        critical_speed: CriticalSpeedCurve {
            points_mm_kmh: vec![],
            fit: cal.critical_speed_law.law(),
            reference: cal.reference_law,
            this_record: None,
        },
    };
    shifted(c.layout(), img)
}

/// The two charts of a calibration page (not the class table, which is text on white).
fn charts(panels: &[Panel]) -> Vec<Panel> {
    panels.iter().filter(|p| p.kind != PanelKind::ClassTable).copied().collect()
}

/// The class table is drawn: text in it, and its ABA-at-the-force-limit column tinted (one
/// column per speed band, over the header and every class row).
fn assert_class_table_drawn(img: &RgbImage, panels: &[Panel]) {
    let t = panel(panels, PanelKind::ClassTable);
    assert_eq!(t.len(), 1, "one class table");
    let area = (t[0].width * t[0].height) as usize;
    let ink = count(img, t[0], inked);
    let tint = count(img, t[0], |p| p == [252, 236, 236]);
    assert!(ink > area / 50, "class table: {ink} inked pixels of {area}");
    assert!(tint > area / 20, "class table: {tint} tinted pixels of {area}");
}

fn shifted(layout: PageLayout, img: &RgbImage) -> Vec<Panel> {
    assert_eq!(img.width(), layout.width);
    assert!(img.height() >= layout.height, "picture {}×{} shorter than its layout", img.width(), img.height());
    let dy = img.height() - layout.height;
    layout.panels.into_iter().map(|p| Panel { rect: Rect { y: p.rect.y + dy, ..p.rect }, ..p }).collect()
}

/// Every panel has drawn content well beyond its frame and labels.
fn assert_panels_drawn(img: &RgbImage, panels: &[Panel]) {
    for p in panels {
        let area = (p.rect.width * p.rect.height) as usize;
        let ink = count(img, p.rect, inked);
        let colour = count(img, p.rect, coloured);
        assert!(ink > area / 50, "{:?} {:?}: {ink} inked pixels of {area}", p.kind, p.side);
        assert!(colour > area / 400, "{:?} {:?}: {colour} coloured pixels of {area}", p.kind, p.side);
    }
}

fn panel(panels: &[Panel], kind: PanelKind) -> Vec<Rect> {
    panels.iter().filter(|p| p.kind == kind).map(|p| p.rect).collect()
}

/// The spectrogram's cells reach the right end of its time axis (a short record once showed a
/// few frames that stopped short of the impact).
fn assert_spectrogram_reaches_the_end(img: &RgbImage, panels: &[Panel]) {
    for r in panel(panels, PanelKind::Spectrogram) {
        let strip = Rect { x: r.x + r.width * 93 / 100, y: r.y + r.height * 20 / 100, width: r.width * 3 / 100, height: r.height * 30 / 100 };
        let n = count(img, strip, coloured);
        assert!(n > (strip.width * strip.height) as usize / 2, "spectrogram's right end: {n} coloured pixels in {strip:?}");
    }
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

fn two_records(dir: &Path) {
    let text = std::fs::read_to_string(repo_root().join(EXAMPLE)).unwrap();
    std::fs::write(dir.join("a.csv"), &text).unwrap();
    std::fs::write(dir.join("b.csv"), &text).unwrap();
}

#[test]
fn detect_png_draws_every_panel_and_the_aba_limit() {
    let dir = scratch();
    let png = dir.path().join("d.png");
    let run = weldcheck(&["detect", EXAMPLE, "--png", path_str(&png)]).expect_code(0);
    assert!(run.stdout.contains("example_weld.csv"), "{}", run.stdout);
    let img = decode(&png);
    let panels = record_panels(&img, true);
    assert_eq!(panels.len(), 8);
    assert_panels_drawn(&img, &panels);
    assert_spectrogram_reaches_the_end(&img, &panels);
    for r in panel(&panels, PanelKind::Aba) {
        assert!(count(&img, r, limit_red) > 500, "ABA limit lines in {r:?}");
    }
    assert_eq!(files_in(dir.path()), vec!["d.png"], "no temporary files left");
}

#[test]
fn simulated_short_record_through_detect_and_assess() {
    let dir = scratch();
    let rec = dir.path().join("sim.csv");
    weldcheck(&["simulate", "--weld", "0.25", "--speed", "250", "--out", path_str(&rec)]).expect_code(0);
    let d = dir.path().join("d.png");
    weldcheck(&["detect", path_str(&rec), "--png", path_str(&d)]).expect_code(0);
    let a = dir.path().join("a.png");
    let code = weldcheck(&["assess", path_str(&rec), "--png", path_str(&a)]).code;
    assert!(code == 0 || code == 1, "assess exit {code}");
    for png in [&d, &a] {
        let img = decode(png);
        let panels = record_panels(&img, true);
        assert_panels_drawn(&img, &panels);
        assert_spectrogram_reaches_the_end(&img, &panels);
    }
}

#[test]
fn assess_png_and_calibration_png_with_the_records_point() {
    let dir = scratch();
    let png = dir.path().join("a.png");
    let cal = dir.path().join("c.png");
    weldcheck(&["assess", EXAMPLE, "--png", path_str(&png), "--calibration-png", path_str(&cal)]).expect_code(1);
    let img = decode(&png);
    let panels = record_panels(&img, true);
    assert_panels_drawn(&img, &panels);
    for r in panel(&panels, PanelKind::Aba) {
        assert!(count(&img, r, limit_red) > 500, "ABA limit lines in {r:?}");
    }
    let img = decode(&cal);
    let panels = calibration_panels(&img);
    assert_eq!(panels.len(), 3);
    assert_class_table_drawn(&img, &panels);
    let panels = charts(&panels);
    assert_panels_drawn(&img, &panels);
    // The record's own point (magenta ring) on both panels.
    let magenta = |p: [u8; 3]| p[0] > 140 && p[1] < 40 && p[2] > 90 && p[2] < 150;
    for p in &panels {
        assert!(count(&img, p.rect, magenta) > 40, "{:?}: the record's point", p.kind);
    }
    // The same file for both is refused before anything is drawn.
    let run = weldcheck(&["assess", EXAMPLE, "--png", path_str(&png), "--calibration-png", path_str(&png)]).expect_code(2);
    assert!(run.one_line_error().contains("same file"));
}

#[test]
fn folders_get_one_png_per_record() {
    let dir = scratch();
    let records = dir.path().join("records");
    std::fs::create_dir(&records).unwrap();
    two_records(&records);
    let out = dir.path().join("pictures/assess");
    weldcheck(&["assess", path_str(&records), "--png", path_str(&out), "--calibration-png", path_str(&out)]).expect_code(1);
    assert_eq!(files_in(&out), vec!["a.calibration.png", "a.png", "b.calibration.png", "b.png"]);
    let out = dir.path().join("pictures/detect");
    weldcheck(&["detect", path_str(&records), "--png", path_str(&out)]).expect_code(0);
    assert_eq!(files_in(&out), vec!["a.png", "b.png"]);
    for name in ["a.png", "b.png"] {
        let img = decode(&out.join(name));
        assert_panels_drawn(&img, &record_panels(&img, true));
    }
    // A folder of records cannot draw into one file.
    let file = dir.path().join("one.png");
    std::fs::write(&file, b"x").unwrap();
    let run = weldcheck(&["detect", path_str(&records), "--png", path_str(&file)]).expect_code(2);
    assert!(run.one_line_error().contains("must name a folder"));
}

#[test]
fn unwritable_png_is_one_line_exit_2_and_leaves_nothing() {
    let dir = scratch();
    let missing = dir.path().join("no/such/folder/x.png");
    let blocker = dir.path().join("plain-file");
    std::fs::write(&blocker, b"not a folder").unwrap();
    let under_file = blocker.join("x.png");
    for png in [&missing, &under_file] {
        for cmd in ["detect", "assess"] {
            let run = weldcheck(&[cmd, EXAMPLE, "--png", path_str(png)]).expect_code(2);
            let line = run.one_line_error();
            assert!(line.contains("x.png") && line.contains("--png"), "{cmd}: {line}");
            assert!(run.stdout.is_empty(), "{cmd}: no verdict printed for a failed run: {}", run.stdout);
        }
        let run = weldcheck(&["assess", EXAMPLE, "--calibration-png", path_str(png)]).expect_code(2);
        assert!(run.one_line_error().contains("--calibration-png"));
    }
    // calibrate refuses before its sweep: no calibration file is written either.
    let out = dir.path().join("cal.json");
    let run = weldcheck(&["calibrate", "--out", path_str(&out), "--png", path_str(&missing)]).expect_code(2);
    assert!(run.one_line_error().contains("x.png"));
    assert_eq!(files_in(dir.path()), vec!["plain-file"], "nothing left behind");
}

#[test]
fn calibrate_png_draws_the_class_table_and_both_panels() {
    let dir = scratch();
    let out = dir.path().join("cal.json");
    let png = dir.path().join("cal.png");
    // A short spread sweep: its records are the shipped sweep's first (the draws depend on
    // the seed and the index only), so its rails must be the shipped file's, to the bit.
    let run = weldcheck(&["calibrate", "--out", path_str(&out), "--png", path_str(&png), "--spread-records", "24"]).expect_code(0);
    assert!(run.stdout.contains("cal.png"), "{}", run.stdout);
    assert!(run.stdout.contains("spread sweep: 24 records (drawn vehicles and tracks, seed 5151)"), "{}", run.stdout);
    let made: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let shipped: serde_json::Value = serde_json::from_str(weldcheck_assess::SHIPPED_CALIBRATION).unwrap();
    let points = made["spread"]["points"].as_array().unwrap();
    assert!(points.len() >= 24, "{} rails from 24 records", points.len());
    assert_eq!(points[..], shipped["spread"]["points"].as_array().unwrap()[..points.len()]);
    let img = decode(&png);
    let panels = calibration_panels(&img);
    assert_class_table_drawn(&img, &panels);
    assert_panels_drawn(&img, &charts(&panels));
    // Force and ABA limits on the master line.
    let m = panel(&panels, PanelKind::MasterLine)[0];
    assert!(count(&img, m, limit_red) > 800);
    assert_eq!(files_in(dir.path()), vec!["cal.json", "cal.png"]);
}
