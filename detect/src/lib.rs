//! weldcheck-detect: finding wheel–rail impacts in axle box acceleration, the features that
//! describe them, and the classifier that names the weld defect.

pub mod error;
pub mod evaluate;
pub mod flat;
pub mod impact;
pub mod phase;
pub mod scan;
pub mod signal;

pub use error::DetectError;
pub use impact::{Impact, ImpactOptions, WindowPeaks, find_impacts, passage_peaks, window_peaks};
pub mod features;

pub use features::{Features, SCHEMA_VERSION, extract, extract_near, extract_with, feature_names};
pub mod label;
pub mod note;
pub use note::{Note, NoteCode};
pub mod synth;

pub use label::{Class, DefectSide, Label};
pub mod gbdt;
pub mod model;
pub mod training;
pub mod trees;
pub mod verdict;

pub use model::{Model, Prediction, Sample, TrainOptions};
pub use verdict::{Judgement, TrainedDomain, Verdict, judge, judge_window};
