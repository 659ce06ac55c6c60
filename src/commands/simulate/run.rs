//! `weldcheck simulate --welds`: a whole run with many welds, its record streamed to the file
//! as it is made. Also used by `generate --runs`.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use weldcheck_record::{AtomicFile, Record, push_row, record_to_string};
use weldcheck_solver::irregularity::UniformProfile;
use weldcheck_solver::window::{RunPlan, plan};
use weldcheck_solver::{ParamError, RunParams, RunSpec, RunSummary, SolverError, ValidParams, Weld, WeldRail, simulate_run};

use crate::error::CliError;

/// The columns of a welds file, in order.
pub const WELDS_HEADER: &str = "position_m,rail,height_mm,wavelength_m";

/// Where a run's welds and length came from, to name them in an error: a welds file's lines
/// or the config's `welds` list; the config or the --run-length flag.
#[derive(Clone, Debug)]
pub struct WeldSource {
    pub welds: WeldOrigin,
    /// The file that gave `run_length_m`; `None`: the --run-length flag.
    pub length: Option<PathBuf>,
}

#[derive(Clone, Debug)]
pub enum WeldOrigin {
    File { path: PathBuf, lines: Vec<usize> },
    Config(PathBuf),
    /// A run without welds.
    None,
}

impl WeldSource {
    /// A parameter error about the run as one line naming its file and line (or flag).
    pub fn error(&self, e: &ParamError) -> CliError {
        let name = e.name().unwrap_or("");
        if name == "run_length_m" {
            return match &self.length {
                Some(path) => CliError::file(path, e.detail()),
                None => CliError::Usage(format!("--run-length: {}", e.detail())),
            };
        }
        let index = name.strip_prefix("welds[").and_then(|r| r.split(']').next()).and_then(|i| i.parse::<usize>().ok());
        match (&self.welds, index) {
            (WeldOrigin::File { path, lines }, Some(i)) if i < lines.len() => {
                let field = name.split("].").nth(1).unwrap_or(name);
                let detail = e.detail().replacen(name, field, 1);
                CliError::file(path, format!("line {}: {detail}", lines[i]))
            }
            (WeldOrigin::File { path, .. } | WeldOrigin::Config(path), _) => CliError::file(path, e.detail()),
            (WeldOrigin::None, _) => CliError::Usage(e.to_string()),
        }
    }
}

/// Whether a config file holds a run's keys (`welds`, `run_length_m`); an unreadable file is
/// left to the reader that reports it.
pub fn config_has_run(path: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(path) else { return false };
    let is_json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let keys: Vec<String> = if is_json {
        serde_json::from_str::<serde_json::Value>(&text).ok().and_then(|v| v.as_object().map(|m| m.keys().cloned().collect())).unwrap_or_default()
    } else {
        toml::from_str::<toml::Table>(&text).map(|t| t.keys().cloned().collect()).unwrap_or_default()
    };
    keys.iter().any(|k| k == "welds" || k == "run_length_m")
}

/// What a config file adds for a run: its `[[welds]]` list and `run_length_m`.
#[derive(Clone, Debug, Default)]
pub struct RunConfig {
    pub welds: Vec<Weld>,
    pub run_length_m: Option<f64>,
}

/// A config file that may describe a run: the run's keys (`welds`, `run_length_m`) taken out,
/// the rest read as the pass's parameters (unknown keys refused as before).
pub fn read_run_config(path: &Path) -> Result<(RunParams, RunConfig), CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| CliError::file(path, format!("cannot read: {e}")))?;
    let is_json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let bad = |e: String| CliError::file(path, one_line(&e));
    let mut value: serde_json::Value = if is_json {
        serde_json::from_str(&text).map_err(|e| bad(format!("line {}: {e}", e.line())))?
    } else {
        let table: toml::Table = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
        serde_json::to_value(table).map_err(|e| bad(e.to_string()))?
    };
    let mut run = RunConfig::default();
    if let Some(map) = value.as_object_mut() {
        if let Some(w) = map.remove("welds") {
            run.welds = from_value(w, "welds").map_err(bad)?;
        }
        if let Some(l) = map.remove("run_length_m") {
            run.run_length_m = Some(l.as_f64().ok_or_else(|| bad(format!("run_length_m: expected a number of metres, found {l}")))?);
        }
    }
    let params: RunParams = from_value(value, "").map_err(bad)?;
    Ok((params, run))
}

/// `value` read as a `T`; an error names its key, `within` and the path below it
/// (`welds[2].rail: …`, `track.fastener_stiffness_n_per_m: …`): the JSON value a config is read
/// through has no lines to name, and serde_json's own error names neither.
fn from_value<T: serde::de::DeserializeOwned>(value: serde_json::Value, within: &str) -> Result<T, String> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let below = e.path().to_string();
        let key = match below.as_str() {
            "." => within.to_string(),
            b if within.is_empty() || b.starts_with('[') => format!("{within}{b}"),
            b => format!("{within}.{b}"),
        };
        if key.is_empty() { e.inner().to_string() } else { format!("{key}: {}", e.inner()) }
    })
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A welds file: a header naming the columns `position_m,rail,height_mm,wavelength_m` (in
/// that order; more columns after them, such as a manifest's `class`, are ignored), `#`
/// comment lines, then a row per weld. Returns the welds and each one's line.
pub fn read_welds(path: &Path) -> Result<(Vec<Weld>, Vec<usize>), CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| CliError::file(path, format!("cannot read: {e}")))?;
    let mut welds = Vec::new();
    let mut lines = Vec::new();
    let mut header_seen = false;
    for (i, raw) in text.trim_start_matches('\u{feff}').lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(|f| f.trim().trim_matches('"')).collect();
        let at = |why: String| CliError::file(path, format!("line {}: {why}", i + 1));
        if !header_seen {
            if fields.len() < 4 || fields[..4].join(",") != WELDS_HEADER {
                return Err(at(format!("expected the header `{WELDS_HEADER}`, found `{line}`")));
            }
            header_seen = true;
            continue;
        }
        let expected = "expected `position_m,rail,height_mm,wavelength_m` with rail left, right or both";
        if fields.len() < 4 {
            return Err(at(format!("{expected}, found `{line}`")));
        }
        let number = |k: usize, name: &str| {
            fields[k].parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| at(format!("{name} `{}` is not a number ({expected})", fields[k])))
        };
        let rail = match fields[1].to_ascii_lowercase().as_str() {
            "left" => WeldRail::Left,
            "right" => WeldRail::Right,
            "both" => WeldRail::Both,
            other => return Err(at(format!("rail `{other}`: expected left, right or both"))),
        };
        welds.push(Weld { position_m: number(0, "position_m")?, rail, height_mm: number(2, "height_mm")?, wavelength_m: number(3, "wavelength_m")? });
        lines.push(i + 1);
    }
    if !header_seen {
        return Err(CliError::file(path, format!("empty: expected the header `{WELDS_HEADER}` and a row per weld")));
    }
    Ok((welds, lines))
}

/// A welds file's text (the header, then a row per weld with its `extra` columns).
pub fn welds_text(welds: &[Weld], extra_header: &str, extra: &[String]) -> String {
    let mut text = String::from(WELDS_HEADER);
    if !extra_header.is_empty() {
        text.push(',');
        text.push_str(extra_header);
    }
    text.push('\n');
    for (k, w) in welds.iter().enumerate() {
        text.push_str(&format!("{},{},{},{}", w.position_m, w.rail.as_str(), w.height_mm, w.wavelength_m));
        if let Some(e) = extra.get(k) {
            text.push(',');
            text.push_str(e);
        }
        text.push('\n');
    }
    text
}

/// The run's roughness on both rails: one draw of `generate`'s ISO 3095 spectrum per rail
/// (left, then right) from generator stream `stream` of `seed`, over the whole run and its
/// run-up (from the wheel's start, [`weldcheck_solver::window::run_up_m`] before 0 m).
pub fn run_roughness(p: &ValidParams, seed: u64, stream: u64, length_m: f64) -> [Option<std::sync::Arc<UniformProfile>>; 2] {
    let mut rng = weldcheck_detect::synth::case_rng(seed, stream);
    let run_up_m = weldcheck_solver::window::run_up_m(p);
    [0, 1].map(|_| {
        Some(std::sync::Arc::new(UniformProfile {
            start_m: -run_up_m,
            step_m: weldcheck_detect::synth::ROUGHNESS_STEP_M,
            height_mm: weldcheck_detect::synth::iso3095_run_profile(&mut rng, -run_up_m, run_up_m + length_m),
        }))
    })
}

/// Checks a run and works out its plan, naming the welds' source on a bad weld.
pub fn checked_plan(p: &ValidParams, spec: &RunSpec, source: &WeldSource) -> Result<RunPlan, CliError> {
    spec.validate().map_err(|e| source.error(&e))?;
    plan(p, spec).map_err(|e| solver_error(e, source))
}

fn solver_error(e: SolverError, source: &WeldSource) -> CliError {
    match e {
        SolverError::Param(e) if e.name().is_some_and(|n| n.starts_with("welds[") || n == "run_length_m") => source.error(&e),
        SolverError::Param(e) => CliError::Usage(e.to_string()),
        e => CliError::from(e),
    }
}

/// Runs `spec`, streaming its record (with `header`'s metadata) to `out` when given: written
/// to a temporary file and renamed into place at the end, so the file is whole or absent.
/// `noise` adds to each ABA sample before it is written (a generated run's sensor).
pub fn stream_run(
    p: &ValidParams,
    spec: &RunSpec,
    source: &WeldSource,
    header: &Record,
    out: Option<&Path>,
    noise: &mut dyn FnMut(&mut [f64; 2]),
) -> Result<RunSummary, CliError> {
    let rate = p.numerics.sample_rate_hz;
    let accepted = weldcheck_record::MIN_ACCEPTED_SAMPLE_RATE_HZ..=weldcheck_record::MAX_ACCEPTED_SAMPLE_RATE_HZ;
    if out.is_some() && !accepted.contains(&rate) {
        return Err(CliError::Usage(format!(
            "--sample-rate {rate} Hz: a record is sampled at {} to {} Hz",
            weldcheck_record::MIN_ACCEPTED_SAMPLE_RATE_HZ,
            weldcheck_record::MAX_ACCEPTED_SAMPLE_RATE_HZ
        )));
    }
    let mut file = match out {
        Some(path) => {
            let mut f = BufWriter::with_capacity(1 << 20, AtomicFile::create(path)?);
            f.write_all(record_to_string(header).as_bytes()).map_err(|e| CliError::file(path, e))?;
            Some(f)
        }
        None => None,
    };
    let mut row = String::with_capacity(96);
    let mut sink = |s: &weldcheck_solver::Sample| -> std::io::Result<()> {
        let mut aba = s.aba;
        noise(&mut aba);
        if let Some(f) = file.as_mut() {
            row.clear();
            push_row(&mut row, s.time_s, &[aba[0], aba[1], s.force_n[0] * 1e-3, s.force_n[1] * 1e-3]);
            f.write_all(row.as_bytes())?;
        }
        Ok(())
    };
    let summary = simulate_run(p, spec, &mut sink).map_err(|e| match (e, out) {
        (SolverError::Output(io), Some(path)) => CliError::file(path, io),
        (e, _) => solver_error(e, source),
    })?;
    if let (Some(f), Some(path)) = (file, out) {
        let f = f.into_inner().map_err(|e| CliError::file(path, e.error()))?;
        f.commit()?;
    }
    Ok(summary)
}
