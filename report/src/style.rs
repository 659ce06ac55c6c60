//! Shared look: font sizes, colours, number formats and the drawing types.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use weldcheck_assess::assessment::Status;
use weldcheck_record::Side;

use crate::font::FAMILY;

/// The drawing surface every renderer draws on.
pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
/// What drawing code returns; the renderer turns an error into [`crate::ReportError::Draw`].
pub(crate) type DrawResult = Result<(), Box<dyn std::error::Error + Send + Sync>>;

/// The part of `root` inside `rect`, with its own pixel origin.
pub(crate) fn sub_area<'a>(root: &Area<'a>, rect: crate::layout::Rect) -> Area<'a> {
    root.clone()
        .shrink((rect.x, rect.y), (rect.width, rect.height))
}

/// Report title.
pub(crate) const TITLE_PX: f64 = 30.0;
/// Caption lines under the title.
pub(crate) const CAPTION_PX: f64 = 19.0;
/// Panel titles.
pub(crate) const PANEL_TITLE_PX: f64 = 20.0;
/// Axis names with units.
pub(crate) const AXIS_DESC_PX: f64 = 18.0;
/// Tick labels, legends and notes inside plots.
pub(crate) const TICK_PX: f64 = 15.0;

/// Room left of a plot for the y tick labels and the y axis name.
pub(crate) const Y_LABEL_AREA: u32 = 86;
/// Room below a plot for the x tick labels and the x axis name.
pub(crate) const X_LABEL_AREA: u32 = 54;
/// Margin around each chart inside its panel rectangle.
pub(crate) const CHART_MARGIN: u32 = 10;

/// Limit lines (force limit, ABA limit).
pub(crate) const LIMIT: RGBColor = RGBColor(200, 0, 0);
/// Impact-window shading (orange, drawn at 22 % opacity).
pub(crate) const WINDOW: RGBColor = RGBColor(230, 159, 0);
/// Fine and coarse grid lines.
pub(crate) const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
pub(crate) const GRID_BOLD: RGBColor = RGBColor(205, 205, 205);
/// Text and axes.
pub(crate) const INK: RGBColor = RGBColor(20, 20, 20);
/// Secondary text (notes, "no data").
pub(crate) const MUTED: RGBColor = RGBColor(110, 110, 110);
/// Region of a frequency axis above the Nyquist frequency.
pub(crate) const NO_DATA: RGBColor = RGBColor(225, 225, 225);

/// Status colours of an assessed weld event, a traffic light a maintenance planner reads without
/// a key: red where the force limit is exceeded (the limit lines' red), amber where the toolkit
/// could not judge (someone has to look), green where the weld is within the limit, grey where
/// no force verdict was asked for (a detect-only scan: a weld detected and judged).
pub(crate) const STATUS_EXCEEDS: RGBColor = LIMIT;
pub(crate) const STATUS_NOT_ASSESSABLE: RGBColor = RGBColor(225, 150, 0);
pub(crate) const STATUS_OK: RGBColor = RGBColor(0, 150, 100);
pub(crate) const STATUS_NONE: RGBColor = RGBColor(140, 140, 140);

/// The colour an event of `status` is marked in (`None`: detected, a detect-only event judged).
pub(crate) fn status_colour(status: Option<Status>) -> RGBColor {
    match status {
        Some(Status::Exceeds) => STATUS_EXCEEDS,
        Some(Status::NotAssessable) => STATUS_NOT_ASSESSABLE,
        Some(Status::Ok) => STATUS_OK,
        None => STATUS_NONE,
    }
}

/// How a legend or a panel names `status`.
pub(crate) fn status_name(status: Option<Status>) -> &'static str {
    match status {
        Some(Status::Exceeds) => "exceeds",
        Some(Status::NotAssessable) => "not assessable",
        Some(Status::Ok) => "ok",
        None => "detected",
    }
}

/// The colour a rail's traces are drawn in, the same on every panel.
pub(crate) fn side_colour(side: Side) -> RGBColor {
    *side_colour_ref(side)
}

/// [`side_colour`] as a `'static` reference, for text styles.
pub(crate) fn side_colour_ref(side: Side) -> &'static RGBColor {
    const LEFT: RGBColor = RGBColor(0, 90, 181);
    const RIGHT: RGBColor = RGBColor(200, 70, 0);
    match side {
        Side::Left => &LEFT,
        Side::Right => &RIGHT,
    }
}

/// Regular text of `px` pixels in the ink colour.
pub(crate) fn text(px: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, px).into_font()).color(&INK)
}

/// Bold text of `px` pixels in the ink colour.
pub(crate) fn bold(px: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, px, FontStyle::Bold).into_font()).color(&INK)
}

/// `style` anchored at its `h` / `v` corner instead of the upper left.
pub(crate) fn anchored(style: TextStyle<'static>, h: HPos, v: VPos) -> TextStyle<'static> {
    style.pos(Pos::new(h, v))
}

/// Width in pixels of `s` in a regular font of `px` pixels (0 if it cannot be measured).
pub(crate) fn text_width(s: &str, px: f64) -> u32 {
    (FAMILY, px)
        .into_font()
        .box_size(s)
        .map(|(w, _)| w)
        .unwrap_or(0)
}

/// Width in pixels of `s` in a bold font of `px` pixels (0 if it cannot be measured).
pub(crate) fn bold_width(s: &str, px: f64) -> u32 {
    (FAMILY, px, FontStyle::Bold)
        .into_font()
        .box_size(s)
        .map(|(w, _)| w)
        .unwrap_or(0)
}

/// `s`, shortened with an ellipsis until it fits in `max_width` pixels at `px` pixels.
pub(crate) fn fit(s: &str, px: f64, max_width: u32) -> String {
    if text_width(s, px) <= max_width {
        return s.to_string();
    }
    let mut chars: Vec<char> = s.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let candidate: String = chars.iter().collect::<String>() + "…";
        if text_width(&candidate, px) <= max_width {
            return candidate;
        }
    }
    String::new()
}

/// A tick label with as few digits as the value needs: `0`, `0.05`, `12.5`, `1500`, `2e-5`.
pub(crate) fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.0e}");
    }
    let mut s = format!("{v:.4}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" { "0".to_string() } else { s }
}

/// `v` rounded to three significant digits, for labels.
pub(crate) fn round_sig(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(2 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}

/// Tick values for a log axis over `[lo, hi]` (both above 0): 1-2-5 steps per decade if the
/// range spans at most two decades (1-2-3-5 within one), powers of ten beyond that. Returns the
/// labelled ticks and the unlabelled minor ones (1…9 per decade).
pub(crate) fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let decades = (hi / lo).log10();
    let mantissas: &[f64] = if decades <= 1.0 {
        &[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 7.0]
    } else if decades <= 2.2 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let (mut major, mut minor) = (Vec::new(), Vec::new());
    let first = lo.log10().floor() as i32;
    let last = hi.log10().ceil() as i32;
    for e in first..=last {
        let base = 10f64.powi(e);
        for m in mantissas {
            let v = round_sig(m * base);
            if v >= lo && v <= hi {
                major.push(v);
            }
        }
        for m in 1..10 {
            let v = round_sig(m as f64 * base);
            if v >= lo && v <= hi {
                minor.push(v);
            }
        }
    }
    (major, minor)
}

/// `(lo, hi)` widened by `frac` of its span on each side; a zero span becomes ±1 (or ±10 % of
/// the value) so that a flat line still gets an axis.
pub(crate) fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 {
        (lo - frac * span, hi + frac * span)
    } else {
        let half = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - half, hi + half)
    }
}

/// Smallest and largest value of a non-empty finite series.
pub(crate) fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

/// A grey note centred in `area` ("no right-side force in this record"), with a thin frame so the
/// empty cell reads as deliberate.
pub(crate) fn draw_note(area: &Area, title: &str, note: &str) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    area.draw(&Rectangle::new(
        [(0, 0), (w as i32 - 1, h as i32 - 1)],
        GRID_BOLD.stroke_width(1),
    ))?;
    area.draw(&Text::new(
        fit(title, PANEL_TITLE_PX, w.saturating_sub(20)),
        (w as i32 / 2, CHART_MARGIN as i32),
        anchored(text(PANEL_TITLE_PX), HPos::Center, VPos::Top),
    ))?;
    area.draw(&Text::new(
        fit(note, AXIS_DESC_PX, w.saturating_sub(20)),
        (w as i32 / 2, h as i32 / 2),
        anchored(text(AXIS_DESC_PX).color(&MUTED), HPos::Center, VPos::Center),
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(1500.0), "1500");
        assert_eq!(tick(0.05), "0.05");
        assert_eq!(tick(-12.5), "-12.5");
        assert_eq!(tick(2e-5), "2e-5");
        assert_eq!(tick(-0.00001), "-1e-5");
    }

    #[test]
    fn log_ticks_follow_the_range() {
        let (major, minor) = log_ticks(60.0, 1200.0);
        assert_eq!(major, vec![100.0, 200.0, 500.0, 1000.0]);
        assert!(minor.contains(&300.0) && minor.contains(&60.0));
        assert_eq!(
            log_ticks(0.07, 0.65).0,
            vec![0.07, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5]
        );
        assert_eq!(log_ticks(1e-4, 2.0).0, vec![1e-4, 1e-3, 1e-2, 0.1, 1.0]);
    }

    #[test]
    fn padding_handles_flat_series() {
        assert_eq!(padded(0.0, 10.0, 0.1), (-1.0, 11.0));
        assert_eq!(padded(0.0, 0.0, 0.1), (-1.0, 1.0));
        assert_eq!(padded(50.0, 50.0, 0.1), (45.0, 55.0));
    }

    #[test]
    fn fit_shortens_only_when_needed() {
        assert!(crate::font::ensure_registered());
        assert_eq!(fit("short", 15.0, 500), "short");
        let long = "a rather long caption line ".repeat(10);
        let f = fit(&long, 15.0, 200);
        assert!(f.ends_with('…'));
        assert!(text_width(&f, 15.0) <= 200);
    }
}

/// The mesh of every chart in the house style: tick and axis-title fonts, light and bold grid.
pub(crate) trait HouseMesh {
    fn house_style(&mut self) -> &mut Self;
}

impl<X: plotters::coord::ranged1d::Ranged, Y: plotters::coord::ranged1d::Ranged, DB: plotters::prelude::DrawingBackend> HouseMesh
    for plotters::chart::MeshStyle<'_, '_, X, Y, DB>
{
    fn house_style(&mut self) -> &mut Self {
        self.label_style(text(TICK_PX))
            .axis_desc_style(text(AXIS_DESC_PX))
            .light_line_style(GRID_LIGHT)
            .bold_line_style(GRID_BOLD)
    }
}
