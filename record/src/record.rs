//! The record: the time series of one wheelset over one stretch of track.

use std::collections::HashSet;
use std::path::PathBuf;

use crate::error::{Location, RecordError, quoted};
use crate::side::Side;

/// Column names the reader gives a meaning to (matched case-insensitively).
pub(crate) const TIME: &str = "time_s";
pub(crate) const ABA_LEFT: &str = "aba_left";
pub(crate) const ABA_RIGHT: &str = "aba_right";
pub(crate) const FORCE_LEFT: &str = "force_left_kn";
pub(crate) const FORCE_RIGHT: &str = "force_right_kn";
pub(crate) const SPEED: &str = "speed_kmh";
pub(crate) const RESERVED_COLUMNS: [&str; 6] =
    [TIME, ABA_LEFT, ABA_RIGHT, FORCE_LEFT, FORCE_RIGHT, SPEED];

/// Metadata keys whose values the reader and writer keep in step with the data.
pub(crate) const META_UNITS: &str = "units";
pub(crate) const META_SPEED: &str = SPEED;
/// The static load of one wheel of the vehicle that made the record, kN (`assess` reads it).
pub(crate) const META_WHEEL_LOAD: &str = "wheel_load_kn";

/// One record in memory. All channels have `time_s.len()` samples.
///
/// As read, ABA is in m/s², upward positive (units converted, sign flipped if asked), and the
/// metadata describe the data as held: `units` (if present) says `m/s^2`, and `speed_kmh` is
/// present exactly when [`Record::speed_kmh`] is, with its value. The fields are the truth;
/// [`crate::write_record`] writes `units` and `speed_kmh` from them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// The file it was read from (or the name given to [`crate::parse_record`]).
    pub source: Option<PathBuf>,
    /// `# key = value` lines, in file order; keys are unique (ASCII case-insensitive).
    pub metadata: Vec<(String, String)>,
    /// Sample times, s, strictly increasing and uniform.
    pub time_s: Vec<f64>,
    /// Left axle box acceleration, m/s², upward positive.
    pub aba_left: Option<Vec<f64>>,
    /// Right axle box acceleration, m/s², upward positive.
    pub aba_right: Option<Vec<f64>>,
    /// Left wheel–rail contact force, kN (simulated records).
    pub force_left_kn: Option<Vec<f64>>,
    /// Right wheel–rail contact force, kN (simulated records).
    pub force_right_kn: Option<Vec<f64>>,
    /// Train speed, km/h: from `ReadOptions`, else the header, else the mean of a `speed_kmh`
    /// column.
    pub speed_kmh: Option<f64>,
    /// Other numeric columns (e.g. `position_km`), in file order, names as written.
    pub extra: Vec<(String, Vec<f64>)>,
}

impl Record {
    /// A record with these sample times, no metadata and no channels.
    pub fn new(time_s: Vec<f64>) -> Record {
        Record {
            time_s,
            ..Record::default()
        }
    }

    /// The train speed, km/h, where the record states one that can be used (finite, above 0).
    pub fn known_speed_kmh(&self) -> Option<f64> {
        self.speed_kmh.filter(|v| v.is_finite() && *v > 0.0)
    }

    /// Sample rate, Hz: (samples − 1) over the time span; NaN with fewer than two samples or
    /// a span that is not positive.
    pub fn sample_rate_hz(&self) -> f64 {
        1.0 / self.dt_s()
    }

    /// Mean sample step, s: the time span over (samples − 1); NaN with fewer than two
    /// samples or a span that is not positive.
    pub fn dt_s(&self) -> f64 {
        match (self.time_s.first(), self.time_s.last()) {
            (Some(&first), Some(&last)) if self.time_s.len() >= 2 && last > first => {
                (last - first) / (self.time_s.len() - 1) as f64
            }
            _ => f64::NAN,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// ABA of one side, m/s², upward positive.
    pub fn aba(&self, side: Side) -> Option<&[f64]> {
        match side {
            Side::Left => self.aba_left.as_deref(),
            Side::Right => self.aba_right.as_deref(),
        }
    }

    /// Contact force of one side, kN.
    pub fn force_kn(&self, side: Side) -> Option<&[f64]> {
        match side {
            Side::Left => self.force_left_kn.as_deref(),
            Side::Right => self.force_right_kn.as_deref(),
        }
    }

    /// The value of a metadata key (ASCII case-insensitive).
    pub fn meta(&self, key: &str) -> Option<&str> {
        self.metadata
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(key))
            .map(|(_, v)| v.as_str())
    }

    /// A metadata value read as a number the way the reader reads one (spaces and one pair of
    /// quotes around it allowed): None without the key, `Err` with the value when it is none.
    pub fn meta_number(&self, key: &str) -> Option<Result<f64, &str>> {
        self.meta(key).map(|v| crate::header::clean(v).parse::<f64>().map_err(|_| v))
    }

    /// Sets a metadata pair: replaces the pair with this key (ASCII case-insensitive) where
    /// there is one, else appends it.
    pub fn set_meta(&mut self, key: impl Into<String>, value: impl ToString) {
        let key = key.into();
        let value = value.to_string();
        match self
            .metadata
            .iter_mut()
            .find(|(k, _)| k.eq_ignore_ascii_case(&key))
        {
            Some(pair) => *pair = (key, value),
            None => self.metadata.push((key, value)),
        }
    }

    /// The name for messages: the source path as given, or `<record>`.
    pub fn name(&self) -> String {
        match &self.source {
            Some(path) => path.display().to_string(),
            None => "<record>".to_string(),
        }
    }

    /// All channels by column name, in column order (time first, then ABA, force, extras).
    pub fn columns(&self) -> Vec<(&str, &[f64])> {
        let mut cols: Vec<(&str, &[f64])> = vec![(TIME, &self.time_s)];
        let named = [
            (ABA_LEFT, &self.aba_left),
            (ABA_RIGHT, &self.aba_right),
            (FORCE_LEFT, &self.force_left_kn),
            (FORCE_RIGHT, &self.force_right_kn),
        ];
        for (name, channel) in named {
            if let Some(values) = channel {
                cols.push((name, values));
            }
        }
        for (name, values) in &self.extra {
            cols.push((name, values));
        }
        cols
    }

    /// Checks that the record can be written as it is: every channel as long as `time_s`, at
    /// least one ABA channel, extra column names and metadata that a file can hold (no
    /// commas, quotes or line breaks in names, no `=` in keys, no padding, no repeats). The
    /// time base and the values are checked by reading the written text back
    /// (see [`crate::write_record`]).
    ///
    /// # Errors
    /// [`RecordError::Invalid`], saying what is wrong.
    pub fn check(&self) -> Result<(), RecordError> {
        self.check_as(&self.name())
    }

    /// [`Record::check`], naming `name` in errors.
    pub(crate) fn check_as(&self, name: &str) -> Result<(), RecordError> {
        let at = Location::file(name);
        let invalid = |message: String| RecordError::Invalid {
            at: at.clone(),
            message,
        };
        if self.aba_left.is_none() && self.aba_right.is_none() {
            return Err(invalid(
                "no ABA channel, expected aba_left or aba_right".into(),
            ));
        }
        // Names seen so far, ASCII lower case (a set: a record may have 10⁵ columns).
        let mut seen: HashSet<String> = RESERVED_COLUMNS.iter().map(|c| c.to_string()).collect();
        for (name, _) in &self.extra {
            if let Some(problem) = name_problem(name, COLUMN_RESERVED) {
                return Err(invalid(format!("extra column name {} {problem}", quoted(name))));
            }
            if !seen.insert(name.to_ascii_lowercase()) {
                return Err(invalid(format!(
                    "extra column name {} repeats a column name",
                    quoted(name)
                )));
            }
        }
        for (name, values) in self.columns() {
            if values.len() != self.time_s.len() {
                return Err(invalid(format!(
                    "column {name} has {} samples, expected {} as in time_s",
                    values.len(),
                    self.time_s.len()
                )));
            }
        }
        let mut keys: HashSet<String> = HashSet::with_capacity(self.metadata.len());
        for (key, value) in &self.metadata {
            let lower = key.to_ascii_lowercase();
            if let Some(problem) = name_problem(key, META_KEY_RESERVED) {
                return Err(invalid(format!("metadata key {} {problem}", quoted(key))));
            }
            if lower.starts_with("weldcheck-record") {
                return Err(invalid(format!(
                    "metadata key {} would read as the version line",
                    quoted(key)
                )));
            }
            if value.contains(['\n', '\r']) || value.trim() != value {
                return Err(invalid(format!(
                    "metadata value {} of {} has a line break or surrounding spaces",
                    quoted(value),
                    quoted(key)
                )));
            }
            if !keys.insert(lower) {
                return Err(invalid(format!("metadata key {} given twice", quoted(key))));
            }
        }
        Ok(())
    }
}

/// Characters a column name cannot hold: the CSV delimiter and quote.
pub(crate) const COLUMN_RESERVED: &[char] = &[',', '"'];
/// Characters a metadata key cannot hold: the `key = value` separator.
pub(crate) const META_KEY_RESERVED: &[char] = &['='];

/// Why a column name or metadata key cannot be written, if it cannot. The reader refuses the
/// same names, so every record read can be written back.
pub(crate) fn name_problem(name: &str, forbidden: &[char]) -> Option<&'static str> {
    if name.is_empty() {
        Some("is empty")
    } else if name.trim() != name {
        Some("has surrounding spaces")
    } else if name.contains(char::is_control) {
        Some("has a control character")
    } else if name.contains(forbidden) {
        Some("has a character the file format reserves")
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A number as the reader takes one: padded or quoted; None without the key.
    #[test]
    fn a_metadata_number_reads_as_the_reader_reads_it() {
        let mut r = Record::new(vec![0.0]);
        r.set_meta("a", " \"80\" ");
        r.set_meta("b", "x");
        assert_eq!(r.meta_number("A"), Some(Ok(80.0)));
        assert_eq!(r.meta_number("b"), Some(Err("x")));
        assert_eq!(r.meta_number("c"), None);
    }

    #[test]
    fn rate_from_time_column() {
        let r = Record::new((0..101).map(|i| i as f64 * 0.0005).collect());
        assert!((r.sample_rate_hz() - 2000.0).abs() < 1e-9);
        assert!((r.dt_s() - 0.0005).abs() < 1e-15);
        assert!(Record::new(vec![1.0]).sample_rate_hz().is_nan());
        assert!(Record::new(vec![]).dt_s().is_nan());
        assert!(Record::new(vec![1.0, 0.5]).dt_s().is_nan());
    }

    #[test]
    fn meta_replaces_or_appends() {
        let mut r = Record::new(vec![]);
        r.set_meta("speed_kmh", 300);
        r.set_meta("site", "A");
        r.set_meta("Speed_kmh", 250.5);
        assert_eq!(
            r.metadata,
            vec![
                ("Speed_kmh".into(), "250.5".into()),
                ("site".into(), "A".into())
            ]
        );
        assert_eq!(r.meta("SPEED_KMH"), Some("250.5"));
        assert_eq!(r.meta("none"), None);
    }

    #[test]
    fn sides_and_name() {
        let mut r = Record::new(vec![0.0, 1.0]);
        r.aba_right = Some(vec![1.0, 2.0]);
        r.force_left_kn = Some(vec![3.0, 4.0]);
        assert_eq!(r.aba(Side::Left), None);
        assert_eq!(r.aba(Side::Right), Some(&[1.0, 2.0][..]));
        assert_eq!(r.force_kn(Side::Left), Some(&[3.0, 4.0][..]));
        assert_eq!(r.force_kn(Side::Right), None);
        assert_eq!(r.name(), "<record>");
        r.source = Some("data/x.csv".into());
        assert_eq!(r.name(), "data/x.csv");
        assert_eq!(r.len(), 2);
        assert!(!r.is_empty());
    }

    #[test]
    fn check_catches_what_a_file_cannot_hold() {
        let mut r = Record::new(vec![0.0, 1.0]);
        assert!(r.check().is_err(), "no ABA");
        r.aba_left = Some(vec![0.0]);
        assert!(
            r.check()
                .unwrap_err()
                .to_string()
                .contains("aba_left has 1 samples")
        );
        r.aba_left = Some(vec![0.0, 0.0]);
        r.check().unwrap();
        r.extra.push(("a,b".into(), vec![0.0, 0.0]));
        assert!(r.check().is_err());
        r.extra[0].0 = "ABA_LEFT".into();
        assert!(r.check().is_err());
        r.extra[0].0 = "position_km".into();
        r.check().unwrap();
        r.metadata.push(("a=b".into(), "c".into()));
        assert!(r.check().is_err());
        r.metadata[0] = ("note".into(), "two\nlines".into());
        assert!(r.check().is_err());
        r.metadata[0] = ("note".into(), "fine = ok".into());
        r.metadata.push(("NOTE".into(), "again".into()));
        assert!(r.check().is_err());
        r.metadata.pop();
        r.check().unwrap();
    }
}
