//! A record given as columns instead of text (a row of a Parquet training set), checked by the
//! text reader's rules so that it becomes the same [`Record`] its CSV file would.

use std::path::PathBuf;

use crate::error::{Location, RecordError};
use crate::read::{Bound, ReadOptions, check_bound};
use crate::record::{ABA_LEFT, ABA_RIGHT, FORCE_LEFT, FORCE_RIGHT, META_SPEED, META_UNITS, META_WHEEL_LOAD, Record};
use crate::speed::{check_option, check_wheel_load_at, header_speed};
use crate::timebase::check_timebase;
use crate::units::Units;
use crate::write::TIME_DECIMALS;

/// Checks and finishes a record given as columns: `raw` holds the metadata and channels as a
/// file would (its `source`, `speed_kmh` and `extra` are ignored); `name` names it in errors
/// and becomes its `source`. The rules are the text reader's: at least one ABA channel, every
/// channel as long as `time_s` and finite, the time base of [`crate::read_record`] (with the
/// resolution of a written file's time column, 10^-[`TIME_DECIMALS`] s), metadata keys unique,
/// units and speed from `opts` else the metadata, a metadata `speed_kmh` and `wheel_load_kn`
/// in their ranges, and ABA and force samples within their physical bounds
/// ([`crate::MAX_ABA_G`], [`crate::MAX_FORCE_KN`]).
///
/// # Errors
/// The [`RecordError`] the text reader gives for the same fault, located at `name`.
pub fn record_from_columns(raw: Record, name: &str, opts: &ReadOptions) -> Result<Record, RecordError> {
    let at = Location::file(name);
    check_option(opts.speed_kmh, name)?;
    if raw.aba_left.is_none() && raw.aba_right.is_none() {
        return Err(RecordError::MissingColumn { at, column: "aba_left or aba_right".into(), found: present(&raw) });
    }
    for (i, (key, _)) in raw.metadata.iter().enumerate() {
        if raw.metadata[..i].iter().any(|(k, _)| k.eq_ignore_ascii_case(key)) {
            return Err(RecordError::Malformed { at, message: format!("metadata key {key:?} given twice, expected each key once") });
        }
    }
    for (column, values) in raw.columns() {
        if values.len() != raw.time_s.len() {
            let message = format!("column {column} has {} samples, expected {} as in time_s", values.len(), raw.time_s.len());
            return Err(RecordError::Malformed { at, message });
        }
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(RecordError::NonFinite { at, column: column.to_string(), found: v.to_string() });
        }
    }
    let resolution_s = 10f64.powi(-(TIME_DECIMALS as i32));
    check_timebase(&raw.time_s, resolution_s, |_| Location::file(name), name)?;
    let units = match opts.units {
        Some(u) => u,
        None => match raw.meta(META_UNITS) {
            Some(text) => Units::parse(text).ok_or_else(|| RecordError::Units { at: at.clone(), found: text.to_string() })?,
            None => Units::default(),
        },
    };
    let speed_kmh = match (opts.speed_kmh, raw.meta(META_SPEED)) {
        (Some(v), _) => Some(v),
        (None, Some(text)) => Some(header_speed(text, at.clone())?),
        (None, None) => None,
    };
    if let Some(text) = raw.meta(META_WHEEL_LOAD) {
        check_wheel_load_at(text, at.clone())?;
    }
    // The text reader's physical bounds, in the record's units (so no ABA overflows in m/s²).
    let to_mps2 = units.to_mps2();
    let bounds = [(ABA_LEFT, &raw.aba_left, Bound::aba(units, to_mps2)), (ABA_RIGHT, &raw.aba_right, Bound::aba(units, to_mps2))]
        .into_iter()
        .chain([(FORCE_LEFT, &raw.force_left_kn, Bound::FORCE), (FORCE_RIGHT, &raw.force_right_kn, Bound::FORCE)]);
    for (column, values, bound) in bounds {
        if let Some(values) = values {
            check_bound(values, &bound, column, |_| at.clone())?;
        }
    }
    let factor = to_mps2 * if opts.flip_sign { -1.0 } else { 1.0 };
    let mut record = Record { source: Some(PathBuf::from(name)), speed_kmh, extra: Vec::new(), ..raw };
    for aba in [record.aba_left.as_mut(), record.aba_right.as_mut()].into_iter().flatten() {
        aba.iter_mut().for_each(|v| *v *= factor);
    }
    if record.meta(META_UNITS).is_some() {
        record.set_meta(META_UNITS, Units::MetresPerSecondSquared);
    }
    if let Some(speed) = speed_kmh {
        record.set_meta(META_SPEED, speed);
    }
    Ok(record)
}

fn present(raw: &Record) -> String {
    raw.columns().iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read::parse_record;

    const NAME: &str = "set.parquet#rec_000001";

    /// 600 samples (30 ms) at 20 kHz: `aba_left` and `force_left_kn` with one sample set to the
    /// values given, and the metadata `meta`.
    fn raw(aba: f64, force_kn: f64, meta: &[(&str, &str)]) -> Record {
        let time_s: Vec<f64> = (0..600).map(|i| f64::from(i) / 20_000.0).collect();
        let mut aba_left = vec![1.0; 600];
        let mut force_left_kn = vec![80.0; 600];
        aba_left[7] = aba;
        force_left_kn[9] = force_kn;
        let metadata = meta.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        Record { metadata, time_s, aba_left: Some(aba_left), force_left_kn: Some(force_left_kn), ..Record::default() }
    }

    /// The record as a file's text, as the text reader reads it.
    fn text(r: &Record) -> String {
        let mut t: String = r.metadata.iter().map(|(k, v)| format!("# {k} = {v}\n")).collect();
        t.push_str("time_s,aba_left,force_left_kn\n");
        for i in 0..r.time_s.len() {
            t.push_str(&format!("{},{},{}\n", r.time_s[i], r.aba_left.as_ref().unwrap()[i], r.force_left_kn.as_ref().unwrap()[i]));
        }
        t
    }

    /// A row beyond the text reader's bounds (ABA ±5000 g, force ±5000 kN, speed 600 km/h, wheel
    /// load 5–250 kN) is refused as that reader refuses its file, naming the row and the column
    /// or key: a 1e200 ABA sample passed into the detector.
    #[test]
    fn a_row_beyond_the_readers_bounds_is_refused_as_a_file_is() {
        let opts = ReadOptions::default();
        record_from_columns(raw(40_000.0, 4_000.0, &[("speed_kmh", "600"), ("wheel_load_kn", "250")]), NAME, &opts).unwrap();
        let cases: [(Record, &str); 6] = [
            (raw(1e200, 80.0, &[]), "column aba_left: 1.000e200 m/s^2 is beyond the physical bound of ±49033 m/s^2"),
            (raw(-5001.0, 80.0, &[("units", "g")]), "column aba_left: -5001 g is beyond the physical bound of ±5000 g"),
            (raw(1.0, 5001.0, &[]), "column force_left_kn: 5001 kN is beyond the physical bound of ±5000 kN"),
            (raw(1.0, 80.0, &[("speed_kmh", "700")]), "metadata speed_kmh: expected a speed > 0 km/h and at most 600 km/h"),
            (raw(1.0, 80.0, &[("wheel_load_kn", "1000")]), "metadata wheel_load_kn: expected a static wheel load of 5 to 250 kN, found \"1000\""),
            (raw(1.0, 80.0, &[("wheel_load_kn", "2")]), "metadata wheel_load_kn: expected a static wheel load of 5 to 250 kN, found \"2\""),
        ];
        for (r, want) in cases {
            let from_text = parse_record(&text(&r), "f.csv", &opts).unwrap_err().to_string();
            assert!(from_text.contains(want), "the text reader: {from_text}");
            let e = record_from_columns(r, NAME, &opts).unwrap_err().to_string();
            assert!(e.starts_with(&format!("{NAME}: {want}")), "{e}");
        }
    }
}
