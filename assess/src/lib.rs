//! weldcheck-assess: how a weld's axle-box acceleration becomes a verdict.
//!
//! - [`calibration`]: solver sweeps of convex welds on both rails, the master line
//!   (max force against max upward ABA), the critical speed per weld height found by root
//!   finding on the solver, the law v/v0 = A·(δ/δ0)^−B, and the versioned JSON file.
//! - [`assessment`]: the pipeline's last stage: the detector's verdict (class, side, δ, λ and
//!   the impact window) → the record checked against what the calibration covers → per side
//!   max upward ABA → max force with interval → status against the limit (`ok`, `exceeds`,
//!   `not-assessable`) → weld height → allowable speed → recommendation.
//! - [`spread`]: the force's spread over drawn vehicles, tracks and rough rail (the spread
//!   sweep `weldcheck calibrate` runs), which widens the force interval per speed band.
//! - Building blocks: [`fit`] (least squares with intervals), [`stats`] (Student's t),
//!   [`powerlaw`], [`root`] (Brent), [`estimator`] (ABA → height → force).
//! - [`study`]: the reference study's force limit and critical-speed law, stated once.

pub mod assessment;
pub mod calibration;
pub mod error;
pub mod estimator;
pub mod fit;
pub mod powerlaw;
pub mod relation;
pub mod root;
pub mod spread;
pub mod stats;
pub mod study;

pub use assessment::{AssessOptions, RecordAssessment, SideAssessment, WheelLoad, WheelLoadSource, assess_record, assess_verdict, assess_window, wheel_load};
pub use calibration::{CalibrateOptions, Calibration, calibrate};
pub use error::{AssessError, CalibrationFileError, FitError};

/// The shipped calibration (`data/synthetic/calibration.json`), embedded so the binary works
/// from any directory.
pub const SHIPPED_CALIBRATION: &str = include_str!("../../data/synthetic/calibration.json");

/// The shipped calibration, parsed.
pub fn shipped_calibration() -> Result<Calibration, AssessError> {
    Calibration::from_json(SHIPPED_CALIBRATION, "shipped data/synthetic/calibration.json")
}
