//! The reference results to fit: a CSV file of
//! `speed_kmh,left_weld_mm,right_weld_mm,wavelength_m,side,quantity,value[,weight]`, one row a
//! peak of one side of one pass.

use std::path::{Path, PathBuf};

use serde::Serialize;
use weldcheck_record::excerpt;
use weldcheck_solver::{RunParams, SideSummary, Summary};

use super::error::FitError;

/// The columns every targets file has, in any order.
pub const REQUIRED: [&str; 7] = ["speed_kmh", "left_weld_mm", "right_weld_mm", "wavelength_m", "side", "quantity", "value"];
/// The optional column: the row's weight in the misfit (blank or absent: 1).
pub const WEIGHT: &str = "weight";

/// A per-side peak of the solver's summary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Maximum contact force, kN.
    MaxForceKn,
    /// Maximum upward ABA, m/s².
    MaxUpAba,
    /// Maximum downward ABA (a positive magnitude), m/s².
    MaxDownAba,
}

impl Quantity {
    fn parse(s: &str) -> Option<Quantity> {
        match s {
            "max_force_kn" => Some(Quantity::MaxForceKn),
            "max_up_aba" => Some(Quantity::MaxUpAba),
            "max_down_aba" => Some(Quantity::MaxDownAba),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Quantity::MaxForceKn => "max_force_kn",
            Quantity::MaxUpAba => "max_up_aba",
            Quantity::MaxDownAba => "max_down_aba",
        }
    }

    pub fn of(self, s: &SideSummary) -> f64 {
        match self {
            Quantity::MaxForceKn => s.max_force_kn,
            Quantity::MaxUpAba => s.max_up_aba,
            Quantity::MaxDownAba => s.max_down_aba,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub fn of(self, s: &Summary) -> &SideSummary {
        match self {
            Side::Left => &s.left,
            Side::Right => &s.right,
        }
    }
}

/// One pass: what a target row sets on the base parameters (a cosine weld of length λ on both
/// rails).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Case {
    pub speed_kmh: f64,
    pub left_weld_mm: f64,
    pub right_weld_mm: f64,
    pub wavelength_m: f64,
}

impl Case {
    pub fn apply(&self, p: &mut RunParams) {
        p.speed_kmh = self.speed_kmh;
        p.left.weld_mm = self.left_weld_mm;
        p.right.weld_mm = self.right_weld_mm;
        p.left.wavelength_m = self.wavelength_m;
        p.right.wavelength_m = self.wavelength_m;
    }

    fn same(&self, o: &Case) -> bool {
        let bits = |c: &Case| [c.speed_kmh, c.left_weld_mm, c.right_weld_mm, c.wavelength_m].map(f64::to_bits);
        bits(self) == bits(o)
    }
}

/// The parameters each case sets: they cannot be freed.
pub const CASE_PARAMS: [&str; 5] = ["speed_kmh", "left.weld_mm", "right.weld_mm", "left.wavelength_m", "right.wavelength_m"];

/// One row.
#[derive(Clone, Debug)]
pub struct Target {
    /// Line in the file (1 = the header).
    pub line: u64,
    /// Index into [`Targets::cases`].
    pub case: usize,
    pub side: Side,
    pub quantity: Quantity,
    pub value: f64,
    pub weight: f64,
}

/// A whole targets file.
#[derive(Clone, Debug)]
pub struct Targets {
    pub path: PathBuf,
    /// The distinct passes, in order of first appearance.
    pub cases: Vec<Case>,
    /// The line each case first appears on.
    pub case_lines: Vec<u64>,
    pub rows: Vec<Target>,
}

impl Targets {
    /// Reads and checks the file: every column, every number finite, values positive (the
    /// misfit is relative), weights not negative and not all zero.
    pub fn read(path: &Path) -> Result<Targets, FitError> {
        let file_err = |why: String| FitError::TargetsFile { path: path.to_path_buf(), why };
        let line_err = |line: u64, why: String| FitError::TargetsLine { path: path.to_path_buf(), line, why };
        let file = std::fs::File::open(path).map_err(|e| file_err(format!("cannot read: {e}")))?;
        let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).comment(Some(b'#')).from_reader(file);
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| csv_error(path, e))?
            .iter()
            .map(|h| h.trim_start_matches('\u{feff}').to_string())
            .collect();
        let column = |name: &str| header.iter().position(|h| h == name);
        for h in &header {
            if !REQUIRED.contains(&h.as_str()) && h != WEIGHT {
                return Err(file_err(format!(
                    "unknown column `{h}`: expected {} and an optional {WEIGHT}",
                    REQUIRED.join(",")
                )));
            }
        }
        let mut at = [0usize; 7];
        for (slot, name) in at.iter_mut().zip(REQUIRED) {
            *slot = column(name).ok_or_else(|| file_err(format!("missing column `{name}` (columns: {})", REQUIRED.join(","))))?;
        }
        let weight_at = column(WEIGHT);

        let mut targets = Targets { path: path.to_path_buf(), cases: Vec::new(), case_lines: Vec::new(), rows: Vec::new() };
        for record in reader.records() {
            let record = record.map_err(|e| csv_error(path, e))?;
            let line = record.position().map_or(0, |p| p.line());
            let field = |i: usize| record.get(i).unwrap_or("");
            let number = |i: usize| -> Result<f64, FitError> {
                let text = field(i);
                match text.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ => Err(line_err(line, format!("{}: expected a finite number, found `{}`", header[i], excerpt(text)))),
                }
            };
            let case = Case { speed_kmh: number(at[0])?, left_weld_mm: number(at[1])?, right_weld_mm: number(at[2])?, wavelength_m: number(at[3])? };
            let side = match field(at[4]) {
                "left" => Side::Left,
                "right" => Side::Right,
                other => return Err(line_err(line, format!("side: expected left or right, found `{}`", excerpt(other)))),
            };
            let quantity = Quantity::parse(field(at[5])).ok_or_else(|| {
                line_err(line, format!("quantity: expected max_force_kn, max_up_aba or max_down_aba, found `{}`", excerpt(field(at[5]))))
            })?;
            let value = number(at[6])?;
            if value <= 0.0 {
                return Err(line_err(line, format!("value: expected a positive {} (the misfit is relative), found {value}", quantity.name())));
            }
            let weight = match weight_at {
                Some(i) if !field(i).is_empty() => number(i)?,
                _ => 1.0,
            };
            if weight < 0.0 {
                return Err(line_err(line, format!("weight: expected 0 or more, found {weight}")));
            }
            let case = match targets.cases.iter().position(|c| c.same(&case)) {
                Some(k) => k,
                None => {
                    targets.cases.push(case);
                    targets.case_lines.push(line);
                    targets.cases.len() - 1
                }
            };
            targets.rows.push(Target { line, case, side, quantity, value, weight });
        }
        if targets.rows.is_empty() {
            return Err(file_err("no target rows below the header".into()));
        }
        if targets.rows.iter().all(|t| t.weight == 0.0) {
            return Err(file_err("every weight is 0: nothing to fit".into()));
        }
        Ok(targets)
    }
}

fn csv_error(path: &Path, e: csv::Error) -> FitError {
    let line = e.position().map(|p| p.line());
    let why = match e.kind() {
        csv::ErrorKind::UnequalLengths { expected_len, len, .. } => format!("expected {expected_len} fields, found {len}"),
        csv::ErrorKind::Utf8 { .. } => "not UTF-8 text".to_string(),
        csv::ErrorKind::Io(io) => format!("cannot read: {io}"),
        _ => e.to_string(),
    };
    match line {
        Some(line) => FitError::TargetsLine { path: path.to_path_buf(), line, why },
        None => FitError::TargetsFile { path: path.to_path_buf(), why },
    }
}
