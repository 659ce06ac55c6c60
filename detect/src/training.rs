//! Reading a generated training set: its manifest(s) and records, into labelled samples.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use weldcheck_record::{ReadOptions, read_record};

use crate::error::DetectError;
use crate::evaluate::RecordInfo;
use crate::features::matched::{Example, FilterBank, Trace};
use crate::features::{extract, matched_input, set_matched};
use crate::impact::ImpactOptions;
use crate::label::{Class, DefectSide, Label};
use crate::model::Sample;

/// The manifest files of a set: `manifest.csv`, or else every `manifest_K_of_N.csv` (shards).
pub fn manifest_files(dir: &Path) -> Result<Vec<PathBuf>, DetectError> {
    let single = dir.join("manifest.csv");
    if single.is_file() {
        return Ok(vec![single]);
    }
    let rd = std::fs::read_dir(dir).map_err(|e| DetectError::Training(format!("{}: cannot read folder: {e}", dir.display())))?;
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("manifest_") && n.ends_with(".csv")))
        .collect();
    v.sort();
    if v.is_empty() {
        return Err(DetectError::Training(format!("{}: no manifest.csv or manifest_K_of_N.csv, expected a folder made by weldcheck generate", dir.display())));
    }
    Ok(v)
}

/// One manifest row.
#[derive(Clone, Debug)]
pub struct Row {
    pub file: String,
    pub label: Label,
    pub delta_mm: [f64; 2],
    pub lambda_m: [f64; 2],
    pub speed_kmh: f64,
}

/// Reads the manifest rows of a set, sorted by file name.
pub fn read_manifest(dir: &Path) -> Result<Vec<Row>, DetectError> {
    let mut rows = Vec::new();
    for m in manifest_files(dir)? {
        let text = std::fs::read_to_string(&m).map_err(|e| DetectError::Training(format!("{}: {e}", m.display())))?;
        for (ln, line) in text.lines().enumerate().skip(1) {
            if line.trim().is_empty() {
                continue;
            }
            let bad = |what: &str| DetectError::Training(format!("{}:{}: {what}", m.display(), ln + 1));
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != 10 {
                return Err(bad(&format!("{} fields, expected 10", f.len())));
            }
            let num = |i: usize| f[i].trim().parse::<f64>().map_err(|_| bad(&format!("field {} {:?} is not a number", i + 1, f[i])));
            let class = Class::parse(f[1]).ok_or_else(|| bad(&format!("class {:?} unknown", f[1])))?;
            let side = DefectSide::parse(f[2]).ok_or_else(|| bad(&format!("side {:?} unknown", f[2])))?;
            let label = Label { class, side };
            if label.index().is_none() {
                return Err(bad(&format!("class {class} with side {side} is not a valid pair")));
            }
            rows.push(Row { file: f[0].to_string(), label, delta_mm: [num(3)?, num(4)?], lambda_m: [num(5)?, num(6)?], speed_kmh: num(7)? });
        }
    }
    rows.sort_by(|a, b| a.file.cmp(&b.file));
    Ok(rows)
}

/// What the matched filters need of a training record.
pub struct MatchedInput {
    pub trace: Trace,
    pub speed_kmh: f64,
    /// Track positions from the record's first sample, m: the impact the features were cut
    /// around, and the weld centre (the record's `weld_time_s`; None where absent).
    pub impact_m: f64,
    pub weld_m: Option<f64>,
}

/// One record of a set, read for training.
pub struct Loaded {
    pub file: String,
    pub sample: Sample,
    pub info: RecordInfo,
    pub matched: Option<MatchedInput>,
}

/// Reads every record of a set, its features (the matched filters' still missing: a model's
/// filters fill them, [`apply_filters`]) and what the matched filters need, with what each
/// record was made with (speed from the manifest, sensor noise from the record's
/// `label.noise_rms_mps2`; NaN where absent), in parallel; sorted by file.
pub fn load_set_full(dir: &Path, opts: &ImpactOptions) -> Result<Vec<Loaded>, DetectError> {
    let rows = read_manifest(dir)?;
    rows.par_iter()
        .map(|row| {
            let rec = read_record(&dir.join(&row.file), &ReadOptions::default())?;
            let f = extract(&rec, opts)?;
            let noise_rms = rec.meta("label.noise_rms_mps2").and_then(|v| v.trim().parse().ok()).unwrap_or(f64::NAN);
            let info = RecordInfo { speed_kmh: row.speed_kmh, noise_rms };
            let matched = matched_input(&rec, &f).map(|(trace, speed_kmh, impact_m)| {
                let weld_m = rec
                    .meta("weld_time_s")
                    .and_then(|v| v.trim().parse::<f64>().ok())
                    .filter(|t| t.is_finite())
                    .map(|t| (t - rec.time_s[0]) * speed_kmh / 3.6);
                MatchedInput { trace, speed_kmh, impact_m, weld_m }
            });
            let sample = Sample { values: f.values, label: row.label, delta_mm: row.delta_mm, lambda_m: row.lambda_m };
            Ok(Loaded { file: row.file.clone(), sample, info, matched })
        })
        .collect()
}

/// Fits the matched filters on loaded training records.
pub fn fit_filters(loaded: &[Loaded]) -> Result<FilterBank, DetectError> {
    let examples: Vec<Example> = loaded
        .iter()
        .filter_map(|l| {
            l.matched.as_ref().map(|m| Example {
                trace: &m.trace,
                speed_kmh: m.speed_kmh,
                delta_mm: l.sample.delta_mm,
                lambda_m: l.sample.lambda_m,
                weld_m: m.weld_m,
            })
        })
        .collect();
    FilterBank::fit(&examples)
}

/// Fills the matched filters' features of loaded records from `bank`.
pub fn apply_filters(loaded: &mut [Loaded], bank: &FilterBank) {
    loaded.par_iter_mut().for_each(|l| {
        if let Some(m) = &l.matched {
            set_matched(&mut l.sample.values, &bank.features(&m.trace, m.speed_kmh, m.impact_m));
        }
    });
}
