//! `weldcheck evaluate --runs DIR`: score the scan on labelled whole runs made by `generate
//! --runs`. Each run's events (as `detect` finds them) are matched to its welds file's weld
//! sites: a site with a weld on either rail is found when an event lies within
//! [`MATCH_M`] of it (each event matched once, nearest first). Reported: the found rate by
//! weld height (|δ| ≥ 0.1 mm, 0.05–0.1 mm, below), false events per km of weld-free track
//! (events farther than [`MATCH_M`] from every site), events on smooth sites, the position
//! error, and the class and side accuracy of the found events.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use weldcheck_assess::Calibration;
use weldcheck_detect::Model;
use weldcheck_detect::label::{Class, DefectSide};
use weldcheck_detect::scan::ScanOptions;

use crate::commands::detect::{Detected, judge_record};
use crate::commands::events;
use crate::error::CliError;

/// An event matches a weld site within this distance of its centre, m.
pub const MATCH_M: f64 = 0.3;

/// Height bins of the found rate, mm: [lo, hi).
pub const HEIGHT_BINS_MM: [(f64, f64); 3] = [(0.1, f64::INFINITY), (0.05, 0.1), (0.0, 0.05)];

/// One weld site of a run's welds file: every rail's weld at one position.
#[derive(Clone, Debug, PartialEq)]
pub struct Site {
    pub position_m: f64,
    pub class: Class,
    /// Signed height per rail [left, right], mm.
    pub height_mm: [f64; 2],
    /// Weld length per rail [left, right], m (0 on a rail without a weld).
    pub wavelength_m: [f64; 2],
    /// The welds file's rows with the solver's max force over the weld's passage (its
    /// `max_force_kn` column; none without it).
    pub forces: Vec<RowForce>,
}

/// One row of a welds file with the solver's force: its rails (a `both` row's force is the
/// larger of the two), its signed height (mm) and the max force over the passage (kN).
#[derive(Clone, Debug, PartialEq)]
pub struct RowForce {
    pub rails: Vec<usize>,
    pub height_mm: f64,
    pub max_force_kn: f64,
}

impl Site {
    /// The larger |δ| of its rails, mm.
    pub fn height(&self) -> f64 {
        self.height_mm[0].abs().max(self.height_mm[1].abs())
    }

    /// The side the labels name: both for convex and concave, the weld's rail for one-sided,
    /// the convex rail for mixed, none for smooth.
    pub fn side(&self) -> DefectSide {
        let [l, r] = self.height_mm;
        match self.class {
            Class::Smooth => DefectSide::None,
            Class::Convex | Class::Concave => DefectSide::Both,
            Class::OneSidedConvex | Class::OneSidedConcave => {
                if l.abs() >= r.abs() {
                    DefectSide::Left
                } else {
                    DefectSide::Right
                }
            }
            Class::Mixed => {
                if l > r {
                    DefectSide::Left
                } else {
                    DefectSide::Right
                }
            }
        }
    }
}

/// Reads a run's welds file (`position_m,rail,height_mm,wavelength_m,class,event,…`) into its
/// sites, by event number.
pub fn read_sites(path: &Path) -> Result<Vec<Site>, CliError> {
    read_sites_with(path, false)
}

/// [`read_sites`], refusing a welds file without the solver's `max_force_kn` (runs made before
/// `generate --runs` wrote it) where `forces` are asked for.
pub fn read_sites_with(path: &Path, forces: bool) -> Result<Vec<Site>, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| CliError::file(path, format!("cannot read: {e}")))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines.next().ok_or_else(|| CliError::file(path, "empty welds file"))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |name: &str| names.iter().position(|n| *n == name).ok_or_else(|| CliError::file(path, format!("no column {name}: expected a welds file of `generate --runs`")));
    let (pos, rail, height, class, event) = (col("position_m")?, col("rail")?, col("height_mm")?, col("class")?, col("event")?);
    let length = col("wavelength_m")?;
    let force = names.iter().position(|n| *n == "max_force_kn");
    if forces && force.is_none() {
        return Err(CliError::file(path, "no column max_force_kn: the solver's force at each weld, which `generate --runs` writes (remake the runs)"));
    }
    let mut sites: BTreeMap<u64, Site> = BTreeMap::new();
    for (i, line) in lines {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let bad = |what: &str| CliError::file(path, format!("line {}: {what}", i + 1));
        if f.len() != names.len() {
            return Err(bad(&format!("{} fields, expected {}", f.len(), names.len())));
        }
        let num = |j: usize| f[j].parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| bad(&format!("{}: not a number: {}", names[j], f[j])));
        let class = Class::parse(f[class]).ok_or_else(|| bad(&format!("class {}: not a defect class", f[class])))?;
        let k: u64 = f[event].parse().map_err(|_| bad(&format!("event {}: not a whole number", f[event])))?;
        let (h, l) = (num(height)?, num(length)?);
        let site = sites.entry(k).or_insert(Site { position_m: num(pos)?, class, height_mm: [0.0; 2], wavelength_m: [0.0; 2], forces: vec![] });
        let rails: &[usize] = match f[rail] {
            "left" => &[0],
            "right" => &[1],
            "both" => &[0, 1],
            other => return Err(bad(&format!("rail {other}: expected left, right or both"))),
        };
        for &r in rails {
            (site.height_mm[r], site.wavelength_m[r]) = (h, l);
        }
        if let Some(j) = force {
            site.forces.push(RowForce { rails: rails.to_vec(), height_mm: h, max_force_kn: num(j)? });
        }
    }
    Ok(sites.into_values().collect())
}

/// One run's row of `runs.csv`: the record, its welds file, its length and speed.
#[derive(Clone, Debug)]
pub struct RunRow {
    pub file: PathBuf,
    pub welds_file: PathBuf,
    pub length_m: f64,
    pub speed_kmh: f64,
}

/// Reads `DIR/runs.csv`.
pub fn read_runs(dir: &Path) -> Result<Vec<RunRow>, CliError> {
    let path = dir.join("runs.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| CliError::file(&path, format!("cannot read: {e} (expected a folder made by `generate --runs`)")))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines.next().ok_or_else(|| CliError::file(&path, "no header"))?;
    let names: Vec<&str> = header.split(',').collect();
    let col = |name: &str| names.iter().position(|n| *n == name).ok_or_else(|| CliError::file(&path, format!("no column {name}")));
    let (file, welds, length, speed) = (col("file")?, col("welds_file")?, col("length_m")?, col("speed_kmh")?);
    lines
        .map(|(i, line)| {
            let f: Vec<&str> = line.split(',').collect();
            let bad = || CliError::file(&path, format!("line {}: expected {} fields of numbers and names", i + 1, names.len()));
            if f.len() != names.len() {
                return Err(bad());
            }
            let num = |j: usize| f[j].parse::<f64>().map_err(|_| bad());
            Ok(RunRow { file: dir.join(f[file]), welds_file: dir.join(f[welds]), length_m: num(length)?, speed_kmh: num(speed)? })
        })
        .collect()
}

/// What one event of a run is, once matched.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunScore {
    /// Per height bin: weld sites, and those found.
    pub sites: [usize; 3],
    pub found: [usize; 3],
    /// Events matched to a smooth site.
    pub smooth_site_events: usize,
    /// Track without a weld site within MATCH_M, m.
    pub weld_free_m: f64,
    /// Event position − site position of each found site, m.
    pub position_errors_m: Vec<f64>,
    /// Found sites whose class and whose side the event named right.
    pub class_right: usize,
    pub side_right: usize,
    /// Found sites with |δ| ≥ 0.1 mm, and those of them judged (not `not-assessable`) whose class
    /// is right.
    pub judged: usize,
    pub judged_class_right: usize,
    /// Per found site's welded rail: event δ − true δ, mm.
    pub delta_errors_mm: Vec<f64>,
    /// The welded sites no event matched, in order along the run.
    pub missed: Vec<Site>,
    /// The false events (farther than [`MATCH_M`] from every site), in order along the run.
    pub false_list: Vec<FalseEvent>,
}

/// An event farther than [`MATCH_M`] from every weld site.
#[derive(Clone, Debug, PartialEq)]
pub struct FalseEvent {
    /// Its position, m (NaN without a speed or odometer).
    pub position_m: f64,
    pub class: Class,
    pub judged: bool,
    pub reasons: Vec<String>,
}

impl RunScore {
    fn add(&mut self, o: &RunScore) {
        for k in 0..3 {
            self.sites[k] += o.sites[k];
            self.found[k] += o.found[k];
        }
        self.smooth_site_events += o.smooth_site_events;
        self.weld_free_m += o.weld_free_m;
        self.position_errors_m.extend_from_slice(&o.position_errors_m);
        self.class_right += o.class_right;
        self.side_right += o.side_right;
        self.judged += o.judged;
        self.judged_class_right += o.judged_class_right;
        self.delta_errors_mm.extend_from_slice(&o.delta_errors_mm);
        self.missed.extend_from_slice(&o.missed);
        self.false_list.extend_from_slice(&o.false_list);
    }
}

/// Scores one run's events against its sites (see the module doc).
pub fn score_run(sites: &[Site], events: &[Detected], length_m: f64) -> RunScore {
    let mut s = RunScore { weld_free_m: (length_m - 2.0 * MATCH_M * sites.len() as f64).max(0.0), ..RunScore::default() };
    // Every (site, event) pair within MATCH_M, nearest first; each matched once.
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, site) in sites.iter().enumerate() {
        for (j, e) in events.iter().enumerate() {
            if let Some(p) = e.position_m {
                let d = (p - site.position_m).abs();
                if d <= MATCH_M {
                    pairs.push((d, i, j));
                }
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut site_event: Vec<Option<usize>> = vec![None; sites.len()];
    let mut event_used = vec![false; events.len()];
    for (_, i, j) in pairs {
        if site_event[i].is_none() && !event_used[j] {
            site_event[i] = Some(j);
            event_used[j] = true;
        }
    }
    for (i, site) in sites.iter().enumerate() {
        if site.class == Class::Smooth {
            s.smooth_site_events += usize::from(site_event[i].is_some());
            continue;
        }
        let bin = HEIGHT_BINS_MM.iter().position(|&(lo, hi)| site.height() >= lo && site.height() < hi).unwrap_or(2);
        s.sites[bin] += 1;
        let Some(j) = site_event[i] else {
            s.missed.push(site.clone());
            continue;
        };
        let e = &events[j];
        s.found[bin] += 1;
        s.position_errors_m.push(e.position_m.unwrap_or(f64::NAN) - site.position_m);
        for (k, d) in e.verdict.delta_mm().into_iter().enumerate() {
            if let Some(d) = d.filter(|_| site.height_mm[k] != 0.0) {
                s.delta_errors_mm.push(d - site.height_mm[k]);
            }
        }
        let class_right = e.verdict.label.class == site.class;
        s.class_right += usize::from(class_right);
        s.side_right += usize::from(e.verdict.label.side == site.side());
        if bin == 0 && e.verdict.status == weldcheck_detect::Judgement::Judged {
            s.judged += 1;
            s.judged_class_right += usize::from(class_right);
        }
    }
    // Events near no site at all: false.
    s.false_list = events
        .iter()
        .filter(|e| e.position_m.is_none_or(|p| sites.iter().all(|site| (p - site.position_m).abs() > MATCH_M)))
        .map(|e| FalseEvent {
            position_m: e.position_m.unwrap_or(f64::NAN),
            class: e.verdict.label.class,
            judged: e.verdict.status == weldcheck_detect::Judgement::Judged,
            reasons: e.verdict.reasons.iter().map(ToString::to_string).collect(),
        })
        .collect();
    s
}

/// The events `detect` gives on a run's record.
pub fn run_events(row: &RunRow, model: &Model, cal: &Calibration, opts: &ScanOptions) -> Result<Vec<Detected>, CliError> {
    let input = events::open(&row.file, &Default::default(), false)?;
    let judged = judge_record(input, opts, model, cal)?;
    Ok(judged.events)
}

/// A run's missed weld sites and false events, a line each (`evaluate --runs --list`).
pub fn listing(s: &RunScore) -> String {
    let mut out = String::new();
    for site in &s.missed {
        let ([l, r], [wl, wr]) = (site.height_mm, site.wavelength_m);
        out.push_str(&format!("    missed at {:.2} m: {}, δ {l:+.3} / {r:+.3} mm, λ {wl:.3} / {wr:.3} m (left / right)\n", site.position_m, site.class));
    }
    for e in &s.false_list {
        let status = if e.judged { "judged".to_string() } else { format!("not-assessable: {}", e.reasons.join(", ")) };
        out.push_str(&format!("    false event at {:.2} m: {}, {status}\n", e.position_m, e.class));
    }
    out
}

fn pct(n: usize, d: usize) -> String {
    if d == 0 { "-".into() } else { format!("{:.1} % ({n}/{d})", 100.0 * n as f64 / d as f64) }
}

/// Prints the report of the runs in `speeds` (km/h), and of all of them.
pub fn report(dir: &Path, model: &Model, speeds: (f64, f64), opts: &ScanOptions, list: bool) -> Result<(), CliError> {
    let runs = read_runs(dir)?;
    let cal = weldcheck_assess::shipped_calibration()?;
    use rayon::prelude::*;
    let scores: Vec<(RunRow, RunScore)> = runs
        .par_iter()
        .map(|row| {
            let sites = read_sites(&row.welds_file)?;
            let events = run_events(row, model, &cal, opts)?;
            Ok((row.clone(), score_run(&sites, &events, row.length_m)))
        })
        .collect::<Result<_, CliError>>()?;
    println!("evaluate --runs {}: {} runs", dir.display(), runs.len());
    println!("  {:>8} {:>7} {:>9} {:>9} {:>9} {:>6} {:>7}", "run", "km/h", "≥0.1 mm", "0.05–0.1", "<0.05", "false", "smooth");
    for (row, s) in &scores {
        let name = row.file.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        let f = |k: usize| format!("{}/{}", s.found[k], s.sites[k]);
        println!("  {:>8} {:>7.0} {:>9} {:>9} {:>9} {:>6} {:>7}", name, row.speed_kmh, f(0), f(1), f(2), s.false_list.len(), s.smooth_site_events);
        if list {
            print!("{}", listing(s));
        }
    }
    let total = |keep: &dyn Fn(&RunRow) -> bool| {
        let mut t = RunScore::default();
        let mut n = 0;
        for (row, s) in &scores {
            if keep(row) {
                t.add(s);
                n += 1;
            }
        }
        (t, n)
    };
    let (lo, hi) = speeds;
    for (title, (t, n)) in [
        (format!("runs at {lo:.0}–{hi:.0} km/h"), total(&|r| r.speed_kmh >= lo && r.speed_kmh <= hi)),
        ("all runs".to_string(), total(&|_| true)),
    ] {
        println!("{title}: {n} runs, {:.2} km of weld-free track", t.weld_free_m / 1000.0);
        println!("  found, |δ| ≥ 0.1 mm:      {}", pct(t.found[0], t.sites[0]));
        println!("  found, 0.05 ≤ |δ| < 0.1:  {}", pct(t.found[1], t.sites[1]));
        println!("  found, |δ| < 0.05 mm:     {}", pct(t.found[2], t.sites[2]));
        let km = t.weld_free_m / 1000.0;
        println!("  false events: {} ({:.2} per km of weld-free track); events on smooth weld sites: {}", t.false_list.len(), t.false_list.len() as f64 / km.max(1e-9), t.smooth_site_events);
        let e = &t.position_errors_m;
        if e.is_empty() {
            println!("  position error (event − weld centre): - (no weld found)");
        } else {
            let max = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let mean = e.iter().sum::<f64>() / e.len() as f64;
            let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
            println!("  position error (event − weld centre): mean {mean:+.3} m, rms {rms:.3} m, largest {max:.3} m");
        }
        let d = &t.delta_errors_mm;
        if d.is_empty() {
            println!("  δ error (event − truth, welded rails of found sites): - (no welded rail found)");
        } else {
            let mut abs: Vec<f64> = d.iter().map(|x| x.abs()).collect();
            abs.sort_by(f64::total_cmp);
            println!(
                "  δ error (event − truth, welded rails of found sites): mean {:+.3} mm, median |error| {:.3} mm over {} rails",
                d.iter().sum::<f64>() / d.len() as f64,
                abs[abs.len() / 2],
                d.len()
            );
        }
        let found: usize = t.found.iter().sum();
        println!("  found events: class right {}, side right {}", pct(t.class_right, found), pct(t.side_right, found));
        println!("  found |δ| ≥ 0.1 mm events judged (not not-assessable): {}, their class right {}", pct(t.judged, t.found[0]), pct(t.judged_class_right, t.judged));
    }
    Ok(())
}
