//! A record given as columns instead of text (a row of a Parquet training set), checked by the
//! text reader's rules so that it becomes the same [`Record`] its CSV file would.

use std::path::PathBuf;

use crate::error::{Location, RecordError};
use crate::read::ReadOptions;
use crate::record::{META_SPEED, META_UNITS, Record};
use crate::speed::check_option;
use crate::timebase::check_timebase;
use crate::units::Units;
use crate::write::TIME_DECIMALS;

/// Checks and finishes a record given as columns: `raw` holds the metadata and channels as a
/// file would (its `source`, `speed_kmh` and `extra` are ignored); `name` names it in errors
/// and becomes its `source`. The rules are the text reader's: at least one ABA channel, every
/// channel as long as `time_s` and finite, the time base of [`crate::read_record`] (with the
/// resolution of a written file's time column, 10^-[`TIME_DECIMALS`] s), metadata keys unique,
/// units and speed from `opts` else the metadata.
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
        (None, Some(text)) => match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => Some(v),
            _ => return Err(RecordError::Speed { at, what: "metadata speed_kmh".into(), found: text.to_string() }),
        },
        (None, None) => None,
    };
    let factor = units.to_mps2() * if opts.flip_sign { -1.0 } else { 1.0 };
    let mut record = Record { source: Some(PathBuf::from(name)), speed_kmh, extra: Vec::new(), ..raw };
    for aba in [record.aba_left.as_mut(), record.aba_right.as_mut()].into_iter().flatten() {
        if let Some(v) = aba.iter().find(|v| !(**v * factor).is_finite()) {
            return Err(RecordError::NonFinite { at, column: "aba".into(), found: format!("{v} {units}, which overflows in m/s^2") });
        }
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
