//! The bank of filters a model stores, and the check of a bank read from a file.

use serde::{Deserialize, Serialize};

use super::{AFTER_M, BEFORE_M, GRID_STEP_M, LAMBDA_EDGES_M, SPEED_EDGES_KMH, window_len};
use crate::error::Num;

/// What is wrong with a bank of matched filters (field paths within `matched_filters`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FilterBankError {
    #[error(
        "made on a {} m grid over −{}…+{} m: this weldcheck reads {GRID_STEP_M} m over −{BEFORE_M}…+{AFTER_M} m",
        Num(*grid_step_m), Num(*before_m), Num(*after_m)
    )]
    Grid { grid_step_m: f64, before_m: f64, after_m: f64 },
    #[error("{field} has {len} values: expected {expected}")]
    Length { field: String, len: usize, expected: usize },
    #[error(
        "shrinkage[{band}] = {}, from {windows} background stretches: expected a number in [0, 1] from 2 or more stretches, or null from fewer",
        shrinkage.map_or("null".to_string(), |s| Num(s).to_string())
    )]
    Shrinkage { band: usize, shrinkage: Option<f64>, windows: usize },
    #[error("filters[{filter}].{field} = {band}: expected a band that exists and has a background")]
    Band { filter: usize, field: &'static str, band: usize },
    #[error("filters[{filter}].welds = 0: expected at least 1")]
    Welds { filter: usize },
    #[error("filters[{filter}].weights: expected finite numbers whose squares sum to a finite number")]
    Weights { filter: usize },
    #[error("{field} = {}: expected a correlation within ±1", Num(*value))]
    Correlation { field: String, value: f64 },
    #[error("{field} = {}: expected 1 (a filter's correlation with itself)", Num(*value))]
    Normalisation { field: String, value: f64 },
    #[error("filters[{filter}].response_per_mm = {}: expected a positive finite number", Num(*value))]
    Response { filter: usize, value: f64 },
    #[error("one_box.{0}")]
    OneBox(Box<FilterBankError>),
}

/// One matched filter: a weld of one sign and length band, at one speed band, on the first
/// (or only) box's rail.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Filter {
    pub speed_band: usize,
    pub convex: bool,
    pub lambda_band: usize,
    /// Training welds it was averaged over.
    pub welds: usize,
    /// Weights over the window, the weld side's box then the other's (a one-box filter: the
    /// box alone), scaled so that wᵀΣw = 1 (the output is in background standard deviations).
    pub weights: Vec<f64>,
    /// Background correlation of this filter's output with each filter of its speed band
    /// (bank order) read for the *other* rail: ρ = wᵀΣw′, w′ that filter with the boxes
    /// swapped. It lets a weld's response be told from the other rail's weld's. Empty for a
    /// one-box filter.
    pub cross_rail: Vec<f64>,
    /// Background correlation with each filter of its speed band on the *same* rail, wᵀΣw″
    /// (bank order; 1 with itself): the Gram matrix of the other rail's filters, which the
    /// joint fit needs.
    pub same_rail: Vec<f64>,
    /// The filter's output for the mean weld of 1 mm in a record whose trace level is
    /// 1 m/s², wᵀμ_phys (μ_phys: the training welds' responses per mm in m/s²): a fitted
    /// amplitude in background standard deviations times the record's level, over this, is
    /// the weld's height in mm.
    pub response_per_mm: f64,
}

/// The filters of a model; the model file stores them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilterBank {
    /// The grid and window they were made on (checked on load).
    pub grid_step_m: f64,
    pub before_m: f64,
    pub after_m: f64,
    /// The filters that read both boxes (their fields stand at the bank's top level in the
    /// file, as before there were one-box filters).
    #[serde(flatten)]
    pub two_box: FilterSet,
    /// The filters that read one box, for one-channel records (None — absent in the file —
    /// in a model made before them: such a model reads no matched filters on one channel).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub one_box: Option<FilterSet>,
}

/// Filters of one layout (both boxes, or one), with the background they were whitened by.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilterSet {
    /// Ledoit–Wolf shrinkage of each speed band's background covariance (None — `null` in
    /// the file — for a band with fewer than 2 background stretches, which has no filters),
    /// and how many background stretches it was measured on.
    pub shrinkage: Vec<Option<f64>>,
    pub background_windows: Vec<usize>,
    pub filters: Vec<Filter>,
}

/// How many boxes a set's filters read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Boxes {
    /// The weld side's box then the other's.
    Two,
    /// The record's only box (a one-channel record's), in units of its own level.
    One,
}

impl Boxes {
    /// Weights a filter of this layout has.
    pub fn weights(self) -> usize {
        match self {
            Boxes::Two => 2 * window_len(),
            Boxes::One => window_len(),
        }
    }
}

impl FilterBank {
    /// Checks a bank read from a file (or just fitted) against this build's grid and window,
    /// and every value in it: lengths, band indexes, finite numbers, correlations within ±1.
    pub fn check(&self) -> Result<(), FilterBankError> {
        use FilterBankError as E;
        if self.grid_step_m != GRID_STEP_M || self.before_m != BEFORE_M || self.after_m != AFTER_M {
            return Err(E::Grid { grid_step_m: self.grid_step_m, before_m: self.before_m, after_m: self.after_m });
        }
        self.two_box.check(Boxes::Two)?;
        if let Some(one) = &self.one_box {
            one.check(Boxes::One).map_err(|e| E::OneBox(Box::new(e)))?;
        }
        Ok(())
    }

    /// The set whose filters read a trace with these channels ([left, right]).
    pub fn set_for(&self, channels: [bool; 2]) -> Option<(&FilterSet, Boxes)> {
        match channels {
            [true, true] => Some((&self.two_box, Boxes::Two)),
            [false, false] => None,
            _ => self.one_box.as_ref().map(|s| (s, Boxes::One)),
        }
    }
}

impl FilterSet {
    /// Checks every value of a set whose filters read `boxes`.
    pub fn check(&self, boxes: Boxes) -> Result<(), FilterBankError> {
        self.check_layout()?;
        for (k, f) in self.filters.iter().enumerate() {
            self.check_filter(k, f, boxes)?;
        }
        Ok(())
    }

    /// The per-band lists and each filter's bands (the correlations' lengths follow from
    /// them).
    fn check_layout(&self) -> Result<(), FilterBankError> {
        use FilterBankError as E;
        let bands = SPEED_EDGES_KMH.len() - 1;
        if self.shrinkage.len() != bands {
            return Err(E::Length { field: "shrinkage".into(), len: self.shrinkage.len(), expected: bands });
        }
        if self.background_windows.len() != bands {
            return Err(E::Length { field: "background_windows".into(), len: self.background_windows.len(), expected: bands });
        }
        for (b, (s, &n)) in self.shrinkage.iter().zip(&self.background_windows).enumerate() {
            match s {
                None if n < 2 => {}
                Some(s) if n >= 2 && (0.0..=1.0).contains(s) => {}
                _ => return Err(E::Shrinkage { band: b, shrinkage: *s, windows: n }),
            }
        }
        // The bands first: the correlations' lengths follow from them.
        for (k, f) in self.filters.iter().enumerate() {
            if f.speed_band >= bands || self.shrinkage[f.speed_band].is_none() {
                return Err(E::Band { filter: k, field: "speed_band", band: f.speed_band });
            }
            if f.lambda_band >= LAMBDA_EDGES_M.len() - 1 {
                return Err(E::Band { filter: k, field: "lambda_band", band: f.lambda_band });
            }
        }
        Ok(())
    }

    /// One filter's values: weights, correlations with its band's filters, its response.
    fn check_filter(&self, k: usize, f: &Filter, boxes: Boxes) -> Result<(), FilterBankError> {
        use FilterBankError as E;
        let p = boxes.weights();
        let field = |name: &str| format!("filters[{k}].{name}");
        if f.welds == 0 {
            return Err(E::Welds { filter: k });
        }
        if f.weights.len() != p {
            return Err(E::Length { field: field("weights"), len: f.weights.len(), expected: p });
        }
        // The outputs are dot products of the weights with windows of unit level: a
        // sum of squares that overflows would overflow them.
        if !f.weights.iter().map(|w| w * w).sum::<f64>().is_finite() {
            return Err(E::Weights { filter: k });
        }
        let in_band: Vec<usize> = (0..self.filters.len()).filter(|&j| self.filters[j].speed_band == f.speed_band).collect();
        // A one-box filter has no other rail to be correlated with.
        let cross = if boxes == Boxes::Two { in_band.len() } else { 0 };
        for (name, rho, open, expected) in [("cross_rail", &f.cross_rail, true, cross), ("same_rail", &f.same_rail, false, in_band.len())] {
            if rho.len() != expected {
                return Err(E::Length { field: field(name), len: rho.len(), expected });
            }
            // A correlation of the filter with a different one is inside ±1 (1 only with
            // itself, allowing for rounding).
            if let Some((i, &r)) = rho.iter().enumerate().find(|(_, r)| !(if open { r.abs() < 1.0 } else { r.abs() <= 1.0 + 1e-9 })) {
                return Err(E::Correlation { field: format!("{}[{i}]", field(name)), value: r });
            }
        }
        // Scaled so that wᵀΣw = 1: its correlation with itself.
        let own = in_band.iter().position(|&j| j == k).unwrap_or(0);
        if (f.same_rail[own] - 1.0).abs() > 1e-6 {
            return Err(E::Normalisation { field: format!("{}[{own}]", field("same_rail")), value: f.same_rail[own] });
        }
        if !(f.response_per_mm > 0.0 && f.response_per_mm.is_finite()) {
            return Err(E::Response { filter: k, value: f.response_per_mm });
        }
        Ok(())
    }
}
