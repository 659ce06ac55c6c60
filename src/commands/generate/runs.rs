//! `weldcheck generate --runs N --run-length M`: labelled whole runs, many welds each, so a
//! scanner can be scored on them.
//!
//! Run *r* of set `seed` depends only on (seed, r). Its system (speed, fastener stiffness,
//! wheel load, sample rate, sensor noise and, unless `--fixed-system`, the vehicle and track
//! factors) is one case of `weldcheck_detect::synth` (stream [`stream`]`(r, 0)`); weld *k*'s
//! class, heights and lengths are another (stream `(r, k + 1)`, classes in the generator's
//! cycle); the roughness is `generate`'s ISO 3095 draw over the whole run. Welds lie
//! [`WELD_SPACING_M`] apart. Written per run: `run_NNNNNN.csv` (the record, streamed, noise
//! added) and `run_NNNNNN_welds.csv` (one row per rail of each weld: `position_m,rail,
//! height_mm,wavelength_m,class,event,max_force_kn`, readable by `simulate --welds`); and for
//! the set `runs.csv`, a row per run.

use std::fmt::Write as _;
use std::path::Path;

use rand::Rng;
use weldcheck_detect::synth::{self, Case};
use weldcheck_record::write_atomic;
use weldcheck_solver::params::RailProfile;
use weldcheck_solver::{RunParams, RunSpec, RunSummary, Weld, WeldRail};

use crate::commands::simulate::run::{WeldOrigin, WeldSource, run_roughness, stream_run, welds_text};
use crate::error::CliError;

/// The runs manifest's columns, in order.
pub const RUNS_HEADER: &str = "file,welds_file,length_m,speed_kmh,events,noise_rms_mps2,sample_rate_hz,fastener_stiffness_n_per_m,load_factor,max_force_left_kn,max_force_right_kn";

/// Distance between neighbouring welds of a generated run, m, drawn uniformly: continuous
/// welded rail is laid in factory-welded strings of 25 m (older) to 100 m (high-speed lines)
/// rails, with a weld at every joint.
pub const WELD_SPACING_M: (f64, f64) = (25.0, 100.0);
/// The first weld lies at least this far into the run, m, and the last at least
/// [`super::END_AFTER_WELD_M`] before its end, so every weld has the record a clip around it
/// has: the static start settles over the first metres, the analysis window needs 1 m after.
pub const FIRST_WELD_M: f64 = 5.0;

/// The generator stream of run `r`'s item `k` (0: the run's system, k ≥ 1: weld k − 1). The
/// top bit keeps runs' streams apart from a record set's (streams 0, 1, 2, …).
pub fn stream(r: u64, k: u64) -> u64 {
    (1 << 63) | (r << 24) | k
}

/// One event of a run: a weld site, its case (class, per-rail heights and lengths), and the
/// rows it gives in the welds file.
struct Event {
    position_m: f64,
    case: Case,
}

/// The weld sites of run `r`.
fn events(seed: u64, r: u64, length_m: f64) -> Vec<Event> {
    let mut rng = synth::case_rng(seed, stream(r, 0) | (1 << 62));
    let mut out = Vec::new();
    let mut at = FIRST_WELD_M + rng.gen_range(0.0..WELD_SPACING_M.1 - WELD_SPACING_M.0);
    while at <= length_m - super::END_AFTER_WELD_M {
        let case = synth::draw(seed, stream(r, out.len() as u64 + 1), false);
        out.push(Event { position_m: at, case });
        at += rng.gen_range(WELD_SPACING_M.0..=WELD_SPACING_M.1);
    }
    out
}

/// The parameters of run `r`: its case's system on `base`, no single weld.
fn run_base(case: &Case, fast: bool, base: &RunParams) -> RunParams {
    let mut p = super::run_params(case, fast, base);
    p.left = RailProfile::default();
    p.right = RailProfile::default();
    p
}

/// What one run wrote: its manifest row.
fn make_run(seed: u64, r: u64, length_m: f64, dir: &Path, fast: bool, vary_system: bool, base: &RunParams) -> Result<String, CliError> {
    let case = synth::draw(seed, stream(r, 0), vary_system);
    let params = run_base(&case, fast, base).validate().map_err(|e| CliError::Usage(format!("run {r}: {e}")))?;
    let events = events(seed, r, length_m);
    let mut welds = Vec::new();
    let mut extra = Vec::new();
    for (k, e) in events.iter().enumerate() {
        for w in super::pass::site_welds(&e.case, e.position_m) {
            welds.push(w);
            extra.push((e.case.class, k + 1));
        }
    }
    let spec = RunSpec { length_m, welds, roughness: run_roughness(&params, case.noise_seed, 1, length_m) };
    let name = format!("run_{r:06}");
    let welds_file = format!("{name}_welds.csv");
    let source = WeldSource { welds: WeldOrigin::File { path: dir.join(&welds_file), lines: (2..spec.welds.len() + 2).collect() }, length: None };
    let plan = crate::commands::simulate::run::checked_plan(&params, &spec, &source)?;
    let mut header = weldcheck_solver::window::run_header(&params, &plan, &spec);
    header.set_meta("source", "weldcheck generate --runs");
    header.set_meta("run.welds_file", &welds_file);
    header.set_meta("label.set_seed", seed);
    header.set_meta("label.run", r);
    header.set_meta("label.events", events.len());
    header.set_meta("label.noise_rms_mps2", case.noise_rms);
    header.set_meta("label.load_factor", case.load_factor);
    let mut rng = synth::case_rng(case.noise_seed, 0);
    let mut noise = |aba: &mut [f64; 2]| synth::add_noise(&mut aba[..], case.noise_rms, &mut rng);
    let file = format!("{name}.csv");
    let summary = stream_run(&params, &spec, &source, &header, Some(&dir.join(&file)), &mut noise)?;
    let extra: Vec<String> = spec
        .welds
        .iter()
        .zip(&extra)
        .map(|(w, (class, event))| format!("{class},{event},{}", weld_force_kn(&summary, w)))
        .collect();
    write_atomic(&dir.join(&welds_file), welds_text(&spec.welds, "class,event,max_force_kn", &extra).as_bytes())?;
    let s = &summary.whole;
    Ok(format!(
        "{file},{welds_file},{length_m},{},{},{},{},{},{},{},{}",
        params.speed_kmh,
        events.len(),
        case.noise_rms,
        params.numerics.sample_rate_hz,
        params.track.fastener_stiffness_n_per_m,
        case.load_factor,
        s.left.max_force_kn,
        s.right.max_force_kn
    ))
}

/// The max contact force on a weld's rail (the larger side for `both`) over its stretch, kN.
fn weld_force_kn(summary: &RunSummary, w: &Weld) -> f64 {
    let p = summary.welds.iter().find(|p| p.weld == *w).expect("every weld has its peaks");
    match w.rail {
        WeldRail::Left => p.left.max_force_kn,
        WeldRail::Right => p.right.max_force_kn,
        WeldRail::Both => p.left.max_force_kn.max(p.right.max_force_kn),
    }
}

/// Makes runs `0..count` of set `seed` into `dir` (in parallel, a run per thread) and writes
/// the manifest `runs.csv`; returns its path.
pub fn write_runs(
    seed: u64,
    count: u64,
    length_m: f64,
    dir: &Path,
    fast: bool,
    vary_system: bool,
    base: &RunParams,
    progress: &crate::progress::Progress,
) -> Result<std::path::PathBuf, CliError> {
    use rayon::prelude::*;
    let rows: Vec<String> = (0..count)
        .into_par_iter()
        .map(|r| {
            let row = make_run(seed, r, length_m, dir, fast, vary_system, base);
            progress.inc();
            row
        })
        .collect::<Result<_, CliError>>()?;
    let mut text = format!("# seed = {seed}\n# runs = {count}\n# run_length_m = {length_m}\n{RUNS_HEADER}\n");
    for row in rows {
        let _ = writeln!(text, "{row}");
    }
    let manifest = dir.join("runs.csv");
    write_atomic(&manifest, text.as_bytes())?;
    Ok(manifest)
}
