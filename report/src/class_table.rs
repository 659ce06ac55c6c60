//! The calibration's master lines per weld class and speed band as a table: one row per class,
//! one column group per speed band (the bands the calibration holds, in speed order), each
//! cell the line `F0 + k·ABA` (kN), its R², the ABA its runs cover and — the number a track
//! engineer reads first — the ABA at which the line reaches the force limit, left blank ("—")
//! where the line does not reach it within the ABA its runs cover (the line is not
//! extrapolated). Under the classes, where the calibration has a spread sweep, a row of the
//! force's spread per band: where the solver's force lay about the force read on drawn
//! vehicles, tracks and rough rail (the factors `assess` widens its interval to).

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use weldcheck_assess::relation::{ClassMasterLine, MASTER_LINE_RATE_HZ};
use weldcheck_assess::spread::SpreadBand;

use crate::colormap::category;
use crate::style::{Area, DrawResult, GRID_BOLD, INK, MUTED, PANEL_TITLE_PX, anchored, bold, fit, text, tick};

/// Height of the table's title line, pixels.
const TITLE_ROW: u32 = 32;
/// Height of each header and class row, pixels.
const ROW: u32 = 27;
/// Height of each footnote line, pixels.
const FOOTNOTE_ROW: u32 = 26;
/// Width of the class-name column, pixels.
const CLASS_COLUMN: u32 = 200;
/// Cell text size, pixels.
const CELL_PX: f64 = 16.0;
/// Header and footnote text size, pixels.
const HEADER_PX: f64 = 15.0;
/// The four sub-columns of a speed band, as fractions of its width: line, R², ABA range, ABA at
/// the force limit.
const SUB_COLUMNS: [f64; 4] = [0.34, 0.11, 0.24, 0.31];
/// Fill of every other class row.
const STRIPE: RGBColor = RGBColor(244, 246, 250);
/// Tint behind the ABA-at-the-limit sub-column (the limit lines' red, faint), so the eye finds it.
const LIMIT_TINT: RGBColor = RGBColor(252, 236, 236);
/// The footnote's lines (one more with a spread row).
const FOOTNOTE_LINES: u32 = 2;

/// Height in pixels of a table of `classes` rows and, when `spread`, the spread's row (title,
/// two header rows, the rows, the footnote); zero without classes (no table is drawn).
pub(crate) fn table_height(classes: usize, spread: bool) -> u32 {
    if classes == 0 {
        return 0;
    }
    let extra = u32::from(spread);
    TITLE_ROW + ROW * (2 + classes as u32 + extra) + FOOTNOTE_ROW * (FOOTNOTE_LINES + extra)
}

/// The spread row's text in a band: the factors on the force read that held the solver's
/// force, with the load stated and (in brackets) unknown.
pub(crate) fn spread_text(b: &SpreadBand) -> String {
    let f = |e: &weldcheck_assess::spread::LogError| {
        let (lo, hi) = e.factors();
        format!("×{lo:.2}–{hi:.2}")
    };
    format!("{} (load unknown {}), {} rails", f(&b.load_stated), f(&b.load_unknown), b.n)
}

/// The ABA, m/s², at which `line` reaches `force_limit_kn`, where that lies inside the ABA its
/// runs cover (`aba_range_ms2`, ends included); `None` where it lies outside (below the lowest
/// or above the highest run's ABA) or where the line is flat.
pub(crate) fn limit_aba_ms2(line: &ClassMasterLine, force_limit_kn: f64) -> Option<f64> {
    if line.slope_kn_per_ms2 == 0.0 {
        return None;
    }
    let aba = (force_limit_kn - line.intercept_kn) / line.slope_kn_per_ms2;
    let (lo, hi) = line.aba_range_ms2;
    (aba.is_finite() && aba >= lo && aba <= hi).then_some(aba)
}

/// The classes in the order they first appear (the order the chart colours them in).
pub(crate) fn classes(lines: &[ClassMasterLine]) -> Vec<&str> {
    let mut classes: Vec<&str> = vec![];
    for l in lines {
        if !classes.contains(&l.class.as_str()) {
            classes.push(&l.class);
        }
    }
    classes
}

/// The colour class number `i` (in [`classes`] order) is drawn in, on the chart and the table.
pub(crate) fn class_colour(i: usize) -> RGBColor {
    category(i + 1)
}

/// The speed bands, km/h, the lines hold, in speed order, each once.
pub(crate) fn speed_bands(lines: &[ClassMasterLine]) -> Vec<(f64, f64)> {
    let mut bands: Vec<(f64, f64)> = lines.iter().map(|l| l.speed_band_kmh).collect();
    bands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    bands.dedup();
    bands
}

/// The text of one table cell: the line, R², the runs' ABA range and the ABA at the limit ("—"
/// where none).
pub(crate) fn cell_texts(line: &ClassMasterLine, force_limit_kn: f64) -> [String; 4] {
    let k = line.slope_kn_per_ms2;
    let sign = if k < 0.0 { '−' } else { '+' };
    let f0 = format!("{:.0}", line.intercept_kn).replace('-', "−");
    [
        format!("{f0} {sign} {:.3}·ABA", k.abs()),
        format!("{:.2}", line.r2),
        format!("{:.0}–{:.0}", line.aba_range_ms2.0, line.aba_range_ms2.1),
        limit_aba_ms2(line, force_limit_kn).map_or_else(|| "—".to_string(), |a| format!("{a:.0}")),
    ]
}

/// Where the table's columns and rows lie in its area, pixels.
struct Grid {
    width: u32,
    band_width: u32,
    classes: u32,
}

impl Grid {
    fn new(width: u32, bands: usize, classes: usize) -> Grid {
        Grid { width, band_width: width.saturating_sub(CLASS_COLUMN) / bands.max(1) as u32, classes: classes as u32 }
    }
    /// Left edge of band `b`.
    fn band_x(&self, b: usize) -> i32 {
        (CLASS_COLUMN + b as u32 * self.band_width) as i32
    }
    /// Left edge of sub-column `s` of band `b`.
    fn sub_x(&self, b: usize, s: usize) -> i32 {
        self.band_x(b) + (SUB_COLUMNS[..s].iter().sum::<f64>() * self.band_width as f64) as i32
    }
    /// Room for the text of sub-column `s`.
    fn sub_text_width(&self, s: usize) -> u32 {
        ((SUB_COLUMNS[s] * self.band_width as f64) as u32).saturating_sub(8)
    }
    /// Top of row `r`: 0 the bands, 1 the sub-column names, 2… the classes.
    fn row_y(&self, r: u32) -> i32 {
        (TITLE_ROW + r * ROW) as i32
    }
    /// Vertical middle of row `r`.
    fn centre(&self, r: u32) -> i32 {
        self.row_y(r) + ROW as i32 / 2
    }
    /// Bottom of the last class row.
    fn bottom(&self) -> i32 {
        self.row_y(2 + self.classes)
    }
}

/// Draws `s` with its left end at `x` and its middle at `y`, shortened to `max_width`.
fn cell(area: &Area, s: &str, (x, y): (i32, i32), style: TextStyle<'static>, max_width: u32, px: f64) -> DrawResult {
    area.draw(&Text::new(fit(s, px, max_width), (x, y), anchored(style, HPos::Left, VPos::Center)))?;
    Ok(())
}

/// Draws the table of `lines` and the `spread` row (none when empty) into `area` (its whole
/// width), the limit at `force_limit_kn`.
pub(crate) fn draw_class_table(area: &Area, lines: &[ClassMasterLine], spread: &[SpreadBand], force_limit_kn: f64) -> DrawResult {
    let (width, _) = area.dim_in_pixel();
    let classes = classes(lines);
    let bands = speed_bands(lines);
    let grid = Grid::new(width, bands.len(), classes.len() + usize::from(!spread.is_empty()));
    let title = format!(
        "Master line per weld class and speed band (weld's rail, {} kHz, all swept λ): F = F0 + k·ABA (kN, ABA in m/s²)",
        tick(MASTER_LINE_RATE_HZ / 1000.0)
    );
    cell(area, &title, (4, TITLE_ROW as i32 / 2), bold(PANEL_TITLE_PX), width - 8, PANEL_TITLE_PX)?;
    draw_backgrounds(area, &grid, bands.len())?;
    draw_header(area, &grid, &bands, force_limit_kn)?;
    for (c, class) in classes.iter().enumerate() {
        draw_class_row(area, &grid, 2 + c as u32, class_colour(c), class, &bands, lines, force_limit_kn)?;
    }
    if !spread.is_empty() {
        draw_spread_row(area, &grid, 2 + classes.len() as u32, &bands, spread)?;
    }
    draw_rules(area, &grid, bands.len())?;
    let limit = tick(force_limit_kn);
    let mut notes = vec![
        format!("ABA at {limit} kN: where the class and band's line reaches the force limit; — where it does not within the runs' ABA (the line is not extrapolated)."),
        "runs' ABA: lowest–highest max upward ABA of the band's runs. On the chart below: the class's colour, thicker for faster bands, × where the runs end.".to_string(),
    ];
    if !spread.is_empty() {
        notes.push("force spread: the solver's force lay within the force read × these factors for 95 % of the band's spread-sweep rails (drawn vehicles, tracks, loads, rough rail); assess reads them at each band's middle speed, linear between.".to_string());
    }
    for (i, note) in notes.iter().enumerate() {
        let y = grid.bottom() + FOOTNOTE_ROW as i32 * i as i32 + FOOTNOTE_ROW as i32 / 2 + 2;
        cell(area, note, (4, y), text(HEADER_PX).color(&MUTED), width - 8, HEADER_PX)?;
    }
    Ok(())
}

/// Every other class row striped; the ABA-at-the-limit sub-column tinted, so the eye finds it.
fn draw_backgrounds(area: &Area, grid: &Grid, bands: usize) -> DrawResult {
    for r in (3..2 + grid.classes).step_by(2) {
        area.draw(&Rectangle::new([(0, grid.row_y(r)), (grid.width as i32, grid.row_y(r + 1))], STRIPE.filled()))?;
    }
    for b in 0..bands {
        let (x0, x1) = (grid.sub_x(b, 3), grid.band_x(b + 1) - 3);
        area.draw(&Rectangle::new([(x0, grid.row_y(1)), (x1, grid.bottom())], LIMIT_TINT.filled()))?;
    }
    Ok(())
}

/// The bands' names over their column groups, then the sub-column names.
fn draw_header(area: &Area, grid: &Grid, bands: &[(f64, f64)], force_limit_kn: f64) -> DrawResult {
    let heads = ["F0 + k·ABA".to_string(), "R²".to_string(), "runs' ABA".to_string(), format!("ABA at {} kN", tick(force_limit_kn))];
    cell(area, "class", (6, grid.centre(1)), bold(HEADER_PX), CLASS_COLUMN, HEADER_PX)?;
    for (b, (lo, hi)) in bands.iter().enumerate() {
        let label = format!("{}–{} km/h", tick(*lo), tick(*hi));
        let centre = grid.band_x(b) + grid.band_width as i32 / 2;
        area.draw(&Text::new(label, (centre, grid.centre(0)), anchored(bold(CELL_PX), HPos::Center, VPos::Center)))?;
        for (s, head) in heads.iter().enumerate() {
            let style = if s == 3 { bold(HEADER_PX) } else { text(HEADER_PX).color(&MUTED) };
            cell(area, head, (grid.sub_x(b, s) + 6, grid.centre(1)), style, grid.sub_text_width(s), HEADER_PX)?;
        }
    }
    Ok(())
}

/// Row `r`: a swatch of the class's chart colour, its name, then its line's cells in each band
/// ("no runs" where the class has no line in that band).
#[allow(clippy::too_many_arguments)]
fn draw_class_row(
    area: &Area,
    grid: &Grid,
    r: u32,
    colour: RGBColor,
    class: &str,
    bands: &[(f64, f64)],
    lines: &[ClassMasterLine],
    force_limit_kn: f64,
) -> DrawResult {
    let y = grid.centre(r);
    area.draw(&PathElement::new(vec![(6, y), (28, y)], colour.stroke_width(4)))?;
    cell(area, class, (36, y), text(CELL_PX), CLASS_COLUMN - 40, CELL_PX)?;
    for (b, band) in bands.iter().enumerate() {
        let Some(line) = lines.iter().find(|l| l.class == class && l.speed_band_kmh == *band) else {
            cell(area, "no runs", (grid.sub_x(b, 0) + 6, y), text(CELL_PX).color(&MUTED), grid.sub_text_width(0), CELL_PX)?;
            continue;
        };
        for (s, t) in cell_texts(line, force_limit_kn).iter().enumerate() {
            let style = match (s, t.as_str()) {
                (3, "—") => text(CELL_PX).color(&MUTED),
                (3, _) => bold(CELL_PX),
                _ => text(CELL_PX).color(&INK),
            };
            cell(area, t, (grid.sub_x(b, s) + 6, y), style, grid.sub_text_width(s), CELL_PX)?;
        }
    }
    Ok(())
}

/// Row `r`: the spread of each band (its factors across the band's columns; "—" where the
/// spread has no band of these speeds).
fn draw_spread_row(area: &Area, grid: &Grid, r: u32, bands: &[(f64, f64)], spread: &[SpreadBand]) -> DrawResult {
    let y = grid.centre(r);
    cell(area, "force spread", (36, y), bold(CELL_PX), CLASS_COLUMN - 40, CELL_PX)?;
    for (b, band) in bands.iter().enumerate() {
        let t = spread.iter().find(|s| s.speed_band_kmh == *band).map_or_else(|| "—".to_string(), spread_text);
        cell(area, &t, (grid.sub_x(b, 0) + 6, y), text(CELL_PX).color(&INK), grid.band_width.saturating_sub(12), CELL_PX)?;
    }
    Ok(())
}

/// Rules under the header and the last row, and between the bands.
fn draw_rules(area: &Area, grid: &Grid, bands: usize) -> DrawResult {
    for y in [grid.row_y(2), grid.bottom()] {
        area.draw(&PathElement::new(vec![(0, y), (grid.width as i32, y)], GRID_BOLD.stroke_width(1)))?;
    }
    for b in 0..bands {
        let x = grid.band_x(b) - 2;
        area.draw(&PathElement::new(vec![(x, grid.row_y(0) + 4), (x, grid.bottom())], GRID_BOLD.stroke_width(1)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line `F = f0 + k·ABA` of class `class` in `band`, its runs covering `range` m/s².
    fn line(class: &str, band: (f64, f64), f0: f64, k: f64, range: (f64, f64)) -> ClassMasterLine {
        ClassMasterLine {
            class: class.into(),
            speed_band_kmh: band,
            intercept_kn: f0,
            slope_kn_per_ms2: k,
            r2: 0.987,
            residual_sd_kn: 1.0,
            aba_range_ms2: range,
            n: 10,
        }
    }

    #[test]
    fn limit_aba_is_where_the_line_reaches_the_limit_inside_its_data() {
        // 50 + 0.4·ABA = 170 kN at ABA = 120/0.4 = 300 m/s², inside 100–400.
        let l = line("convex", (60.0, 160.0), 50.0, 0.4, (100.0, 400.0));
        assert!((limit_aba_ms2(&l, 170.0).unwrap() - 300.0).abs() < 1e-9);
        // At the ends of the data it still counts: 170 kN at 400 m/s² exactly.
        let end = line("convex", (60.0, 160.0), 10.0, 0.4, (100.0, 400.0));
        assert!((limit_aba_ms2(&end, 170.0).unwrap() - 400.0).abs() < 1e-9);
        // The runs stop at 250 m/s² (the line is at 150 kN there): no limit ABA, not 300.
        let short = line("concave", (160.0, 300.0), 50.0, 0.4, (100.0, 250.0));
        assert_eq!(limit_aba_ms2(&short, 170.0), None);
        // Already above the limit at the lowest run (190 kN at 100 m/s²): the crossing at
        // 50 m/s² is below the data, so none either.
        let high = line("mixed", (300.0, 450.0), 150.0, 0.4, (100.0, 400.0));
        assert_eq!(limit_aba_ms2(&high, 170.0), None);
        // A flat line never reaches it; a falling one reaches it where it falls to it.
        assert_eq!(limit_aba_ms2(&line("mixed", (60.0, 160.0), 100.0, 0.0, (0.0, 1e9)), 170.0), None);
        let falling = line("mixed", (60.0, 160.0), 250.0, -0.2, (0.0, 500.0));
        assert!((limit_aba_ms2(&falling, 170.0).unwrap() - 400.0).abs() < 1e-9);
    }

    #[test]
    fn cells_read_from_the_line() {
        let l = line("convex", (60.0, 160.0), 49.4, 0.3771, (81.2, 566.4));
        // 49.4 + 0.3771·ABA = 170 at (170 − 49.4)/0.3771 = 319.8 m/s².
        assert_eq!(cell_texts(&l, 170.0), ["49 + 0.377·ABA", "0.99", "81–566", "320"].map(String::from));
        let short = line("concave", (60.0, 160.0), -12.0, 0.1, (10.0, 300.0));
        assert_eq!(cell_texts(&short, 170.0), ["−12 + 0.100·ABA", "0.99", "10–300", "—"].map(String::from));
        let falling = line("mixed", (60.0, 160.0), 5.0, -0.25, (10.0, 300.0));
        assert_eq!(cell_texts(&falling, 170.0)[0], "5 − 0.250·ABA");
    }

    #[test]
    fn rows_and_columns_come_from_the_lines() {
        let lines = vec![
            line("convex", (160.0, 300.0), 0.0, 1.0, (0.0, 1.0)),
            line("convex", (60.0, 160.0), 0.0, 1.0, (0.0, 1.0)),
            line("concave", (60.0, 160.0), 0.0, 1.0, (0.0, 1.0)),
            line("concave", (300.0, 450.0), 0.0, 1.0, (0.0, 1.0)),
        ];
        assert_eq!(classes(&lines), vec!["convex", "concave"]);
        assert_eq!(speed_bands(&lines), vec![(60.0, 160.0), (160.0, 300.0), (300.0, 450.0)]);
        assert_eq!(table_height(0, true), 0);
        assert_eq!(table_height(5, false) - table_height(4, false), ROW);
        assert_eq!(table_height(5, true) - table_height(5, false), ROW + FOOTNOTE_ROW);
    }
}
