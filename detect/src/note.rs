//! Notes: what a command could not measure or had to assume, as a stable code (for programs)
//! and a plain-language message (for people). The codes are part of the output contract
//! (docs/output.md): they are serialized kebab-case and never renamed within a schema.

use serde::Serialize;

/// What a note is about. Serialized kebab-case, e.g. `speed-unknown`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum NoteCode {
    /// The train speed is unknown: amplitude features are not scaled and count as missing.
    AmplitudeUnscaled,
    /// The sample rate puts some frequency bands above Nyquist: their features are missing.
    BandsAboveNyquist,
    /// A rail's ABA channel is absent: its features and the cross-side ones are missing.
    ChannelMissing,
    /// A rail's ABA channel is flat (a dead sensor or cable, `flat::FLAT_ABA_RMS_MPS2`): not
    /// assessable.
    ChannelFlat,
    /// The matched filters could not run (need a speed, 1.2 m of track and filters for the
    /// record's channels: a model made before the one-box filters has none for one channel).
    MatchedFiltersMissing,
    /// The record spans less track than some features need (a triggered clip): those features
    /// are missing.
    RecordShort,
    /// No impact stood out of the noise: the loudest moment was used instead.
    NoImpact,
    /// The speed is unknown to the detector: its confidence is lowered.
    SpeedUnknown,
    /// The speed is outside the speeds the detector was trained on: confidence lowered.
    SpeedOutsideTrained,
    /// The sample rate is below the lowest the detector was trained on (the high bands are
    /// lost): not assessable, confidence lowered.
    SampleRateLow,
    /// The sample rate is above the highest the detector was trained on: not assessable,
    /// confidence lowered.
    SampleRateHigh,
    /// The model gives a rail's sign less than `verdict::SIGN_CONFIDENCE` of its probability:
    /// not assessable.
    SignUncertain,
    /// A scanned event the model calls smooth by its smooth threshold yet holds more likely a
    /// weld than not (`verdict::WELD_ODDS`): reported as its most probable weld, not
    /// assessable.
    WeakEvidence,
    /// Fewer ABA channels than the detector was trained on (or the calibration covers): not
    /// assessable; the missing rail gets no δ.
    ChannelsFewer,
    /// The speed is outside the calibration's sweep: not assessable.
    SpeedOutsideCalibrated,
    /// The sample rate is not one the calibration's records were made at: not assessable.
    SampleRateOutsideCalibrated,
    /// The detected class (sign, one-sided or mixed) is not one the calibration swept: not
    /// assessable.
    ClassOutsideCalibrated,
    /// The detected weld length is outside the calibration's: not assessable.
    WavelengthOutsideCalibrated,
    /// The detector's verdict is not assessable, so neither is the force read on its class.
    DetectorNotAssessable,
    /// A rail's ABA peak is below the smallest calibrated weld's at this speed: not assessable
    /// (a record in g read as m/s² looks like this).
    AbaBelowCalibrated,
    /// A rail's ABA reads, on the calibration's relation, as a weld taller than the heights
    /// the detector was trained on: its δ holds at the tallest trained (a lower bound); not
    /// assessable by `detect` (`assess` reads the force on the relation).
    HeightAboveTrained,
    /// A rail the detector calls smooth is quieter than the smallest calibrated weld beside a
    /// louder one (so not units read wrong): within limits (informs).
    QuietRail,
    /// A rail's estimate left the range its relation holds in (no number is given): not
    /// assessable.
    EstimateOutOfRange,
    /// A record that ends before the weld's passage does (a clip cut short): its peaks are lower
    /// bounds; not assessable unless a side is over the limit even so.
    PassageCut,
    /// A scanned record's first milliseconds, where the scan's high-pass settles, were not
    /// searched for an impact (informs).
    StartNotSearched,
    /// A rail whose weld the record cannot name (its sign, class, length or other rail not
    /// known) reads over the force limit whatever weld it is: exceeds.
    ExceedsAnyReading,
    /// The speed is outside the ABA table's speeds: the table was held at its edge.
    HeightTableHeld,
    /// The ABA is above the table: the weld height was extrapolated.
    HeightExtrapolated,
    /// The force limit differs from the calibration's: the allowable speed is scaled.
    ForceLimitDiffers,
    /// The force is within the limit but its interval reaches it (at the running speed, or at
    /// a lower one: the allowable speed interval's lower end below the running speed).
    ForceIntervalReachesLimit,
    /// The weld height is outside the range the critical-speed law was fitted on.
    HeightOutsideLaw,
    /// The allowable speed is above the solver's validated range and reported capped.
    AllowableSpeedCapped,
    /// Within the limit at the running speed, but the force at this weld height reaches the
    /// limit at a lower one (a dip's force is not monotonic in speed): running slower can
    /// exceed.
    AllowableSpeedBelowRunning,
    /// The static wheel load is outside the loads over which the force's shift with load is
    /// checked: not assessable.
    WheelLoadOutsideValidated,
    /// No static wheel load was given: the record is read at the calibration's, with the
    /// spread's wider load-unknown interval (informs; the record stays assessable).
    WheelLoadNotGiven,
    /// A scanned record with no event spans less track than its detection threshold is read
    /// over: welds crowded in it can raise the threshold above themselves.
    FloorSpanShort,
}

/// The code as the output contract spells it, e.g. `speed-unknown`.
impl std::fmt::Display for NoteCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // A unit variant serializes as its kebab-case name.
        match serde_json::to_value(self) {
            Ok(serde_json::Value::String(s)) => f.write_str(&s),
            _ => write!(f, "{self:?}"),
        }
    }
}

/// One note: a code and its message.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Note {
    pub code: NoteCode,
    pub message: String,
}

impl Note {
    pub fn new(code: NoteCode, message: impl Into<String>) -> Note {
        Note { code, message: message.into() }
    }
}

/// The message alone, as text output prints it.
impl std::fmt::Display for Note {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_note_serializes_as_code_and_message() {
        let n = Note::new(NoteCode::SpeedOutsideTrained, "speed 90 km/h outside the trained range");
        let v = serde_json::to_value(&n).unwrap();
        assert_eq!(v, serde_json::json!({"code": "speed-outside-trained", "message": "speed 90 km/h outside the trained range"}));
        assert_eq!(n.to_string(), "speed 90 km/h outside the trained range");
    }
}
