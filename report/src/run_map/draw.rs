//! Drawing a checked [`RunMap`] on its page.

use std::iter::once;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use weldcheck_assess::assessment::Status;
use weldcheck_record::Side;

use super::envelope::{column_extremes, joined};
use super::labels::{LabelRequest, LabelRoom, PlacedLabel, place_labels};
use super::{EventDetail, LABELLED_EVENTS, RunEvent, RunMap, RunMapLayout, worst_events};
use crate::style::HouseMesh;
use crate::caption::draw_caption;
use crate::decimate::min_max_envelope;
use crate::layout::Rect;
use crate::style::{
    AXIS_DESC_PX, Area, STATUS_NOT_ASSESSABLE, CHART_MARGIN, DrawResult, GRID_BOLD, MUTED, PANEL_TITLE_PX,
    TICK_PX, X_LABEL_AREA, Y_LABEL_AREA, anchored, bold, bold_width, draw_note, fit, padded,
    side_colour, side_colour_ref, status_colour, status_name, sub_area, text, text_width, tick,
};

/// Runs at least this long are drawn against km, shorter ones against m.
const KM_AXIS_FROM_M: f64 = 2000.0;
/// Label rows above the lanes.
const LABEL_ROWS: usize = 3;
/// Height of a label row, pixels.
const LABEL_ROW_HEIGHT: u32 = 26;
/// Text size of event labels.
const LABEL_PX: f64 = 14.0;
/// Padding inside a label's box, pixels.
const LABEL_PAD: u32 = 6;
/// Widest label box, pixels (longer labels are shortened with an ellipsis).
const LABEL_MAX_WIDTH: u32 = 460;
/// Farthest a label may sit from its event, pixels: a quarter of the plot.
const LABEL_MAX_SHIFT: u32 = 340;
/// Room between the lowest label row and the marker strip, where leaders slant to their
/// events, pixels.
const LEADER_GUTTER: u32 = 18;
/// Height of the marker strip above each lane, pixels.
const STRIP_HEIGHT: u32 = 20;
/// Room right of the plots (as the record report's charts have).
const RIGHT_MARGIN: u32 = 24;
/// Height of a detail panel's header row.
const DETAIL_HEADER: u32 = 34;

/// The caption lines under the title: the run's length, the event count, the worst event, then
/// the notes.
pub(super) fn caption_lines(map: &RunMap) -> Vec<String> {
    let (x0, x1) = x_extent(map);
    let km = x1 - x0 >= KM_AXIS_FROM_M;
    let mut facts = vec![
        format!("Length: {}", length_text(x1 - x0, km)),
        format!("Events: {}", map.events.len()),
    ];
    if let Some(&w) = worst_events(&map.events, 1).first() {
        let e = &map.events[w];
        facts.push(format!(
            "Worst: #{} at {}, {}, {}{}",
            w + 1,
            position_text(e.position_m, km),
            e.rail.name(),
            status_name(e.status),
            match e.full_label() {
                l if l.is_empty() => l,
                l => format!(": {l}"),
            }
        ));
    }
    crate::caption::caption_lines(&facts, &map.notes)
}

fn title(map: &RunMap) -> String {
    if map.speed_assumed {
        return format!("Run map — {} — speed unknown", map.name);
    }
    format!(
        "Run map — {} — {} km/h",
        map.name,
        tick(map.speed_kmh.round())
    )
}

/// The track positions the map spans, m: the envelopes and the events.
fn x_extent(map: &RunMap) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for env in [&map.left, &map.right].into_iter().flatten() {
        if let (Some(a), Some(b)) = (env.position_m.first(), env.position_m.last()) {
            lo = lo.min(*a);
            hi = hi.max(*b);
        }
    }
    for e in &map.events {
        lo = lo.min(e.position_m);
        hi = hi.max(e.position_m);
    }
    if lo > hi { (0.0, 1.0) } else { (lo, hi) }
}

/// `"312.4 m"` or `"km 12.345"`.
fn position_text(m: f64, km: bool) -> String {
    if km {
        format!("km {:.3}", m / 1000.0)
    } else {
        format!("{m:.1} m")
    }
}

fn length_text(m: f64, km: bool) -> String {
    if km {
        format!("{:.2} km", m / 1000.0)
    } else {
        format!("{m:.0} m")
    }
}

/// What the whole page shares: the x axis, the y scales, the ranking.
struct Page<'a> {
    map: &'a RunMap,
    x_range: (f64, f64),
    km: bool,
    aba_range: (f64, f64),
    /// Event indices of the labelled events, worst first.
    labelled: Vec<usize>,
}

impl<'a> Page<'a> {
    fn new(map: &'a RunMap) -> Page<'a> {
        let (x0, x1) = x_extent(map);
        let km = x1 - x0 >= KM_AXIS_FROM_M;
        let x_range = if x1 > x0 {
            (x0 - 0.005 * (x1 - x0), x1 + 0.005 * (x1 - x0))
        } else {
            padded(x0, x1, 0.0)
        };
        let peak = [&map.left, &map.right]
            .into_iter()
            .flatten()
            .flat_map(|e| e.min_ms2.iter().chain(&e.max_ms2))
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let top = if peak > 0.0 { 1.08 * peak } else { 1.0 };
        Page {
            map,
            x_range,
            km,
            aba_range: (-top, top),
            labelled: worst_events(&map.events, LABELLED_EVENTS),
        }
    }

    /// The number a labelled event is shown by: its number along the record (the index of
    /// [`RunMap::events`] plus one, as the text and JSON number events).
    fn number(&self, event: usize) -> Option<usize> {
        self.labelled.contains(&event).then_some(event + 1)
    }

    fn x_desc(&self) -> &'static str {
        if self.km {
            "Track position from the start of the record (km)"
        } else {
            "Track position from the start of the record (m)"
        }
    }

    fn x_tick(&self, v: f64) -> String {
        if self.km { tick(v / 1000.0) } else { tick(v) }
    }
}

pub(super) fn draw_page(root: &Area, map: &RunMap, layout: &RunMapLayout) -> DrawResult {
    draw_caption(root, layout.caption, &title(map), &caption_lines(map))?;
    let page = Page::new(map);
    let unlabelled = draw_overview(root, layout.overview, &page)?;
    draw_legend(root, layout.legend, map, &unlabelled)?;
    if map.details.is_empty() {
        let note = if map.events.is_empty() {
            "No weld events along this record.".to_string()
        } else {
            format!(
                "No detail panels for the {} events: the record's samples around them were not kept (a record read as a stream).",
                map.events.len()
            )
        };
        draw_note(&sub_area(root, layout.details[0]), "Worst events", &note)?;
    } else {
        let detail_range = detail_range(map);
        for (rect, detail) in layout.details.iter().zip(map.ranked_details()) {
            draw_detail(root, *rect, &page, detail, detail_range)?;
        }
    }
    Ok(())
}

/// A downward triangle marking an event at pixel `(x, top)`.
fn marker(x: i32, top: i32, half: i32, colour: RGBColor) -> Polygon<(i32, i32)> {
    Polygon::new(
        vec![(x - half, top), (x + half, top), (x, top + 2 * half)],
        colour.filled(),
    )
}

/// Events in drawing order: least urgent first, so the worst are drawn on top.
fn drawing_order(events: &[RunEvent]) -> Vec<usize> {
    let mut order = worst_events(events, events.len());
    order.reverse();
    order
}

/// The legend row: a marker and a count per status, the rails' colours, and what the numbers
/// mean (naming the events that found no room for a label).
fn draw_legend(root: &Area, rect: Rect, map: &RunMap, unlabelled: &[usize]) -> DrawResult {
    let y = rect.y as i32 + rect.height as i32 / 2;
    let mut x = rect.x as i32 + 4;
    root.draw(&Text::new(
        "Events:",
        (x, y),
        anchored(bold(AXIS_DESC_PX), HPos::Left, VPos::Center),
    ))?;
    x += bold_width("Events:", AXIS_DESC_PX) as i32 + 14;
    for status in [
        Some(Status::Exceeds),
        Some(Status::NotAssessable),
        Some(Status::Ok),
        None,
    ] {
        let n = map.events.iter().filter(|e| e.status == status).count();
        let colour = status_colour(status);
        root.draw(&marker(x + 7, y - 7, 7, colour))?;
        let label = format!("{} {n}", status_name(status));
        root.draw(&Text::new(
            label.clone(),
            (x + 20, y),
            anchored(text(AXIS_DESC_PX), HPos::Left, VPos::Center),
        ))?;
        x += 20 + text_width(&label, AXIS_DESC_PX) as i32 + 26;
    }
    x += 20;
    for side in Side::BOTH {
        let colour = side_colour(side);
        root.draw(&Rectangle::new(
            [(x, y - 6), (x + 26, y + 6)],
            colour.filled(),
        ))?;
        let label = format!("{} rail ABA envelope", side.as_str());
        root.draw(&Text::new(
            label.clone(),
            (x + 32, y),
            anchored(text(AXIS_DESC_PX), HPos::Left, VPos::Center),
        ))?;
        x += 32 + text_width(&label, AXIS_DESC_PX) as i32 + 26;
    }
    let mut key = if map.events.len() > LABELLED_EVENTS {
        format!("#n: event n; the {LABELLED_EVENTS} worst labelled")
    } else {
        "#n: event n along the record".to_string()
    };
    if !unlabelled.is_empty() {
        let numbers: Vec<String> = unlabelled.iter().map(|n| format!("#{n}")).collect();
        key = format!("{key}, no room for {}", numbers.join(", "));
    }
    root.draw(&Text::new(
        fit(&key, AXIS_DESC_PX, (rect.right() as i32 - x).max(0) as u32),
        (rect.right() as i32 - 4, y),
        anchored(text(AXIS_DESC_PX).color(&MUTED), HPos::Right, VPos::Center),
    ))?;
    Ok(())
}

/// Pixel geometry of one lane once its chart is built.
struct Lane {
    /// Plot area, pixels: x from `px.0` to `px.1`, y from `py.0` (top) to `py.1`.
    px: (i32, i32),
    py: (i32, i32),
    /// Top of its marker strip.
    strip_top: i32,
}

/// Draws the lanes, markers and labels; returns the event numbers whose label found no room.
fn draw_overview(
    root: &Area,
    rect: Rect,
    page: &Page,
) -> Result<Vec<usize>, Box<dyn std::error::Error + Send + Sync>> {
    let band = LABEL_ROWS as u32 * LABEL_ROW_HEIGHT + LEADER_GUTTER;
    let lanes_height = rect.height - band - X_LABEL_AREA;
    let lane_height = lanes_height / 2;
    let left_rect = Rect {
        y: rect.y + band,
        height: lane_height,
        ..rect
    };
    let right_rect = Rect {
        y: left_rect.bottom(),
        height: lanes_height - lane_height + X_LABEL_AREA,
        ..rect
    };
    let left = draw_lane(root, left_rect, page, Side::Left, false)?;
    let right = draw_lane(root, right_rect, page, Side::Right, true)?;
    let x_px = |x: f64| -> i32 {
        let (x0, x1) = page.x_range;
        left.px.0 + ((x - x0) / (x1 - x0) * (left.px.1 - left.px.0) as f64).round() as i32
    };

    // Markers, least urgent first.
    let events = &page.map.events;
    for i in drawing_order(events) {
        let e = &events[i];
        let colour = status_colour(e.status);
        let half = if e.status == Some(Status::Exceeds) {
            7
        } else {
            5
        };
        for side in e.rail.sides() {
            let lane = if *side == Side::Left { &left } else { &right };
            root.draw(&marker(
                x_px(e.position_m),
                lane.strip_top + 2,
                half,
                colour,
            ))?;
        }
    }

    // Labels of the worst events, with leaders down to their markers and guides through the lanes.
    let texts: Vec<String> = page
        .labelled
        .iter()
        .map(|&i| {
            let e = &events[i];
            let s = if e.label.is_empty() {
                format!("#{} {}", i + 1, position_text(e.position_m, page.km))
            } else {
                format!(
                    "#{} {}  {}",
                    i + 1,
                    position_text(e.position_m, page.km),
                    e.label
                )
            };
            fit(&s, LABEL_PX, LABEL_MAX_WIDTH - 2 * LABEL_PAD)
        })
        .collect();
    let requests: Vec<LabelRequest> = page
        .labelled
        .iter()
        .zip(&texts)
        .map(|(&i, t)| LabelRequest {
            anchor_x: x_px(events[i].position_m),
            width: text_width(t, LABEL_PX) + 2 * LABEL_PAD,
        })
        .collect();
    let room = LabelRoom {
        left: rect.x as i32,
        right: rect.right() as i32,
        rows: LABEL_ROWS,
        gap: 8,
        max_shift: LABEL_MAX_SHIFT,
        row_height: LABEL_ROW_HEIGHT,
    };
    let placed = place_labels(&requests, &room);
    let band_bottom = (rect.y + band - LEADER_GUTTER) as i32;
    // Guides first, so labels and markers stay on top.
    for (k, &i) in page.labelled.iter().enumerate() {
        if placed[k].is_some() {
            let x = x_px(events[i].position_m);
            dashed_vertical(
                root,
                x,
                left.py.0,
                right.py.1,
                status_colour(events[i].status).mix(0.55),
            )?;
        }
    }
    for (k, &i) in page.labelled.iter().enumerate().rev() {
        if let Some(p) = placed[k] {
            draw_label(
                root,
                &p,
                &texts[k],
                band_bottom,
                left.strip_top,
                events[i].status,
            )?;
        }
    }
    let mut unplaced: Vec<usize> = (0..placed.len())
        .filter(|&k| placed[k].is_none())
        .map(|k| page.labelled[k] + 1)
        .collect();
    unplaced.sort_unstable();
    Ok(unplaced)
}

/// Draws one lane: its marker strip's frame, the chart with the envelope; returns its geometry.
fn draw_lane(
    root: &Area,
    rect: Rect,
    page: &Page,
    side: Side,
    x_axis: bool,
) -> Result<Lane, Box<dyn std::error::Error + Send + Sync>> {
    let strip_top = rect.y as i32;
    let area = sub_area(
        root,
        Rect {
            y: rect.y + STRIP_HEIGHT,
            height: rect.height - STRIP_HEIGHT,
            ..rect
        },
    );
    let (x0, x1) = page.x_range;
    let (y0, y1) = page.aba_range;
    let mut chart = ChartBuilder::on(&area)
        .margin_left(CHART_MARGIN)
        .margin_right(RIGHT_MARGIN)
        .x_label_area_size(if x_axis { X_LABEL_AREA } else { 0 })
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let x_fmt = |v: &f64| page.x_tick(*v);
    let mut mesh = chart.configure_mesh();
    mesh.y_desc("ABA (m/s², up +)")
        .house_style()
        .x_labels(12)
        .y_labels(5)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&|v| tick(*v));
    if x_axis {
        mesh.x_desc(page.x_desc());
    }
    mesh.draw()?;
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let lane = Lane {
        px: (xr.start, xr.end),
        py: (yr.start, yr.end),
        strip_top,
    };
    // The marker strip: a faint band the width of the plot.
    root.draw(&Rectangle::new(
        [
            (lane.px.0, strip_top),
            (lane.px.1, strip_top + STRIP_HEIGHT as i32 - 2),
        ],
        RGBColor(248, 248, 248).filled(),
    ))?;
    chart.draw_series(once(PathElement::new(
        vec![(x0, 0.0), (x1, 0.0)],
        MUTED.stroke_width(1),
    )))?;
    let colour = side_colour(side);
    let name = format!("{} rail", if side == Side::Left { "Left" } else { "Right" });
    match page.map.envelope(side) {
        Some(env) => {
            let columns = (lane.px.1 - lane.px.0).max(1) as usize;
            for (c, cell) in joined(&column_extremes(env, page.x_range, columns))
                .into_iter()
                .enumerate()
            {
                if let Some((lo, hi)) = cell {
                    let x = x0 + (c as f64 + 0.5) / columns as f64 * (x1 - x0);
                    let top = chart.backend_coord(&(x, hi)).1;
                    let bottom = chart.backend_coord(&(x, lo)).1;
                    let px = lane.px.0 + c as i32;
                    root.draw(&PathElement::new(
                        vec![(px, top), (px, bottom)],
                        colour.stroke_width(1),
                    ))?;
                }
            }
        }
        None => {
            root.draw(&Text::new(
                format!("no {} ABA in this record", name.to_lowercase()),
                ((lane.px.0 + lane.px.1) / 2, lane.py.0 + (lane.py.1 - lane.py.0) / 3),
                anchored(text(AXIS_DESC_PX).color(&MUTED), HPos::Center, VPos::Center),
            ))?;
        }
    }
    let w = text_width(&name, AXIS_DESC_PX) as i32;
    root.draw(&Rectangle::new(
        [
            (lane.px.0 + 2, lane.py.0 + 2),
            (lane.px.0 + w + 14, lane.py.0 + 26),
        ],
        WHITE.mix(0.85).filled(),
    ))?;
    root.draw(&Text::new(
        name,
        (lane.px.0 + 8, lane.py.0 + 14),
        anchored(
            bold(AXIS_DESC_PX).color(side_colour_ref(side)),
            HPos::Left,
            VPos::Center,
        ),
    ))?;
    Ok(lane)
}

/// A vertical dashed line at pixel x from `top` to `bottom`.
fn dashed_vertical(root: &Area, x: i32, top: i32, bottom: i32, colour: RGBAColor) -> DrawResult {
    let mut y = top;
    while y < bottom {
        let end = (y + 6).min(bottom);
        root.draw(&PathElement::new(
            vec![(x, y), (x, end)],
            colour.stroke_width(1),
        ))?;
        y += 10;
    }
    Ok(())
}

/// A label's box in its row, its text, and its leader down to the marker strip at `strip_top`.
fn draw_label(
    root: &Area,
    p: &PlacedLabel,
    label: &str,
    band_bottom: i32,
    strip_top: i32,
    status: Option<Status>,
) -> DrawResult {
    let colour = status_colour(status);
    let row_bottom = band_bottom - p.row as i32 * LABEL_ROW_HEIGHT as i32;
    let (top, bottom) = (row_bottom - LABEL_ROW_HEIGHT as i32 + 3, row_bottom);
    let mid = (top + bottom) / 2;
    // Down through the rows below, then a slant across the gutter to the event.
    root.draw(&PathElement::new(
        vec![
            (p.leader_x, bottom),
            (p.leader_x, band_bottom),
            (p.anchor_x, strip_top + 2),
        ],
        colour.stroke_width(1),
    ))?;
    root.draw(&Rectangle::new(
        [(p.x, top), (p.right() - 1, bottom)],
        WHITE.filled(),
    ))?;
    root.draw(&Rectangle::new(
        [(p.x, top), (p.right() - 1, bottom)],
        colour.stroke_width(2),
    ))?;
    root.draw(&Text::new(
        label.to_string(),
        (p.x + LABEL_PAD as i32, mid),
        anchored(text(LABEL_PX), HPos::Left, VPos::Center),
    ))?;
    Ok(())
}

/// One y scale for every detail panel (symmetric about 0), so the events compare at a glance.
fn detail_range(map: &RunMap) -> (f64, f64) {
    let peak = map
        .details
        .iter()
        .flat_map(|d| d.aba_left_ms2.iter().chain(&d.aba_right_ms2))
        .flatten()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let top = if peak > 0.0 { 1.1 * peak } else { 1.0 };
    (-top, top)
}

fn draw_detail(
    root: &Area,
    rect: Rect,
    page: &Page,
    detail: &EventDetail,
    (y0, y1): (f64, f64),
) -> DrawResult {
    let e = &page.map.events[detail.event];
    let colour = status_colour(e.status);
    root.draw(&Rectangle::new(
        [
            (rect.x as i32, rect.y as i32),
            (rect.right() as i32 - 1, rect.bottom() as i32 - 1),
        ],
        colour.stroke_width(2),
    ))?;
    // Header: event number, place and rail in bold; the status as a coloured badge; the label.
    let head_y = rect.y as i32 + DETAIL_HEADER as i32 / 2 + 2;
    let mut x = rect.x as i32 + 10;
    let number = page
        .number(detail.event)
        .map(|n| format!("#{n}  "))
        .unwrap_or_default();
    let place = format!(
        "{number}{}, {}",
        position_text(e.position_m, page.km),
        e.rail.name()
    );
    root.draw(&Text::new(
        place.clone(),
        (x, head_y),
        anchored(bold(PANEL_TITLE_PX), HPos::Left, VPos::Center),
    ))?;
    x += bold_width(&place, PANEL_TITLE_PX) as i32 + 12;
    let badge = status_name(e.status).to_uppercase();
    let bw = bold_width(&badge, TICK_PX) as i32 + 14;
    root.draw(&Rectangle::new(
        [(x, head_y - 11), (x + bw, head_y + 11)],
        colour.filled(),
    ))?;
    root.draw(&Text::new(
        badge,
        (x + bw / 2, head_y),
        anchored(bold(TICK_PX).color(&WHITE), HPos::Center, VPos::Center),
    ))?;
    x += bw + 12;
    let room = (rect.right() as i32 - 10 - x).max(0) as u32;
    root.draw(&Text::new(
        fit(&e.label, AXIS_DESC_PX, room),
        (x, head_y),
        anchored(text(AXIS_DESC_PX), HPos::Left, VPos::Center),
    ))?;

    let area = sub_area(
        root,
        Rect {
            x: rect.x + 2,
            y: rect.y + DETAIL_HEADER,
            width: rect.width - 4,
            height: rect.height - DETAIL_HEADER - 2,
        },
    );
    let t_ms: Vec<f64> = detail
        .time_s
        .iter()
        .map(|t| (t - e.time_s) * 1000.0)
        .collect();
    let (x0, x1) = (t_ms[0], t_ms[t_ms.len() - 1]);
    let ms_per_m = 3600.0 / page.map.speed_kmh;
    let mut chart = ChartBuilder::on(&area)
        .margin(CHART_MARGIN)
        .margin_right(RIGHT_MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(format!(
            "Time from the event (ms; 1 m = {} ms)",
            tick((ms_per_m * 10.0).round() / 10.0)
        ))
        .y_desc("ABA (m/s², up +)")
        .house_style()
        .x_labels(9)
        .y_labels(6)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    chart.draw_series(once(PathElement::new(
        vec![(x0, 0.0), (x1, 0.0)],
        MUTED.stroke_width(1),
    )))?;
    if x0 <= 0.0 && x1 >= 0.0 {
        chart.draw_series(DashedLineSeries::new(
            [(0.0, y0), (0.0, y1)],
            8,
            5,
            colour.mix(0.8).stroke_width(1),
        ))?;
    }
    let columns = chart.plotting_area().dim_in_pixel().0 as usize;
    for (side, channel) in [
        (Side::Left, &detail.aba_left_ms2),
        (Side::Right, &detail.aba_right_ms2),
    ] {
        if let Some(aba) = channel {
            let c = side_colour(side);
            chart
                .draw_series(LineSeries::new(
                    min_max_envelope(&t_ms, aba, (x0, x1), columns),
                    c.stroke_width(1),
                ))?
                .label(format!("{} rail", side.as_str()))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(GRID_BOLD)
        .label_font(text(TICK_PX))
        .draw()?;
    // Why it is not assessable, in its status colour at the plot's top left (the header has
    // no room for it beside the label).
    if !e.why.is_empty() {
        let (px, py) = chart.plotting_area().get_base_pixel();
        // Room up to the legend, about 200 px wide at the top right.
        let room = (rect.right() as i32 - px - 200).max(0) as u32;
        let why = fit(&format!("not assessable: {}", e.why), TICK_PX, room);
        let w = bold_width(&why, TICK_PX) as i32;
        root.draw(&Rectangle::new([(px + 3, py + 3), (px + w + 13, py + 25)], WHITE.mix(0.85).filled()))?;
        root.draw(&Text::new(
            why,
            (px + 8, py + 14),
            anchored(bold(TICK_PX).color(&STATUS_NOT_ASSESSABLE), HPos::Left, VPos::Center),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_title_gives_the_speed_only_where_the_record_gives_one() {
        let mut map = RunMap { name: "r.csv".into(), speed_kmh: 300.0, speed_assumed: false, left: None, right: None, events: vec![], details: vec![], notes: vec![] };
        assert_eq!(title(&map), "Run map — r.csv — 300 km/h");
        map.speed_assumed = true;
        assert_eq!(title(&map), "Run map — r.csv — speed unknown");
    }
}
