//! `set.json`: the description of the set a folder holds.

use std::io;
use std::path::Path;

use crate::error::SetFileError;

/// The set's description beside its records.
pub const SET_FILE: &str = "set.json";

/// What makes a set: record i of it depends on these and i alone.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SetInfo {
    /// `weldcheck <version>`: another version may draw other records.
    pub generator: String,
    pub seed: u64,
    pub count: u64,
    /// N of `--shard K/N` (1 unsharded): shards of another N would give overlapping manifests.
    pub shards: u64,
    pub fast: bool,
    pub fixed_system: bool,
    /// `csv` (a file per record and manifests) or `parquet` (a file per shard); absent in the
    /// `set.json` of an older weldcheck, which wrote CSV only.
    #[serde(default = "csv")]
    pub format: String,
    /// The base parameters (`--config`, or the reference system) as the solver reads them.
    pub base: serde_json::Value,
}

fn csv() -> String {
    "csv".into()
}

impl SetInfo {
    /// The first thing `other` (this run) differs in, as "seed 8, not 7".
    pub fn difference(&self, other: &SetInfo) -> Option<String> {
        let flag = |on: bool, name: &str| if on { format!("with {name}") } else { format!("without {name}") };
        if other.seed != self.seed {
            Some(format!("seed {}, not {}", other.seed, self.seed))
        } else if other.count != self.count {
            Some(format!("count {}, not {}", other.count, self.count))
        } else if other.shards != self.shards {
            Some(format!("{} shards, not {}", other.shards, self.shards))
        } else if other.format != self.format {
            Some(format!("--format {}, not {}", other.format, self.format))
        } else if other.fast != self.fast {
            Some(format!("{}, not {}", flag(other.fast, "--fast"), flag(self.fast, "--fast")))
        } else if other.fixed_system != self.fixed_system {
            Some(format!("{}, not {}", flag(other.fixed_system, "--fixed-system"), flag(self.fixed_system, "--fixed-system")))
        } else if other.generator != self.generator {
            Some(format!("made by {}, not {}", other.generator, self.generator))
        } else if other.base != self.base {
            Some("other base parameters (--config)".into())
        } else {
            None
        }
    }
}

/// The `set.json` of `dir`; `None` where there is none.
///
/// # Errors
/// An unreadable file, or one that is not a set description.
pub fn read_set_info(dir: &Path) -> Result<Option<SetInfo>, SetFileError> {
    let path = dir.join(SET_FILE);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text).map(Some).map_err(|source| SetFileError::BadInfo { path, source }),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(SetFileError::Io { path, action: "read", source }),
    }
}
