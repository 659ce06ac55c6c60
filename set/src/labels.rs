//! The labels of one generated record: what it was made with, as typed columns.

/// What a generated record was made with (the manifest's columns and more). Class and side
/// are kept as the text `generate` writes (`smooth`, `left`, …): their meaning belongs to the
/// detector.
#[derive(Clone, Debug, PartialEq)]
pub struct Labels {
    /// The record's name in its set: `rec_<index, 6 digits>`.
    pub name: String,
    /// Index of the record in its set (record i depends on the seed and i only).
    pub index: u64,
    pub class: String,
    pub side: String,
    /// Weld height per rail (left, right), mm; negative is a dip.
    pub delta_mm: [f64; 2],
    /// Weld wavelength per rail (left, right), m.
    pub lambda_m: [f64; 2],
    pub speed_kmh: f64,
    /// The simulated maximum contact force per wheel (left, right), kN.
    pub max_force_kn: [f64; 2],
    /// RMS of the sensor noise added to the ABA, m/s².
    pub noise_rms_mps2: f64,
    /// Factor on the sprung mass (the wheel load), 1.
    pub load_factor: f64,
    pub sample_rate_hz: f64,
}

/// The most records (or runs) a set holds: their names carry six digits (`rec_000000` to
/// `rec_999999`), so a text sort of a folder or a manifest is index order, as the readers
/// sort them. At the 6.5 records/s `generate` makes on 2 threads it is 43 hours of work; a
/// larger count is a slip, refused before anything is made or sized by it.
pub const MAX_RECORDS: u64 = 1_000_000;

impl Labels {
    /// The record name of index `index`: `rec_000123`.
    pub fn name_of(index: u64) -> String {
        format!("rec_{index:06}")
    }
}
