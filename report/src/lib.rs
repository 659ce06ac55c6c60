//! PNG reports for weldcheck: what a record shows and what the calibration says, drawn so that
//! an engineer can read it at a glance and put it in a maintenance report.
//!
//! - [`render_record_report`]: ABA per rail against time or track position (impact windows
//!   shaded, ABA limit lines), contact force with its limit (the study's 170 kN) when the record
//!   has forces, the amplitude spectrum of the impact window and a spectrogram per rail, under a
//!   caption with the verdict. A simulate report is the same report fed with the simulated forces.
//! - [`render_calibration_report`]: the master line (max contact force against max upward ABA,
//!   points coloured by speed, fit, prediction band, limits) beside the critical-speed curve
//!   (solver points, fitted law, the reference study's law), under a table of the master lines
//!   per weld class and speed band with the ABA at which each reaches the force limit.
//!
//! - [`draw_run_map`]: a long record's run map: both rails' ABA envelope against track
//!   position with every weld event marked in its status colour and the worst labelled, and
//!   detail panels of the worst few (see [`run_map`]).
//!
//! The crate takes plain data (vectors and small structs) and the toolkit's own types for what
//! they model: the rail [`Side`](weldcheck_record::Side), assess's master line and laws, the
//! study's force limit, detect's Hann window. Text is drawn with an embedded DejaVu Sans (no system fonts needed). A PNG is
//! rendered in memory and written through a temporary file and a rename, so it appears whole or
//! not at all. Input with NaN or infinite values is rejected ([`ReportError::NonFinite`]), not
//! drawn with gaps.
//!
//! The spectrum and spectrogram are computed here ([`spectrum`], [`stft`]) with the scaling
//! their docs state, and the page layout is public ([`PageLayout`]) so callers and tests know
//! where each panel is.

mod calibration_report;
mod canvas;
mod class_table;
mod caption;
mod check;
pub mod colormap;
pub mod decimate;
mod error;
mod font;
pub mod layout;
mod panels;
mod png_out;
mod record_report;
pub mod run_map;
pub mod spectrum;
pub mod stft;
mod style;

pub use calibration_report::{
    CalibrationReport, ComparisonFit, CriticalSpeedCurve, MasterLinePanel, PointSet,
    PredictionBand, render_calibration_report,
};
pub use error::ReportError;
pub use layout::{PageLayout, Panel, PanelKind, Rect};
pub use run_map::{
    EventDetail, EventRail, RailEnvelope, RunEvent, RunMap, draw_run_map, status_rank, worst_events,
};
pub use record_report::{
    Caption, DEFAULT_MAX_FREQUENCY_HZ, RecordReport, render_record_report,
};
