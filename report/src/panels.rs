//! The panel kinds of the record report: a time (or position) series, an amplitude spectrum and
//! a spectrogram with its colour bar. Each draws inside the area it is given and knows nothing
//! of the page.

use std::iter::once;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use crate::style::HouseMesh;
use crate::colormap::viridis;
use crate::decimate::min_max_envelope;
use crate::layout::Rect;
use crate::spectrum::AmplitudeSpectrum;
use crate::stft::Spectrogram;
use crate::style::{
    AXIS_DESC_PX, Area, CHART_MARGIN, DrawResult, LIMIT, MUTED, NO_DATA,
    PANEL_TITLE_PX, TICK_PX, WINDOW, X_LABEL_AREA, Y_LABEL_AREA, anchored, fit, sub_area, text,
    text_width, tick,
};

/// Height at the bottom of a spectrogram panel for the colour bar, its ticks and its name.
pub(crate) const COLOUR_BAR_STRIP: u32 = 56;
/// Height of the colour bar itself.
const COLOUR_BAR_HEIGHT: u32 = 16;
/// Height under the bar for its tick labels.
const COLOUR_BAR_LABELS: u32 = 26;
/// Room left of the bar for its name.
const COLOUR_BAR_NAME_ROOM: u32 = 250;
/// Number of colour steps drawn in the bar.
const COLOUR_BAR_STEPS: usize = 120;

/// A horizontal reference line across a series panel.
pub(crate) struct LimitLine {
    /// Where, in the panel's y unit.
    pub y: f64,
    /// Its label, drawn at the right end.
    pub label: String,
    /// Label above (`VPos::Bottom`) or below (`VPos::Top`) the line.
    pub label_side: VPos,
}

/// A series against time or track position.
pub(crate) struct SeriesPanel<'a> {
    pub title: String,
    pub x_desc: &'a str,
    pub y_desc: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// Shaded x intervals (impact windows).
    pub windows: &'a [(f64, f64)],
    pub limits: Vec<LimitLine>,
    /// A note in the upper right corner of the plot (a limit that is off the scale).
    pub note: Option<String>,
    /// Draw a thin line at y = 0.
    pub zero_line: bool,
    pub colour: RGBColor,
}

/// Draws a series panel; a long series is thinned to a min/max envelope per pixel column.
pub(crate) fn draw_series(area: &Area, p: &SeriesPanel) -> DrawResult {
    let (x0, x1) = p.x_range;
    let (y0, y1) = p.y_range;
    let title_width = area.dim_in_pixel().0.saturating_sub(2 * CHART_MARGIN);
    let mut chart = ChartBuilder::on(area)
        .margin(CHART_MARGIN)
        .caption(
            fit(&p.title, PANEL_TITLE_PX, title_width),
            text(PANEL_TITLE_PX),
        )
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(p.x_desc)
        .y_desc(p.y_desc)
        .house_style()
        .x_labels(9)
        .y_labels(8)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;

    chart.draw_series(
        p.windows
            .iter()
            .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], WINDOW.mix(0.22).filled())),
    )?;
    if p.zero_line && y0 < 0.0 && y1 > 0.0 {
        chart.draw_series(LineSeries::new(
            [(x0, 0.0), (x1, 0.0)],
            MUTED.stroke_width(1),
        ))?;
    }
    let columns = chart.plotting_area().dim_in_pixel().0 as usize;
    let points = min_max_envelope(p.x, p.y, p.x_range, columns);
    chart.draw_series(LineSeries::new(points, p.colour.stroke_width(1)))?;

    for limit in &p.limits {
        draw_limit_line(&mut chart, limit, p.x_range)?;
    }
    if let Some(note) = &p.note {
        let label_x = x1 - 0.01 * (x1 - x0);
        let w = text_width(note, TICK_PX) as i32;
        chart.draw_series(once(
            EmptyElement::at((label_x, y1))
                + Rectangle::new([(-w - 4, 4), (4, TICK_PX as i32 + 10)], WHITE.mix(0.85).filled())
                + Text::new(
                    note.clone(),
                    (0, 7),
                    anchored(text(TICK_PX).color(&LIMIT), HPos::Right, VPos::Top),
                ),
        ))?;
    }
    Ok(())
}

/// A dashed limit line across the panel, its label at the right end.
fn draw_limit_line<X, Y>(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<X, Y>>,
    limit: &LimitLine,
    (x0, x1): (f64, f64),
) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart.draw_series(DashedLineSeries::new(
        [(x0, limit.y), (x1, limit.y)],
        12,
        6,
        LIMIT.stroke_width(2),
    ))?;
    // ab_glyph draws glyphs about a quarter of the size above the anchor: offset the label
    // so it clears the line on either side. A pale backdrop keeps it legible where the trace
    // runs through it.
    let dy = if matches!(limit.label_side, VPos::Top) {
        7
    } else {
        -3
    };
    let w = text_width(&limit.label, TICK_PX) as i32;
    let h = TICK_PX as i32;
    let (top, bottom) = if matches!(limit.label_side, VPos::Top) {
        (dy - 4, dy + h + 1)
    } else {
        (dy - h - 4, dy + 1)
    };
    let label_x = x1 - 0.01 * (x1 - x0);
    chart.draw_series(once(
        EmptyElement::at((label_x, limit.y))
            + Rectangle::new([(-w - 4, top), (4, bottom)], WHITE.mix(0.85).filled())
            + Text::new(
                limit.label.clone(),
                (0, dy),
                anchored(text(TICK_PX).color(&LIMIT), HPos::Right, limit.label_side),
            ),
    ))?;
    Ok(())
}

/// An amplitude spectrum on a log amplitude axis.
pub(crate) struct SpectrumPanel<'a> {
    pub title: String,
    pub y_desc: &'a str,
    pub spectrum: &'a AmplitudeSpectrum,
    pub max_frequency_hz: f64,
    /// Amplitude axis, bottom and top (both above 0).
    pub amplitude_range: (f64, f64),
    pub colour: RGBColor,
}

/// Draws the spectrum up to `max_frequency_hz` or Nyquist, whichever is lower; if Nyquist lies
/// inside the axis the band above it is greyed and marked.
pub(crate) fn draw_spectrum(area: &Area, p: &SpectrumPanel) -> DrawResult {
    let (lo, hi) = p.amplitude_range;
    let f_max = p.max_frequency_hz;
    let title_width = area.dim_in_pixel().0.saturating_sub(2 * CHART_MARGIN);
    let mut chart = ChartBuilder::on(area)
        .margin(CHART_MARGIN)
        .caption(
            fit(&p.title, PANEL_TITLE_PX, title_width),
            text(PANEL_TITLE_PX),
        )
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(0.0..f_max, (lo..hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("Frequency (Hz)")
        .y_desc(p.y_desc)
        .house_style()
        .x_labels(9)
        .y_labels(6)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;

    let nyquist = p.spectrum.nyquist_hz;
    if nyquist < f_max {
        draw_above_nyquist(&mut chart, nyquist, f_max, lo, hi)?;
    }
    let top = nyquist.min(f_max);
    let mut f = Vec::new();
    let mut a = Vec::new();
    for (fi, ai) in p.spectrum.frequency_hz.iter().zip(&p.spectrum.amplitude) {
        if *fi > top {
            break;
        }
        f.push(*fi);
        a.push(ai.max(lo));
    }
    let columns = chart.plotting_area().dim_in_pixel().0 as usize;
    chart.draw_series(LineSeries::new(
        min_max_envelope(&f, &a, (0.0, f_max), columns),
        // Width 1: plotters joins wide polylines with mitres, which overshoot at sharp spikes.
        p.colour.stroke_width(1),
    ))?;
    Ok(())
}

/// Greys the band from Nyquist to the axis end and labels the Nyquist line.
fn draw_above_nyquist<X, Y>(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<X, Y>>,
    nyquist: f64,
    f_max: f64,
    lo: f64,
    hi: f64,
) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart.draw_series(once(Rectangle::new(
        [(nyquist, lo), (f_max, hi)],
        NO_DATA.filled(),
    )))?;
    chart.draw_series(DashedLineSeries::new(
        [(nyquist, lo), (nyquist, hi)],
        10,
        5,
        MUTED.stroke_width(2),
    ))?;
    chart.draw_series(once(
        EmptyElement::at((nyquist, hi))
            + Text::new(
                format!("Nyquist {} Hz: no data above", tick(nyquist.round())),
                (6, 8),
                anchored(text(TICK_PX).color(&MUTED), HPos::Left, VPos::Top),
            ),
    ))?;
    Ok(())
}

/// A spectrogram against time or position, with its colour bar.
pub(crate) struct SpectrogramPanel<'a> {
    pub title: String,
    pub x_desc: &'a str,
    pub spectrogram: &'a Spectrogram,
    /// Maps a time in seconds since the first sample to the x axis (time or position).
    pub x_of_time: &'a dyn Fn(f64) -> f64,
    pub x_range: (f64, f64),
    /// Time of the last sample, s since the first: where the last cell ends.
    pub duration_s: f64,
    /// Top of the frequency axis, Hz (at most the Nyquist frequency: nothing is drawn above it).
    pub max_frequency_hz: f64,
    /// Colour scale, dB: `lo` maps to the dark end, `hi` to the bright end.
    pub db_range: (f64, f64),
    pub colour_bar_desc: &'a str,
}

/// Draws a spectrogram into `rect` of `root`: the plot, with the same margins as the series
/// panels so its x axis lines up with theirs, and a horizontal colour bar under it.
pub(crate) fn draw_spectrogram(root: &Area, rect: Rect, p: &SpectrogramPanel) -> DrawResult {
    let plot_area = sub_area(
        root,
        Rect {
            height: rect.height - COLOUR_BAR_STRIP,
            ..rect
        },
    );
    let (x0, x1) = p.x_range;
    let f_max = p.max_frequency_hz;
    let (db_lo, db_hi) = p.db_range;
    let title_width = rect.width.saturating_sub(2 * CHART_MARGIN);
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(CHART_MARGIN)
        .caption(
            fit(&p.title, PANEL_TITLE_PX, title_width),
            text(PANEL_TITLE_PX),
        )
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x0..x1, 0.0..f_max)?;

    let s = p.spectrogram;
    // Each cell runs from midpoint to midpoint between frame centres; the cells tile the record.
    let edges = s.cell_edges_s(p.duration_s);
    let df = s.frequency_hz.get(1).copied().unwrap_or(f_max);
    let shown_bins = s
        .frequency_hz
        .iter()
        .take_while(|f| **f - df / 2.0 < f_max)
        .count();
    let mut cells = Vec::with_capacity(edges.len() * shown_bins);
    for (i, &(ta, tb)) in edges.iter().enumerate() {
        let (xa, xb) = ((p.x_of_time)(ta), (p.x_of_time)(tb));
        let frame = s.frame(i);
        for (k, f) in s.frequency_hz.iter().take(shown_bins).enumerate() {
            let fa = (f - df / 2.0).max(0.0);
            let fb = (f + df / 2.0).min(f_max);
            let level = (frame[k] - db_lo) / (db_hi - db_lo);
            cells.push(Rectangle::new(
                [(xa, fa), (xb, fb)],
                viridis(level).filled(),
            ));
        }
    }
    chart.draw_series(cells)?;
    // The mesh goes on top so the axes stay crisp over the cells; grid lines would clutter.
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(p.x_desc)
        .y_desc("Frequency (Hz)")
        .label_style(text(TICK_PX))
        .axis_desc_style(text(AXIS_DESC_PX))
        .x_labels(9)
        .y_labels(7)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;

    // Colour bar: under the plot, right-aligned with it, its name to the left.
    let (px, _) = chart.plotting_area().get_pixel_range();
    let strip_y = rect.bottom() - COLOUR_BAR_STRIP;
    let bar_x = (px.start.max(0) as u32 + COLOUR_BAR_NAME_ROOM).min(px.end.max(0) as u32);
    let bar_area = sub_area(
        root,
        Rect {
            x: bar_x,
            y: strip_y + 4,
            width: (px.end.max(0) as u32).saturating_sub(bar_x).max(1),
            height: COLOUR_BAR_HEIGHT + COLOUR_BAR_LABELS,
        },
    );
    root.draw(&Text::new(
        p.colour_bar_desc.to_string(),
        (px.start, (strip_y + 4 + COLOUR_BAR_HEIGHT / 2) as i32),
        anchored(text(AXIS_DESC_PX), HPos::Left, VPos::Center),
    ))?;
    draw_colour_bar(&bar_area, db_lo, db_hi)
}

/// A horizontal viridis bar from `lo` (left) to `hi` (right) with dB ticks under it.
fn draw_colour_bar(area: &Area, lo: f64, hi: f64) -> DrawResult {
    let mut bar = ChartBuilder::on(area)
        .x_label_area_size(COLOUR_BAR_LABELS)
        .build_cartesian_2d(lo..hi, 0.0..1.0)?;
    let step = (hi - lo) / COLOUR_BAR_STEPS as f64;
    bar.draw_series((0..COLOUR_BAR_STEPS).map(|i| {
        let a = lo + i as f64 * step;
        Rectangle::new(
            [(a, 0.0), (a + step, 1.0)],
            viridis((i as f64 + 0.5) / COLOUR_BAR_STEPS as f64).filled(),
        )
    }))?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_y_axis()
        .label_style(text(TICK_PX))
        .x_labels(7)
        .x_label_formatter(&|v| tick(*v))
        .draw()?;
    Ok(())
}
