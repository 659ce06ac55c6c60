//! weldcheck-set: a generated training set on disk, above the record format.
//!
//! - [`SetInfo`]: `set.json`, what makes a set (seed, count, shards, flags, base parameters).
//! - [`ShardInfo`]: what one shard's file says of itself (seed, shard K of N, count,
//!   generator), as `# key = value` lines of a CSV manifest or key-value metadata of a
//!   Parquet shard.
//! - [`parquet`]: one Parquet file per shard, one row per record with its labels as typed
//!   columns (schema in `docs/training-sets.md`), written a row group at a time.
//! - [`check_complete`]: a folder's shards make one whole set (no shard missing or twice, one
//!   seed).
//!
//! A crate of its own so that the record crate stays a plain record format (it knows no
//! labels), and `generate` (the CLI) and `train` (detect) share one definition of a set.

mod complete;
mod error;
mod info;
mod labels;
pub mod parquet;
mod shard;

pub use complete::{Found, Incomplete, check_complete};
pub use error::SetFileError;
pub use info::{SET_FILE, SetInfo, read_set_info};
pub use labels::{Labels, MAX_RECORDS};
pub use shard::{MAX_SHARDS, ShardInfo};
