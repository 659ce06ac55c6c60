//! The defect classifier and weld-height estimator, and its versioned JSON model file.
//!
//! Classifier: softmax gradient boosting of histogram trees ([`crate::gbdt`]) on the feature
//! vectors *and their left–right mirror images*, asked about a record and its mirror image
//! (so the model is symmetric by construction); the two views' probabilities are averaged.
//! It replaced a random forest of exact CART trees: it scores better on a held-out set and its
//! file does not grow with the training set (the comparison is in data/synthetic/README.md).
//! Weld height and length: gradient-boosted regression trees (squared error on ln|δ| and ln λ)
//! on one side's view of the features (the vector mirrored for the right side) plus the signs
//! the class gives both rails; the sign of δ comes from the class.

use std::sync::atomic::{AtomicUsize, Ordering};

use linfa::dataset::{AsSingleTargets, DatasetBase};
use linfa::metrics::{ConfusionMatrix, ToConfusionMatrix};
use linfa::traits::{Fit, Predict, PredictInplace};
use ndarray::{Array1, Array2, ArrayBase, ArrayView1, ArrayView2, Data, Ix1, Ix2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use weldcheck_record::{excerpt, passed_message};
use serde::{Deserialize, Serialize};

use crate::error::{DetectError, Num};
use crate::features::matched::{FilterBank, FilterBankError};
use crate::features::{ANTISYMMETRIC, SCHEMA_VERSION, feature_names};
use crate::label::{Class, DefectSide, Label};
use crate::gbdt::{ABSENT_CLASS_SCORE, FitError, GrowHist, Regression, RegressionParams, Softmax, SoftmaxParams};
use crate::trees::{Tree, TreeError};
use crate::verdict::TrainedDomain;

/// What the model file says it is.
pub const MODEL_FORMAT: &str = "weldcheck-classifier";
/// Version of the model file layout.
pub const MODEL_FORMAT_VERSION: u32 = 3;

/// The weld heights the δ regression answers, mm: its output is clamped to this range (the
/// solver's welds reach ±2 mm; below 0.01 mm a weld is under the rail's roughness).
pub const DELTA_RANGE_MM: (f64, f64) = (0.01, 2.0);
/// The weld lengths the λ regression answers, m (clamped: 2 cm to 1 m).
pub const LAMBDA_RANGE_M: (f64, f64) = (0.02, 1.0);
/// Largest magnitude of one tree's leaf, in the log units the trees add up (logits, ln mm,
/// ln m): ln(f64::MAX) ≈ 709.8. One tree moving a probability or a height by a factor
/// f64 cannot hold is no fitted value but damage.
pub const MAX_LEAF_LOG: f64 = 709.782_712_893_384;
/// Largest magnitude of an imputed feature value: the trees compare features with f32
/// thresholds, and no feature leaves f32's range (≈ 3.4e38).
pub const MAX_FEATURE: f64 = f32::MAX as f64;

/// A value of a model that is out of its range; every variant names the field path in the
/// model file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error("model format version {found}: expected {MODEL_FORMAT_VERSION}; retrain it with `weldcheck train`")]
    Version { found: String },
    #[error("no format_version: expected {MODEL_FORMAT_VERSION}")]
    NoVersion,
    #[error("format {found:?}: expected {MODEL_FORMAT:?}")]
    Format { found: String },
    #[error(
        "feature schema v{version} ({features} features): this weldcheck reads schema v{SCHEMA_VERSION} ({} features); retrain it with `weldcheck train`",
        feature_names().len()
    )]
    Schema { version: u32, features: usize },
    #[error("{field} has {len} values: expected {expected}")]
    Length { field: String, len: usize, expected: usize },
    #[error("{field} = {}: expected {expected}", Num(*value))]
    Value { field: String, value: f64, expected: String },
    #[error("smooth_threshold = null: expected a probability in [0, 1] (leave the field out for none)")]
    NullThreshold,
    #[error("domain {found}: expected speeds and sample rates finite, positive, low ≤ high, and 1 or 2 channels")]
    Domain { found: String },
    #[error("labels[{index}] = {found:?}: expected {expected:?}")]
    Label { index: usize, found: String, expected: String },
    #[error("{field}: {source}")]
    Tree { field: String, source: TreeError },
    #[error("{field} has a leaf of {}: expected leaves within ±{MAX_LEAF_LOG:.1} (log units)", Num(f64::from(*value)))]
    Leaf { field: String, value: f32 },
    #[error("matched_filters.{0}")]
    Filters(#[from] FilterBankError),
}

/// One training example: a feature vector with its labels.
#[derive(Clone, Debug)]
pub struct Sample {
    pub values: Vec<f64>,
    pub label: Label,
    /// Signed weld height per side, mm.
    pub delta_mm: [f64; 2],
    /// Weld length per side, m.
    pub lambda_m: [f64; 2],
}

/// What a training record is: the target of a [`TrainingSet`] row (the class and side the
/// classifier learns, the δ and λ the regressions learn).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    pub label: Label,
    /// Signed weld height per side, mm.
    pub delta_mm: [f64; 2],
    /// Weld length per side, m.
    pub lambda_m: [f64; 2],
}

impl Sample {
    pub fn truth(&self) -> Truth {
        Truth { label: self.label, delta_mm: self.delta_mm, lambda_m: self.lambda_m }
    }

    /// The label as the sample's record shows it ([`Label::as_recorded`] on the rails it has
    /// ABA for), without copying the sample.
    pub fn recorded_label(&self) -> Label {
        self.label.as_recorded(recorded_rails(&self.values))
    }

    /// The sample as its record shows it, what a prediction is scored against: on a
    /// one-channel record the label is the recorded rail's weld ([`Label::as_recorded`]) and the
    /// other rail has no δ. The model learns the whole truth (the other rail's weld rings through
    /// the axle) and [`Model::predict`] folds its answer the same way.
    pub fn as_recorded(&self) -> Sample {
        let recorded = recorded_rails(&self.values);
        let mut s = self.clone();
        if recorded[0] != recorded[1] {
            s.label = self.recorded_label();
            for k in 0..2 {
                if !recorded[k] {
                    s.delta_mm[k] = 0.0;
                }
            }
        }
        s
    }
}

/// A labelled set as linfa holds it: one row of features per record (NaN = missing, in
/// schema order), its [`Truth`] as the target.
pub type TrainingSet = linfa::Dataset<f64, Truth, Ix1>;

/// The samples as a [`TrainingSet`], in their order.
pub fn training_set(samples: &[Sample]) -> Result<TrainingSet, TrainError> {
    let d = feature_names().len();
    if let Some(s) = samples.iter().find(|s| s.values.len() != d) {
        return Err(TrainError::Width { found: s.values.len(), expected: d });
    }
    let values: Vec<f64> = samples.iter().flat_map(|s| s.values.iter().copied()).collect();
    let records = Array2::from_shape_vec((samples.len(), d), values).expect("rows of d values");
    Ok(DatasetBase::new(records, samples.iter().map(Sample::truth).collect::<Array1<Truth>>()))
}

/// Why a model cannot be trained (or cross-validated) on a set.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("{records} training records, expected at least 10")]
    TooFew { records: usize },
    #[error("a feature vector has {found} values, expected {expected}")]
    Width { found: usize, expected: usize },
    #[error("a classifier of 0 rounds or fewer than 2 leaves a tree, expected more")]
    Classifier,
    #[error("{sides} defective sides to fit the weld height on, expected at least 10")]
    Sides { sides: usize },
    #[error("label {0} is not one of the classifier's")]
    Label(String),
    #[error("{k}-fold cross-validation needs k ≥ 2 and at least {} records, got {records}", 2 * k)]
    Folds { k: usize, records: usize },
    #[error("{0}")]
    Fit(#[from] FitError),
    #[error(transparent)]
    Linfa(#[from] linfa::Error),
}

/// Told of a fit's progress: the phase (`classifier`, `height regressions`), the boosting
/// rounds done and the phase's rounds.
pub type OnProgress<'a> = &'a (dyn Fn(&str, usize, usize) + Sync);

/// Fits a [`Model`] on a [`TrainingSet`] (linfa's `Fit`): the classifier on every row and its
/// mirror image, the δ and λ regressions on every defective side.
#[derive(Clone, Copy)]
pub struct Trainer<'a> {
    pub opts: &'a TrainOptions,
    pub progress: Option<OnProgress<'a>>,
}

/// Training settings.
#[derive(Clone, Debug)]
pub struct TrainOptions {
    /// Boosting rounds of the classifier (one tree per label a round).
    pub class_rounds: usize,
    /// Leaves of each classifier tree.
    pub class_leaves: usize,
    /// Learning rate of the classifier.
    pub class_rate: f64,
    /// Seed of the cross-validation folds.
    pub seed: u64,
    /// Boosting rounds of each regression (ln|δ|, ln λ).
    pub regression_rounds: usize,
    /// Leaves of each regression tree.
    pub regression_leaves: usize,
    /// Learning rate of the regressions.
    pub regression_rate: f64,
}

/// Fewest training rows in a classifier leaf (LightGBM's and scikit-learn's default).
const CLASS_MIN_LEAF: usize = 20;
/// L2 penalty on classifier leaf values, in hessian units (XGBoost's default): keeps a leaf
/// of nearly pure rows (hessian → 0) from taking a huge Newton step.
const CLASS_L2: f64 = 1.0;
/// Fewest training sides in a regression leaf, and the L2 penalty on its mean residual (in
/// rows, the hessian being 1): the same defaults as the classifier's.
const REGRESSION_MIN_LEAF: usize = 20;
const REGRESSION_L2: f64 = 1.0;

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            class_rounds: 400,
            class_leaves: 31,
            class_rate: 0.1,
            seed: 1,
            // Trees of the classifier's size (31 leaves), 600 rounds at rate 0.08: on 24000
            // training records the δ error where the class is right went 21.7 → 21.1 % on the
            // held-out set against 200 rounds of 16 leaves (data/synthetic/README.md).
            regression_rounds: 600,
            regression_leaves: 31,
            regression_rate: 0.08,
        }
    }
}

/// The feature schema a model was trained on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Schema {
    pub version: u32,
    pub names: Vec<String>,
}

impl Schema {
    pub fn current() -> Schema {
        Schema { version: SCHEMA_VERSION, names: feature_names() }
    }
}

/// What the model says about one record.
#[derive(Clone, Debug)]
pub struct Prediction {
    pub label: Label,
    /// Probability of each of [`Label::all`].
    pub probabilities: Vec<f64>,
    /// Signed weld height per side, mm (0 where the class says smooth).
    pub delta_mm: [f64; 2],
    /// Weld length per side, m (NaN where smooth).
    pub lambda_m: [f64; 2],
}

impl Prediction {
    /// The model's probability that rail `side` (0 left, 1 right) has the sign its label gives
    /// it: the sum over every label with that sign on that rail (a convex pair, a one-sided
    /// convex weld there and a mixed pair convex there all say "convex"). None where the label
    /// leaves the rail smooth.
    pub fn sign_probability(&self, side: usize) -> Option<f64> {
        let sign = self.label.signs()[side];
        (sign != 0.0).then(|| Label::all().iter().zip(&self.probabilities).filter(|(l, _)| l.signs()[side] == sign).map(|(_, p)| p).sum())
    }
}

/// A trained model; [`Model::to_json`] and [`Model::from_json`] give its file.
#[derive(Clone, Debug)]
pub struct Model {
    pub format: String,
    pub format_version: u32,
    pub schema: Schema,
    /// How the model was made (free text, e.g. the training command).
    pub trained_on: String,
    /// Value put in for a missing (NaN) feature: the training median.
    pub impute: Vec<f64>,
    /// Label names, index = tree output.
    pub labels: Vec<String>,
    /// Call a record smooth when the smooth probability reaches this, even if another label
    /// is more probable (chosen by cross-validation on the training set to hold smooth false
    /// alarms down; None: the most probable label).
    pub smooth_threshold: Option<f64>,
    /// The matched filters whose features the model reads (None: those features are
    /// missing, imputed).
    pub matched_filters: Option<FilterBank>,
    /// The records it was trained on: speeds, sample rates, channels (`train` records it; a
    /// model file without it is taken to cover the first generator's draws,
    /// [`TrainedDomain::DRAWS_V1`]).
    pub domain: Option<TrainedDomain>,
    /// The generated sets it was trained on, as their `set.json` names them (empty in a model
    /// file written before they were recorded, or trained on folders without one), so that
    /// scoring one of them can be told apart from a held-out score.
    pub training_sets: Vec<TrainedSet>,
    classifier: Softmax,
    delta: Regression,
    lambda: Regression,
}

/// A generated set a model was trained on: what draws its records (a set of the same
/// generator, seed, mesh and system draws holds the same records at the same indices).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrainedSet {
    /// `weldcheck <version> draws <n>`.
    pub generator: String,
    pub seed: u64,
    pub count: u64,
    pub fast: bool,
    pub fixed_system: bool,
}

impl TrainedSet {
    /// Whether a set of this generator, seed, mesh and system draws holds records of this one.
    pub fn draws_like(&self, other: &TrainedSet) -> bool {
        (&self.generator, self.seed, self.fast, self.fixed_system) == (&other.generator, other.seed, other.fast, other.fixed_system)
    }
}

/// The model file's layout (trees as packed hex strings).
#[derive(Serialize, Deserialize)]
struct ModelFile {
    format: String,
    format_version: u32,
    schema: Schema,
    trained_on: String,
    impute: Vec<f64>,
    labels: Vec<String>,
    /// Absent: no threshold; `null` is refused (a threshold lost to a NaN).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    smooth_threshold: Option<Option<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    matched_filters: Option<FilterBank>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    domain: Option<TrainedDomain>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    training_sets: Vec<TrainedSet>,
    classifier: SoftmaxFile,
    delta: RegressionFile,
    lambda: RegressionFile,
}

/// A field that is present (maybe `null`), told apart from an absent one (`None`).
fn present<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Option<f64>>, D::Error> {
    Option::<f64>::deserialize(d).map(Some)
}

#[derive(Serialize, Deserialize)]
struct SoftmaxFile {
    base: Vec<f64>,
    /// Per round, one tree per label.
    rounds: Vec<Vec<String>>,
}

#[derive(Serialize, Deserialize)]
struct RegressionFile {
    base: f64,
    trees: Vec<String>,
}

fn index_of(name: &str) -> usize {
    feature_names().iter().position(|n| n == name).expect("feature name in schema")
}

/// The rails whose ABA a feature vector was measured on ([left, right]): a side's `p2p_n` is
/// measured whenever its channel exists.
pub fn recorded_rails(values: &[f64]) -> [bool; 2] {
    static AT: std::sync::OnceLock<[usize; 2]> = std::sync::OnceLock::new();
    let at = AT.get_or_init(|| [index_of("left.p2p_n"), index_of("right.p2p_n")]);
    at.map(|i| values.get(i).is_some_and(|v| v.is_finite()))
}

/// Where each feature goes in the mirror image, and its sign there (built once: the names
/// are fixed by the schema).
fn mirror_map() -> &'static [(usize, f64)] {
    static MAP: std::sync::OnceLock<Vec<(usize, f64)>> = std::sync::OnceLock::new();
    MAP.get_or_init(|| {
        let names = feature_names();
        let mut map: Vec<(usize, f64)> = (0..names.len()).map(|i| (i, 1.0)).collect();
        for (i, n) in names.iter().enumerate() {
            if let Some(rest) = n.strip_prefix("left.") {
                let j = index_of(&format!("right.{rest}"));
                map[i].0 = j;
                map[j].0 = i;
            }
        }
        for n in ANTISYMMETRIC {
            map[index_of(n)].1 = -1.0;
        }
        map
    })
}

/// The left–right mirror image of a feature vector: `left.*` and `right.*` swap, the
/// antisymmetric cross-side features change sign.
pub fn mirror(values: &[f64]) -> Vec<f64> {
    mirror_map().iter().map(|&(j, sign)| sign * values[j]).collect()
}

/// The index of the smooth label in [`Label::all`].
pub fn smooth_index() -> usize {
    Label { class: Class::Smooth, side: DefectSide::None }.index().unwrap_or(0)
}

/// The most probable label among those `allowed` (the first of equals).
fn most_probable(p: &[f64], allowed: impl Fn(usize) -> bool) -> usize {
    (0..p.len()).filter(|&k| allowed(k)).max_by(|&a, &b| p[a].total_cmp(&p[b]).then(b.cmp(&a))).unwrap_or(0)
}

fn impute<'a>(values: impl IntoIterator<Item = &'a f64>, fill: &[f64]) -> Vec<f64> {
    values.into_iter().zip(fill).map(|(v, f)| if v.is_finite() { *v } else { *f }).collect()
}

/// Inputs of the left side's regressions: the imputed left view plus the weld signs of the
/// side and of the other side (+1 convex, −1 concave, 0 smooth).
fn regression_inputs(imputed_left_view: &[f64], sign_self: f64, sign_other: f64) -> Vec<f64> {
    let mut x = imputed_left_view.to_vec();
    x.push(sign_self);
    x.push(sign_other);
    x
}

/// Each column's median over its finite values (0 where none is).
fn medians(rows: &ArrayView2<f64>) -> Vec<f64> {
    rows.columns()
        .into_iter()
        .map(|column| {
            let col: Vec<f64> = column.iter().copied().filter(|v| v.is_finite()).collect();
            let m = crate::signal::median(&col);
            if m.is_finite() { m } else { 0.0 }
        })
        .collect()
}

impl<D: Data<Elem = f64>, T: AsSingleTargets<Elem = Truth>> Fit<ArrayBase<D, Ix2>, T, TrainError> for Trainer<'_> {
    type Object = Model;

    /// A model of the set's rows and truths (its `trained_on` left empty).
    fn fit(&self, set: &DatasetBase<ArrayBase<D, Ix2>, T>) -> Result<Model, TrainError> {
        let (x, truth, opts) = (set.records.view(), set.as_single_targets(), self.opts);
        let (n, d) = x.dim();
        if n < 10 {
            return Err(TrainError::TooFew { records: n });
        }
        if d != feature_names().len() {
            return Err(TrainError::Width { found: d, expected: feature_names().len() });
        }
        if opts.class_rounds == 0 || opts.class_leaves < 2 {
            return Err(TrainError::Classifier);
        }
        let fill = medians(&x);
        let imputed: Vec<Vec<f64>> = x.outer_iter().map(|r| impute(&r, &fill)).collect();
        let classifier = self.fit_classifier(&imputed, &truth)?;
        let (delta, lambda) = self.fit_regressions(&imputed, &truth)?;
        let labels = Label::all();
        Ok(Model {
            format: MODEL_FORMAT.into(),
            format_version: MODEL_FORMAT_VERSION,
            schema: Schema::current(),
            trained_on: String::new(),
            impute: fill,
            labels: labels.iter().map(|l| l.name()).collect(),
            smooth_threshold: None,
            matched_filters: None,
            domain: None,
            training_sets: vec![],
            classifier,
            delta,
            lambda,
        })
    }
}

impl Trainer<'_> {
    /// Fits a model on `samples` (their [`training_set`]); `trained_on` says how it was made.
    pub fn train(&self, samples: &[Sample], trained_on: &str) -> Result<Model, DetectError> {
        let mut model = self.fit(&training_set(samples)?)?;
        model.trained_on = trained_on.into();
        Ok(model)
    }

    fn report(&self, phase: &str, done: usize, total: usize) {
        if let Some(p) = self.progress {
            p(phase, done, total);
        }
    }

    /// The classifier, on every imputed row's mirror image and the row itself.
    fn fit_classifier(&self, imputed: &[Vec<f64>], truth: &ArrayView1<Truth>) -> Result<Softmax, TrainError> {
        let opts = self.opts;
        let index = |l: Label| l.index().ok_or_else(|| TrainError::Label(l.name()));
        let d = imputed.first().map_or(0, Vec::len);
        let mut rows: Vec<f64> = Vec::with_capacity(2 * imputed.len() * d);
        let mut ys: Vec<usize> = Vec::with_capacity(2 * imputed.len());
        for (x, t) in imputed.iter().zip(truth) {
            rows.extend(mirror(x));
            ys.push(index(t.label.mirrored())?);
            rows.extend_from_slice(x);
            ys.push(index(t.label)?);
        }
        let rows = Array2::from_shape_vec((ys.len(), d), rows).expect("rows of d values");
        let on_round = |r: usize| self.report("classifier", r, opts.class_rounds);
        let params = SoftmaxParams {
            classes: Label::all().len(),
            rounds: opts.class_rounds,
            grow: GrowHist { max_leaves: opts.class_leaves, min_leaf: CLASS_MIN_LEAF, l2: CLASS_L2, shrink: opts.class_rate },
            on_round: Some(&on_round),
        };
        Ok(params.fit(&DatasetBase::new(rows, Array1::from(ys)))?)
    }

    /// The ln|δ| and ln λ regressions, on every defective side seen as the left side.
    fn fit_regressions(&self, imputed: &[Vec<f64>], truth: &ArrayView1<Truth>) -> Result<(Regression, Regression), TrainError> {
        let opts = self.opts;
        let (mut xd, mut yd, mut yl) = (Vec::new(), Vec::new(), Vec::new());
        for (x, t) in imputed.iter().zip(truth) {
            let signs = t.label.signs();
            for side in 0..2 {
                if t.delta_mm[side] != 0.0 {
                    let view = if side == 0 { x.clone() } else { mirror(x) };
                    xd.extend(regression_inputs(&view, signs[side], signs[1 - side]));
                    yd.push(t.delta_mm[side].abs().ln());
                    yl.push(t.lambda_m[side].ln());
                }
            }
        }
        if yd.len() < 10 {
            return Err(TrainError::Sides { sides: yd.len() });
        }
        let xd = Array2::from_shape_vec((yd.len(), xd.len() / yd.len()), xd).expect("rows of d + 2 values");
        // δ and λ in parallel, their rounds counted together.
        let done = AtomicUsize::new(0);
        let on_round = |_: usize| self.report("height regressions", done.fetch_add(1, Ordering::Relaxed) + 1, 2 * opts.regression_rounds);
        let params = RegressionParams {
            rounds: opts.regression_rounds,
            grow: GrowHist { max_leaves: opts.regression_leaves, min_leaf: REGRESSION_MIN_LEAF, l2: REGRESSION_L2, shrink: opts.regression_rate },
            on_round: Some(&on_round),
        };
        let (delta, lambda) = rayon::join(
            || params.fit(&DatasetBase::new(xd.view(), Array1::from(yd))),
            || params.fit(&DatasetBase::new(xd.view(), Array1::from(yl))),
        );
        Ok((delta?, lambda?))
    }
}

/// The prediction of each row of features (NaN = missing), as [`Model::predict`] gives it.
impl<D: Data<Elem = f64>> PredictInplace<ArrayBase<D, Ix2>, Vec<Prediction>> for Model {
    fn predict_inplace(&self, x: &ArrayBase<D, Ix2>, y: &mut Vec<Prediction>) {
        *y = x.outer_iter().map(|row| self.predict(&row.to_vec())).collect();
    }

    fn default_target(&self, _: &ArrayBase<D, Ix2>) -> Vec<Prediction> {
        Vec::new()
    }
}

impl Model {
    /// Trains a model on labelled samples ([`Trainer`] on their [`training_set`]).
    ///
    /// # Errors
    /// An empty set, vectors of the wrong length, or a fit that fails.
    pub fn train(samples: &[Sample], opts: &TrainOptions, trained_on: &str) -> Result<Model, DetectError> {
        Trainer { opts, progress: None }.train(samples, trained_on)
    }

    /// Predicts class, side, probabilities, δ and λ from a feature vector (NaN = missing).
    pub fn predict(&self, values: &[f64]) -> Prediction {
        let (x, m, p) = self.probabilities(values);
        let mut best = most_probable(&p, |_| true);
        if self.smooth_threshold.is_some_and(|t| p[smooth_index()] >= t) {
            best = smooth_index();
        }
        self.complete(&x, &m, p, Label::all()[best])
    }

    /// `predicted` ([`Model::predict`] of the same `values`) as the most probable defect label
    /// whatever smooth's probability: what the record would be if it holds a weld (a scanned
    /// candidate the model holds more likely a weld than not, `verdict::judge_window`). The
    /// probabilities are `predicted`'s, not read again.
    pub fn as_weld(&self, values: &[f64], predicted: Prediction) -> Prediction {
        let (x, m) = self.inputs(values);
        let best = most_probable(&predicted.probabilities, |k| k != smooth_index());
        self.complete(&x, &m, predicted.probabilities, Label::all()[best])
    }

    /// Each rail's signed δ (mm) and λ (m) that `label` gives the features `values`
    /// ([`Prediction::delta_mm`], [`Prediction::lambda_m`]): the size of a weld whose class and
    /// side are already chosen, read from another copy of its record (`verdict`'s sampling
    /// phases).
    pub fn size(&self, values: &[f64], label: Label) -> ([f64; 2], [f64; 2]) {
        let (x, m) = self.inputs(values);
        let p = self.complete(&x, &m, Vec::new(), label);
        (p.delta_mm, p.lambda_m)
    }

    /// The imputed features (NaN = missing, filled as trained) and their mirror image.
    fn inputs(&self, values: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let x = impute(values, &self.impute);
        let m = mirror(&x);
        (x, m)
    }

    /// The imputed features, their mirror image and each label's probability: the record and
    /// its mirror image averaged, and on a one-channel record each label's probability moved to
    /// the label the record can show.
    fn probabilities(&self, values: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (x, m) = self.inputs(values);
        let all = Label::all();
        // The mirror image's label k is label k mirrored.
        let mut p = self.classifier.probabilities(&x);
        for (k, q) in self.classifier.probabilities(&m).into_iter().enumerate() {
            p[all[k].mirrored().index().unwrap_or(k)] += q;
        }
        p.iter_mut().for_each(|v| *v *= 0.5);
        let recorded = recorded_rails(values);
        if recorded[0] != recorded[1] {
            let mut q = vec![0.0; p.len()];
            for (k, v) in p.iter().enumerate() {
                q[all[k].as_recorded(recorded).index().unwrap_or(k)] += v;
            }
            p = q;
        }
        (x, m, p)
    }

    /// The prediction of `label` for imputed features `x` (mirror image `m`) with
    /// probabilities `p`: each defective rail's δ and λ.
    fn complete(&self, x: &[f64], m: &[f64], p: Vec<f64>, label: Label) -> Prediction {
        let signs = label.signs();
        let mut delta_mm = [0.0; 2];
        let mut lambda_m = [f64::NAN; 2];
        for side in 0..2 {
            if signs[side] != 0.0 {
                let view = if side == 0 { x } else { m };
                let r = regression_inputs(view, signs[side], signs[1 - side]);
                delta_mm[side] = signs[side] * self.delta.value(&r).exp().clamp(DELTA_RANGE_MM.0, DELTA_RANGE_MM.1);
                lambda_m[side] = self.lambda.value(&r).exp().clamp(LAMBDA_RANGE_M.0, LAMBDA_RANGE_M.1);
            }
        }
        Prediction { label, probabilities: p, delta_mm, lambda_m }
    }

    /// The model as JSON text (trees as packed hex strings).
    pub fn to_json(&self) -> String {
        let b = |m: &Regression| RegressionFile { base: m.base, trees: m.trees.iter().map(Tree::to_hex).collect() };
        let file = ModelFile {
            format: self.format.clone(),
            format_version: self.format_version,
            schema: self.schema.clone(),
            trained_on: self.trained_on.clone(),
            impute: self.impute.clone(),
            labels: self.labels.clone(),
            smooth_threshold: self.smooth_threshold.map(Some),
            matched_filters: self.matched_filters.clone(),
            domain: self.domain.clone(),
            training_sets: self.training_sets.clone(),
            classifier: SoftmaxFile {
                base: self.classifier.base.clone(),
                rounds: self.classifier.rounds.iter().map(|r| r.iter().map(Tree::to_hex).collect()).collect(),
            },
            delta: b(&self.delta),
            lambda: b(&self.lambda),
        };
        serde_json::to_string(&file).expect("model serializes")
    }

    /// Reads a model from JSON text and checks every value ([`Model::validate`]); `path`
    /// names it in errors. A model of another format, format version or feature schema is
    /// refused.
    pub fn from_json(text: &str, path: &std::path::Path) -> Result<Model, DetectError> {
        let err = |message: String| DetectError::Model { path: path.to_path_buf(), message };
        let invalid = |source: ModelError| DetectError::InvalidModel { path: path.to_path_buf(), source };
        #[derive(Deserialize)]
        struct Head {
            format: Option<String>,
            format_version: Option<serde_json::Value>,
            schema: Option<Schema>,
        }
        let head: Head = serde_json::from_str(text).map_err(|e| err(format!("not a model file (JSON: {})", passed_message(&e.to_string()))))?;
        if head.format.as_deref() != Some(MODEL_FORMAT) {
            return Err(err(format!("not a {MODEL_FORMAT} model file (no \"format\": \"{MODEL_FORMAT}\")")));
        }
        match head.format_version {
            None => return Err(invalid(ModelError::NoVersion)),
            Some(v) if v.as_u64() == Some(MODEL_FORMAT_VERSION as u64) => {}
            Some(v) => return Err(invalid(ModelError::Version { found: excerpt(&v.to_string()) })),
        }
        // The schema before the rest: an older model's other fields may not parse.
        let schema = head.schema.ok_or_else(|| err("model has no readable feature schema".into()))?;
        check_schema(&schema).map_err(invalid)?;
        let f: ModelFile = serde_json::from_str(text).map_err(|e| err(format!("model file is damaged: {}", passed_message(&e.to_string()))))?;
        let smooth_threshold = match f.smooth_threshold {
            Some(None) => return Err(invalid(ModelError::NullThreshold)),
            t => t.flatten(),
        };
        let d = schema.names.len();
        let trees = |v: &[String], features: usize, field: &dyn Fn(usize) -> String| -> Result<Vec<Tree>, DetectError> {
            v.iter()
                .enumerate()
                .map(|(i, s)| Tree::from_hex(s, features).map_err(|source| invalid(ModelError::Tree { field: field(i), source })))
                .collect()
        };
        let rounds = (f.classifier.rounds.iter().enumerate())
            .map(|(r, round)| trees(round, d, &|k| format!("classifier.rounds[{r}][{k}]")))
            .collect::<Result<Vec<_>, _>>()?;
        let boosted = |b: &RegressionFile, name: &str| -> Result<Regression, DetectError> {
            Ok(Regression { base: b.base, trees: trees(&b.trees, d + 2, &|i| format!("{name}.trees[{i}]"))? })
        };
        let model = Model {
            format: f.format,
            format_version: f.format_version,
            schema,
            trained_on: f.trained_on,
            impute: f.impute,
            labels: f.labels,
            smooth_threshold,
            matched_filters: f.matched_filters,
            domain: f.domain,
            training_sets: f.training_sets,
            classifier: Softmax { base: f.classifier.base, rounds },
            delta: boosted(&f.delta, "delta")?,
            lambda: boosted(&f.lambda, "lambda")?,
        };
        // The trees' structure was checked as they were read.
        model.check_values(false).map_err(invalid)?;
        Ok(model)
    }

    /// Checks every value of the model against what its use requires: format, version and
    /// schema; imputed values finite within [`MAX_FEATURE`]; the label names and their order;
    /// the smooth threshold a probability in [0, 1]; the matched filters
    /// ([`FilterBank::check`]); the classifier's base scores the logs of class shares
    /// (−30 for an absent class, up to 0), one tree per label a round; the regressions' bases
    /// inside their output ranges ([`DELTA_RANGE_MM`], [`LAMBDA_RANGE_M`]); every tree's
    /// features in range, its children forward, its thresholds finite and its leaves within
    /// [`MAX_LEAF_LOG`]. `train` runs it before writing, loading after reading.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.check_values(true)
    }

    fn check_values(&self, tree_structure: bool) -> Result<(), ModelError> {
        if self.format != MODEL_FORMAT {
            return Err(ModelError::Format { found: excerpt(&self.format) });
        }
        if self.format_version != MODEL_FORMAT_VERSION {
            return Err(ModelError::Version { found: self.format_version.to_string() });
        }
        check_schema(&self.schema)?;
        let d = self.schema.names.len();
        let value = |field: String, value: f64, expected: &str| ModelError::Value { field, value, expected: expected.into() };
        let length = |field: &str, len: usize, expected: usize| {
            if len == expected { Ok(()) } else { Err(ModelError::Length { field: field.into(), len, expected }) }
        };
        length("impute", self.impute.len(), d)?;
        if let Some((i, &v)) = self.impute.iter().enumerate().find(|(_, v)| !(v.abs() <= MAX_FEATURE)) {
            return Err(value(format!("impute[{i}]"), v, "a finite feature value within f32's range"));
        }
        let all = Label::all();
        length("labels", self.labels.len(), all.len())?;
        for (index, (found, l)) in self.labels.iter().zip(&all).enumerate() {
            if *found != l.name() {
                return Err(ModelError::Label { index, found: excerpt(found), expected: l.name() });
            }
        }
        if let Some(t) = self.smooth_threshold {
            if !(0.0..=1.0).contains(&t) {
                return Err(value("smooth_threshold".into(), t, "a probability in [0, 1]"));
            }
        }
        if let Some(d) = &self.domain {
            if !d.is_valid() {
                return Err(ModelError::Domain { found: excerpt(&format!("{d:?}")) });
            }
        }
        if let Some(bank) = &self.matched_filters {
            bank.check()?;
        }
        let c = &self.classifier;
        length("classifier.base", c.base.len(), all.len())?;
        if let Some((k, &b)) = c.base.iter().enumerate().find(|(_, b)| !(ABSENT_CLASS_SCORE..=0.0).contains(*b)) {
            return Err(value(format!("classifier.base[{k}]"), b, "the log of a class share, in [−30, 0]"));
        }
        if c.rounds.is_empty() {
            return Err(ModelError::Length { field: "classifier.rounds".into(), len: 0, expected: 1 });
        }
        let tree = |t: &Tree, features: usize, field: &dyn Fn() -> String| -> Result<(), ModelError> {
            if tree_structure {
                t.check(features).map_err(|source| ModelError::Tree { field: field(), source })?;
            }
            let leaf = t.max_abs_leaf();
            if f64::from(leaf) > MAX_LEAF_LOG {
                return Err(ModelError::Leaf { field: field(), value: leaf });
            }
            Ok(())
        };
        for (r, round) in c.rounds.iter().enumerate() {
            length(&format!("classifier.rounds[{r}]"), round.len(), all.len())?;
            for (k, t) in round.iter().enumerate() {
                tree(t, d, &|| format!("classifier.rounds[{r}][{k}]"))?;
            }
        }
        for (name, m, (lo, hi), unit) in [("delta", &self.delta, DELTA_RANGE_MM, "mm"), ("lambda", &self.lambda, LAMBDA_RANGE_M, "m")] {
            if !(m.base >= lo.ln() && m.base <= hi.ln()) {
                return Err(value(format!("{name}.base"), m.base, &format!("the log of a value in {lo}–{hi} {unit}")));
            }
            for (i, t) in m.trees.iter().enumerate() {
                tree(t, d + 2, &|| format!("{name}.trees[{i}]"))?;
            }
        }
        Ok(())
    }
}

/// The model's feature schema must be this build's.
fn check_schema(schema: &Schema) -> Result<(), ModelError> {
    if *schema == Schema::current() {
        Ok(())
    } else {
        Err(ModelError::Schema { version: schema.version, features: schema.names.len() })
    }
}

/// Scores of predictions against truth (a cross-validation's, a held-out set's).
#[derive(Clone, Debug)]
pub struct CvReport {
    pub labels: Vec<String>,
    /// linfa's confusion matrix over label indices (in [`Label::all`]), rows = truth,
    /// columns = prediction; only the labels that occur are in it. None for no records.
    pub confusion: Option<ConfusionMatrix<usize>>,
    /// The figures of each label that occurs (as truth or as prediction), in the matrix's
    /// order.
    pub per_label: Vec<LabelScore>,
    /// Records scored.
    pub records: usize,
    /// Share of records with the right label (class and side).
    pub accuracy: f64,
    /// Mean over the labels that occur in the truth of their recall.
    pub balanced_accuracy: f64,
    /// Share of smooth records called defective.
    pub smooth_false_alarm: f64,
    /// RMS relative error of signed δ on every defective side with |δ| ≥ 0.1 mm (a side the
    /// class gets wrong counts with its wrong estimate: 0 or the other sign).
    pub delta_rms_rel: f64,
    /// The same over the records whose class and side are right.
    pub delta_rms_rel_correct: f64,
}

/// One label's figures in a [`CvReport`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LabelScore {
    /// Index in [`Label::all`].
    pub label: usize,
    /// Records whose truth is this label.
    pub records: usize,
    /// Share of them given this label (NaN when there are none).
    pub recall: f64,
    /// Share of the records given this label that are it (NaN when none is given it).
    pub precision: f64,
}

/// The labels of linfa's confusion matrix in its order: the label indices that occur, sorted,
/// and reversed when there are exactly two (linfa puts a binary matrix's larger label first).
fn matrix_members(truth: &[usize], predicted: &[usize]) -> Vec<usize> {
    let mut m: Vec<usize> = truth.iter().chain(predicted).copied().collect();
    m.sort_unstable();
    m.dedup();
    if m.len() == 2 {
        m.reverse();
    }
    m
}

/// Accuracy and per-label recall and precision from linfa's confusion matrix of label
/// indices (`truth` as the matrix's rows).
fn label_scores(truth: &Array1<usize>, predicted: &Array1<usize>) -> Result<(ConfusionMatrix<usize>, f64, Vec<LabelScore>), linfa::Error> {
    let cm = truth.confusion_matrix(predicted)?;
    let members = matrix_members(truth.as_slice().unwrap_or(&[]), predicted.as_slice().unwrap_or(&[]));
    // linfa's one-against-all matrices, one per member: rows = truth, so recall() is the
    // share of a label's records given it and precision() the share given it that are it.
    let per_label = cm
        .split_one_vs_all()
        .iter()
        .zip(&members)
        .map(|(one, &label)| LabelScore {
            label,
            records: truth.iter().filter(|&&t| t == label).count(),
            recall: f64::from(one.recall()),
            precision: f64::from(one.precision()),
        })
        .collect();
    let accuracy = f64::from(cm.accuracy());
    Ok((cm, accuracy, per_label))
}

/// The squared relative errors of a prediction's signed δ on each side of the truth with
/// |δ| ≥ 0.1 mm (a side the prediction calls smooth counts in full): the terms of a set's δ RMS.
pub(crate) fn delta_errors2<'a>(truth: &'a Sample, p: &'a Prediction) -> impl Iterator<Item = f64> + 'a {
    truth.delta_mm.iter().zip(p.delta_mm).filter(|(d, _)| d.abs() >= 0.1).map(|(d, e)| ((e - d) / d).powi(2))
}

/// Scores predictions against truth.
pub fn score(truth: &[Sample], predicted: &[Prediction]) -> CvReport {
    let truth: Vec<Sample> = truth.iter().map(Sample::as_recorded).collect();
    let all = Label::all();
    let pairs: Vec<(usize, usize)> =
        truth.iter().zip(predicted).filter_map(|(s, p)| Some((s.label.index()?, p.label.index()?))).collect();
    let mut err2 = Vec::new();
    let mut err2_ok = Vec::new();
    for (s, p) in truth.iter().zip(predicted) {
        for e in delta_errors2(s, p) {
            err2.push(e);
            if s.label == p.label {
                err2_ok.push(e);
            }
        }
    }
    let t: Array1<usize> = pairs.iter().map(|p| p.0).collect();
    let q: Array1<usize> = pairs.iter().map(|p| p.1).collect();
    let (confusion, accuracy, per_label) = match label_scores(&t, &q) {
        Ok((cm, a, per)) if !pairs.is_empty() => (Some(cm), a, per),
        _ => (None, 0.0, Vec::new()),
    };
    let recalls: Vec<f64> = per_label.iter().filter(|l| l.records > 0).map(|l| l.recall).collect();
    let smooth = smooth_index();
    let smooth_recall = per_label.iter().find(|l| l.label == smooth && l.records > 0).map_or(1.0, |l| l.recall);
    CvReport {
        labels: all.iter().map(|l| l.name()).collect(),
        confusion,
        per_label,
        records: pairs.len(),
        accuracy,
        balanced_accuracy: recalls.iter().sum::<f64>() / recalls.len().max(1) as f64,
        smooth_false_alarm: 1.0 - smooth_recall,
        delta_rms_rel: (err2.iter().sum::<f64>() / err2.len().max(1) as f64).sqrt(),
        delta_rms_rel_correct: (err2_ok.iter().sum::<f64>() / err2_ok.len().max(1) as f64).sqrt(),
    }
}

/// Out-of-fold predictions of a k-fold cross-validation, with the records they judge.
pub struct OutOfFold {
    /// The records judged, in fold order.
    pub samples: Vec<Sample>,
    /// Each judged by a model trained without its fold.
    pub predictions: Vec<Prediction>,
    /// Records never judged: linfa's folds hold ⌊n/k⌋ records each, the n mod k left over
    /// are in every fold's training part.
    pub left_over: usize,
}

/// k-fold cross-validation ([`out_of_fold`]) scored.
pub fn cross_validate(samples: &[Sample], k: usize, opts: &TrainOptions) -> Result<CvReport, DetectError> {
    let oof = out_of_fold(samples, k, opts, None)?;
    Ok(score(&oof.samples, &oof.predictions))
}

/// k-fold cross-validation by linfa: the set shuffled by a generator seeded from
/// `opts.seed` ([`TrainingSet`]'s `shuffle`), cut into k folds (`iter_fold`), a model
/// trained without each fold judging it. `progress` is told of each fold's rounds, its phase
/// prefixed `fold i/k`.
pub fn out_of_fold(samples: &[Sample], k: usize, opts: &TrainOptions, progress: Option<OnProgress>) -> Result<OutOfFold, DetectError> {
    if k < 2 || samples.len() < 2 * k {
        return Err(TrainError::Folds { k, records: samples.len() }.into());
    }
    let mut set = training_set(samples)?.shuffle(&mut ChaCha8Rng::seed_from_u64(opts.seed ^ 0x5eed));
    let fold = AtomicUsize::new(0);
    let fit = |train: &linfa::DatasetView<f64, Truth, Ix1>| {
        let i = fold.fetch_add(1, Ordering::Relaxed) + 1;
        let report = |phase: &str, done: usize, total: usize| {
            if let Some(p) = progress {
                p(&format!("fold {i}/{k} {phase}"), done, total);
            }
        };
        Trainer { opts, progress: Some(&report) }.fit(train)
    };
    let (mut judged, mut predictions) = (Vec::with_capacity(samples.len()), Vec::with_capacity(samples.len()));
    for (model, valid) in set.iter_fold(k, fit) {
        let model = model?;
        let p: Vec<Prediction> = Predict::predict(&model, &valid.records);
        for (row, t) in valid.records.outer_iter().zip(valid.targets.iter()) {
            judged.push(Sample { values: row.to_vec(), label: t.label, delta_mm: t.delta_mm, lambda_m: t.lambda_m });
        }
        predictions.extend(p);
    }
    let left_over = samples.len() - judged.len();
    Ok(OutOfFold { samples: judged, predictions, left_over })
}

/// The smooth threshold chosen from out-of-fold predictions (made without a threshold).
#[derive(Clone, Copy, Debug)]
pub struct SmoothThreshold {
    /// Smooth probability at or above which a record is called smooth.
    pub threshold: f64,
    /// Out-of-fold share of smooth records called defective, without and with the threshold.
    pub false_alarm: (f64, f64),
    /// Out-of-fold share of defective records called smooth, without and with the threshold.
    pub missed: (f64, f64),
}

/// The largest smooth threshold whose out-of-fold smooth false-alarm rate is at most `target`
/// (the least defective records given up for it), or, when none reaches it, the one with the
/// fewest; None when no record is smooth. A record is smooth or defective as recorded (a
/// one-channel record by the rail it has, as [`Model::predict`] folds its probabilities).
pub fn choose_smooth_threshold(samples: &[Sample], oof: &[Prediction], target: f64) -> Option<SmoothThreshold> {
    let smooth = Label { class: Class::Smooth, side: DefectSide::None }.index()?;
    let is_smooth: Vec<bool> = samples.iter().map(|s| s.recorded_label().class == Class::Smooth).collect();
    let rates = |t: Option<f64>| {
        let called = |p: &Prediction| p.label.class == Class::Smooth || t.is_some_and(|t| p.probabilities[smooth] >= t);
        let (mut ns, mut fa, mut nd, mut miss) = (0usize, 0usize, 0usize, 0usize);
        for (&smooth_record, p) in is_smooth.iter().zip(oof) {
            if smooth_record {
                ns += 1;
                fa += usize::from(!called(p));
            } else {
                nd += 1;
                miss += usize::from(called(p));
            }
        }
        (fa as f64 / ns.max(1) as f64, miss as f64 / nd.max(1) as f64, ns)
    };
    let (fa0, miss0, ns) = rates(None);
    if ns == 0 {
        return None;
    }
    // Candidate thresholds: the smooth probabilities of the smooth records (highest first).
    let mut cand: Vec<f64> = is_smooth
        .iter()
        .zip(oof)
        .filter(|(s, _)| **s)
        .map(|(_, p)| p.probabilities[smooth])
        .filter(|v| *v > 0.0)
        .collect();
    cand.push(1.0);
    cand.sort_by(|a, b| b.total_cmp(a));
    cand.dedup();
    // The first (largest) that meets the target, else the smallest (fewest false alarms).
    let t = cand.iter().copied().find(|&t| rates(Some(t)).0 <= target).or_else(|| cand.last().copied())?;
    let (fa, miss, _) = rates(Some(t));
    Some(SmoothThreshold { threshold: t, false_alarm: (fa0, fa), missed: (miss0, miss) })
}

impl CvReport {
    /// linfa's confusion matrix as text (rows = truth, columns = prediction, by label index),
    /// then each label's name, records, recall and precision.
    pub fn confusion_text(&self) -> String {
        let Some(cm) = &self.confusion else { return "  no records\n".into() };
        let pct = |v: f64| if v.is_nan() { "-".to_string() } else { format!("{:.1} %", 100.0 * v) };
        let mut s = String::from("confusion matrix (rows: true label, columns: predicted label):");
        s.push_str(&format!("{cm:?}"));
        s.push_str(&format!("  {:>3} {:<24} {:>7} {:>8} {:>10}\n", "", "label", "records", "recall", "precision"));
        for l in &self.per_label {
            let name = self.labels.get(l.label).map_or("?", String::as_str);
            s.push_str(&format!("  {:>3} {:<24} {:>7} {:>8} {:>10}\n", l.label, name, l.records, pct(l.recall), pct(l.precision)));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(label: usize) -> Sample {
        Sample { values: Vec::new(), label: Label::all()[label], delta_mm: [0.0; 2], lambda_m: [0.1; 2] }
    }

    fn prediction(label: usize) -> Prediction {
        Prediction { label: Label::all()[label], probabilities: vec![0.0; 9], delta_mm: [0.0; 2], lambda_m: [0.1; 2] }
    }

    /// A one-channel feature vector gets a label of its own rail's weld only, with all the
    /// probability on such labels; the other rail gets no δ.
    #[test]
    fn a_one_channel_vector_gets_a_label_its_rail_can_show() {
        let model = crate::verdict::shipped_model().unwrap();
        let names = feature_names();
        for (kept, lost) in [("left.", 1), ("right.", 0)] {
            // Every feature of the kept side and the record's own (not the other side's, not
            // across) at a loud impact's values: the impact score and peaks high.
            let mut v = vec![f64::NAN; names.len()];
            for (i, n) in names.iter().enumerate() {
                if n.starts_with(kept) {
                    v[i] = 1.0;
                }
            }
            let p = model.predict(&v);
            assert_eq!(p.label.signs()[lost], 0.0, "{}", p.label.name());
            assert_eq!(p.delta_mm[lost], 0.0);
            let total: f64 = p.probabilities.iter().sum();
            assert!((total - 1.0).abs() < 1e-9, "{total}");
            for (k, l) in Label::all().into_iter().enumerate() {
                if l.signs()[lost] != 0.0 {
                    assert_eq!(p.probabilities[k], 0.0, "{}", l.name());
                }
            }
        }
    }

    /// A one-channel record is scored on its own rail's weld: a convex pair seen on the left
    /// is right when called one-sided-convex/left, and the right rail's δ is not counted.
    #[test]
    fn a_one_channel_sample_is_scored_on_the_rail_it_has() {
        let names = feature_names();
        let mut values = vec![f64::NAN; names.len()];
        values[index_of("left.p2p_n")] = 1.0;
        let truth = Sample { values, label: Label::all()[1], delta_mm: [0.3, 0.2], lambda_m: [0.1; 2] };
        let shown = truth.as_recorded();
        assert_eq!(shown.label.name(), "one-sided-convex/left");
        assert_eq!(shown.delta_mm, [0.3, 0.0]);
        let called = Prediction { label: shown.label, probabilities: vec![0.0; 9], delta_mm: [0.3, 0.0], lambda_m: [0.1; 2] };
        let r = score(&[truth.clone()], &[called]);
        assert_eq!((r.accuracy, r.delta_rms_rel), (1.0, 0.0));
        // Two channels: scored on the whole label.
        let mut both = truth;
        both.values[index_of("right.p2p_n")] = 1.0;
        assert_eq!(both.as_recorded().label, Label::all()[1]);
    }

    /// The figures from linfa's confusion matrix are the counts by hand, with linfa's order of
    /// labels (sorted; reversed for two) and its orientation (rows = truth).
    #[test]
    fn scores_from_linfa_match_hand_counts() {
        // Truth 0 0 0 0 3 3 5, predicted 0 0 0 3 3 5 5: three labels.
        let truth: Vec<Sample> = [0, 0, 0, 0, 3, 3, 5].map(sample).to_vec();
        let pred: Vec<Prediction> = [0, 0, 0, 3, 3, 5, 5].map(prediction).to_vec();
        let r = score(&truth, &pred);
        assert_eq!(r.records, 7);
        assert!((r.accuracy - 5.0 / 7.0).abs() < 1e-6);
        // Recalls 3/4, 1/2, 1/1; precisions 3/3, 1/2, 1/2.
        let want = [(0, 4, 0.75, 1.0), (3, 2, 0.5, 0.5), (5, 1, 1.0, 0.5)];
        assert_eq!(r.per_label.len(), 3);
        for (l, (label, records, recall, precision)) in r.per_label.iter().zip(want) {
            assert_eq!((l.label, l.records), (label, records));
            assert!((l.recall - recall).abs() < 1e-6 && (l.precision - precision).abs() < 1e-6, "{l:?}");
        }
        assert!((r.balanced_accuracy - (0.75 + 0.5 + 1.0) / 3.0).abs() < 1e-6);
        assert!((r.smooth_false_alarm - 0.25).abs() < 1e-6);
        // Two labels: linfa puts the larger first; the figures still go to the right label.
        let truth: Vec<Sample> = [0, 0, 0, 4].map(sample).to_vec();
        let pred: Vec<Prediction> = [0, 4, 4, 4].map(prediction).to_vec();
        let r = score(&truth, &pred);
        let by = |label: usize| *r.per_label.iter().find(|l| l.label == label).unwrap();
        assert_eq!((by(0).records, by(4).records), (3, 1));
        assert!((by(0).recall - 1.0 / 3.0).abs() < 1e-6 && (by(0).precision - 1.0).abs() < 1e-6);
        assert!((by(4).recall - 1.0).abs() < 1e-6 && (by(4).precision - 1.0 / 3.0).abs() < 1e-6);
        assert!((r.smooth_false_alarm - 2.0 / 3.0).abs() < 1e-6);
        // A label only predicted has no recall and is left out of the balanced accuracy.
        let r = score(&[0, 0].map(sample), &[0, 7].map(prediction));
        assert!((r.balanced_accuracy - 0.5).abs() < 1e-6, "{r:?}");
        // No records: zeros and no matrix, no NaN.
        let r = score(&[], &[]);
        assert!(r.confusion.is_none() && r.accuracy == 0.0 && r.balanced_accuracy == 0.0 && r.smooth_false_alarm == 0.0);
        assert!(!r.confusion_text().contains("NaN"));
    }

    /// The smooth threshold counts a record smooth as recorded: a left-only record of a right
    /// rail's weld is smooth, and the model naming its left rail defective is a false alarm.
    #[test]
    fn the_smooth_threshold_counts_a_one_channel_record_by_the_rail_it_has() {
        let names = feature_names();
        let p2p = |side: &str| names.iter().position(|n| *n == format!("{side}.p2p_n")).unwrap();
        let values = |rails: [bool; 2]| {
            let mut v = vec![f64::NAN; names.len()];
            for (k, side) in ["left", "right"].into_iter().enumerate() {
                if rails[k] {
                    v[p2p(side)] = 1.0;
                }
            }
            v
        };
        let (smooth, convex, right_weld) = (0, 1, 4);
        let record = |label: usize, rails: [bool; 2]| Sample { values: values(rails), ..sample(label) };
        let said = |p_smooth: f64| {
            let mut p = prediction(if p_smooth >= 0.5 { smooth } else { convex });
            p.probabilities[smooth] = p_smooth;
            p.probabilities[convex] = 1.0 - p_smooth;
            p
        };
        let both = [true, true];
        let mut samples: Vec<Sample> = [smooth; 4].map(|l| record(l, both)).to_vec();
        let mut oof: Vec<Prediction> = [0.9, 0.5, 0.2, 0.05].map(said).to_vec();
        // The left-only record of a right weld, its left rail called convex.
        samples.push(record(right_weld, [true, false]));
        oof.push(said(0.01));
        samples.extend([convex; 4].map(|l| record(l, both)));
        oof.extend([0.3, 0.1, 0.02, 0.01].map(said));
        // No false alarm allowed: down to the left-only record's 0.01 (by the full label, a
        // defective record, 0.05 would do).
        let t = choose_smooth_threshold(&samples, &oof, 0.0).unwrap();
        assert_eq!(t.threshold, 0.01);
        assert!((t.false_alarm.0 - 3.0 / 5.0).abs() < 1e-12 && t.false_alarm.1 == 0.0, "{t:?}");
        assert!(t.missed.0 == 0.0 && t.missed.1 == 1.0, "{t:?}");
        // One false alarm in five allowed: 0.05.
        assert_eq!(choose_smooth_threshold(&samples, &oof, 0.2).unwrap().threshold, 0.05);
    }
}
