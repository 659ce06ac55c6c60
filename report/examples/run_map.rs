//! A run map of a generated run, its true welds as the events: to look at a realistic picture
//! before the scanner exists.
//!
//! ```text
//! weldcheck generate --runs 1 --run-length 500 --seed 7 --out runs
//! cargo run --release -p weldcheck-report --example run_map -- runs/run_000000.csv run_map.png
//! ```
//!
//! The welds file beside the record (`run_NNNNNN_welds.csv`, as `generate --runs` writes it)
//! gives the events: one per weld site, on the rails its rows name, labelled with the true
//! heights and class and the solver's max contact force on the site, and judged against the
//! study's force limit (170 kN) by that force. The four worst get detail panels of ±1 m.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use weldcheck_assess::assessment::Status;
use weldcheck_assess::study::FORCE_LIMIT_KN;
use weldcheck_record::{ReadOptions, Side, read_record};
use weldcheck_report::run_map::{DETAIL_PANELS, EnvelopeBuilder, status_rank};
use weldcheck_report::{EventDetail, EventRail, RunEvent, RunMap, draw_run_map, worst_events};

/// Half the length of track a detail panel shows, m.
const DETAIL_HALF_M: f64 = 1.0;

/// One row of a welds file.
struct WeldRow {
    position_m: f64,
    rail: String,
    height_mm: f64,
    class: String,
    event: usize,
    max_force_kn: f64,
}

fn read_welds(path: &Path) -> Result<Vec<WeldRow>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.starts_with('#') && !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| format!("{}: no header line", path.display()))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |name: &str| {
        names
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| format!("{}: no `{name}` column in the header", path.display()))
    };
    let (p, r, h, c, e, f) = (
        col("position_m")?,
        col("rail")?,
        col("height_mm")?,
        col("class")?,
        col("event")?,
        col("max_force_kn")?,
    );
    lines
        .map(|(i, line)| {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let at = |k: usize| {
                cells.get(k).copied().ok_or_else(|| {
                    format!(
                        "{}:{}: {} cells, expected {}",
                        path.display(),
                        i + 1,
                        cells.len(),
                        names.len()
                    )
                })
            };
            let num = |k: usize| -> Result<f64, String> {
                let s = at(k)?;
                s.parse::<f64>().map_err(|_| {
                    format!(
                        "{}:{}: `{s}` in column {} is not a number",
                        path.display(),
                        i + 1,
                        names[k]
                    )
                })
            };
            Ok(WeldRow {
                position_m: num(p)?,
                rail: at(r)?.to_string(),
                height_mm: num(h)?,
                class: at(c)?.to_string(),
                event: num(e)? as usize,
                max_force_kn: num(f)?,
            })
        })
        .collect()
}

/// One event per weld site: its rows' rails, heights, class and largest force.
fn events_of(welds: &[WeldRow], speed_ms: f64, t0: f64) -> Vec<RunEvent> {
    let mut sites: Vec<usize> = welds.iter().map(|w| w.event).collect();
    sites.dedup();
    sites
        .into_iter()
        .map(|site| {
            let rows: Vec<&WeldRow> = welds.iter().filter(|w| w.event == site).collect();
            let first = rows[0];
            let left = rows.iter().any(|w| w.rail == "left" || w.rail == "both");
            let right = rows.iter().any(|w| w.rail == "right" || w.rail == "both");
            let rail = match (left, right) {
                (true, false) => EventRail::Left,
                (false, true) => EventRail::Right,
                _ => EventRail::Both,
            };
            let force = rows.iter().map(|w| w.max_force_kn).fold(f64::MIN, f64::max);
            let heights = if rows.len() == 1 {
                let side = match rail {
                    EventRail::Left => " L",
                    EventRail::Right => " R",
                    EventRail::Both => "",
                };
                format!("{:+.2} mm{side}", first.height_mm)
            } else {
                rows.iter()
                    .map(|w| {
                        format!(
                            "{:+.2} {}",
                            w.height_mm,
                            if w.rail == "left" { "L" } else { "R" }
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(" / ")
                    + " mm"
            };
            let status = Some(if force > FORCE_LIMIT_KN {
                Status::Exceeds
            } else {
                Status::Ok
            });
            RunEvent {
                position_m: first.position_m,
                time_s: t0 + first.position_m / speed_ms,
                rail,
                status,
                rank: status_rank(status),
                severity: Some(force),
                label: format!("{heights} {}, {force:.0} kN", first.class),
                why: String::new(),
            }
        })
        .collect()
}

fn run(record_path: &Path, png: &Path) -> Result<(), String> {
    let record = read_record(record_path, &ReadOptions::default()).map_err(|e| e.to_string())?;
    let speed_kmh = record
        .speed_kmh
        .ok_or_else(|| format!("{}: the record gives no speed", record_path.display()))?;
    let speed_ms = speed_kmh / 3.6;
    let stem = record_path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("run");
    let welds_path = record_path.with_file_name(format!("{stem}_welds.csv"));
    let welds = read_welds(&welds_path)?;
    let t0 = record.time_s[0];
    let events = events_of(&welds, speed_ms, t0);

    let envelope = |side: Side| -> Result<_, String> {
        let Some(aba) = record.aba(side) else {
            return Ok(None);
        };
        let mut b = EnvelopeBuilder::default();
        for (t, a) in record.time_s.iter().zip(aba) {
            b.push((t - t0) * speed_ms, *a)
                .map_err(|e| format!("{}: {e}", record_path.display()))?;
        }
        Ok(Some(b.finish()))
    };
    let details = worst_events(&events, DETAIL_PANELS)
        .into_iter()
        .map(|i| {
            EventDetail::cut(
                i,
                events[i].time_s,
                DETAIL_HALF_M / speed_ms,
                &record.time_s,
                record.aba(Side::Left),
                record.aba(Side::Right),
            )
        })
        .collect();
    let map = RunMap {
        name: record_path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        speed_kmh,
        speed_assumed: false,
        left: envelope(Side::Left)?,
        right: envelope(Side::Right)?,
        events,
        details,
        notes: vec![format!(
            "Events: the run's true welds ({}), judged by the solver's max contact force against the study's {FORCE_LIMIT_KN:.0} kN.",
            welds_path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        )],
    };
    draw_run_map(png, &map).map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let [record, png] = args.as_slice() else {
        eprintln!(
            "usage: run_map RUN.csv OUT.png (the welds file RUN_welds.csv lies beside RUN.csv)"
        );
        return ExitCode::from(2);
    };
    match run(record, png) {
        Ok(()) => {
            println!("wrote {}", png.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("run_map: {e}");
            ExitCode::FAILURE
        }
    }
}
