//! Whether the shards in one folder make one whole set.

use std::path::{Path, PathBuf};

use crate::info::SetInfo;
use crate::shard::ShardInfo;

/// Why the shards of a folder are not one whole set. Each message names the folder and ends
/// with the way out.
#[derive(Debug, thiserror::Error)]
pub enum Incomplete {
    #[error("{}: seeds {a} and {b} mixed in one folder ({file}){ALLOW}", .dir.display())]
    MixedSeeds { dir: PathBuf, a: u64, b: u64, file: String },
    #[error("{}: shards of {a} and of {b} mixed in one folder ({file}){ALLOW}", .dir.display())]
    MixedShardCounts { dir: PathBuf, a: u64, b: u64, file: String },
    #[error("{}: sets of {a} and of {b} records mixed in one folder ({file}){ALLOW}", .dir.display())]
    MixedCounts { dir: PathBuf, a: u64, b: u64, file: String },
    #[error("{}: shards made by {a} and by {b} mixed in one folder ({file}){ALLOW}", .dir.display())]
    MixedGenerators { dir: PathBuf, a: String, b: String, file: String },
    #[error("{}: shard {k} of {n} twice ({first} and {second}){ALLOW}", .dir.display())]
    Duplicate { dir: PathBuf, k: u64, n: u64, first: String, second: String },
    #[error("{}: {} of {n} missing{ALLOW}", .dir.display(), shard_list(.missing))]
    Missing { dir: PathBuf, missing: Vec<u64>, n: u64 },
    #[error("{}: {file} holds {found} records, expected {expected} (shard {k} of {n} of a set of {count}){ALLOW}", .dir.display())]
    Short { dir: PathBuf, file: String, found: u64, expected: u64, k: u64, n: u64, count: u64 },
}

const ALLOW: &str = "; give --allow-incomplete to use it as it is";

/// "shard 3" or "shards 3, 5, 6" (at most ten listed).
fn shard_list(missing: &[u64]) -> String {
    let shown: Vec<String> = missing.iter().take(10).map(u64::to_string).collect();
    let more = if missing.len() > 10 { format!(" and {} more", missing.len() - 10) } else { String::new() };
    format!("{} {}{more}", if missing.len() == 1 { "shard" } else { "shards" }, shown.join(", "))
}

/// One shard file found in a folder: its name, what it says of itself, the records it holds.
#[derive(Clone, Debug)]
pub struct Found {
    pub file: String,
    pub info: ShardInfo,
    pub records: u64,
}

/// Checks that `found` (the shard files of `dir`) make one whole set: one seed, count,
/// generator and shard count N (those of `set.json` where given, else of the first file),
/// each shard 0..N exactly once, each with all its records. Each `found`'s shard K of N is one
/// [`ShardInfo::check_index`] passes (as read by [`ShardInfo::from_pairs`]): a slot is made
/// per shard.
///
/// # Errors
/// The first fault, as above.
pub fn check_complete(dir: &Path, set: Option<&SetInfo>, found: &[Found]) -> Result<(), Incomplete> {
    let Some(first) = found.first() else { return Ok(()) };
    let dir_buf = dir.to_path_buf();
    let (seed, count, generator) = match set {
        Some(s) => (s.seed, s.count, s.generator.as_str()),
        None => (first.info.seed, first.info.count, first.info.generator.as_str()),
    };
    let n = first.info.shards;
    for f in found {
        let file = f.file.clone();
        let dir = dir_buf.clone();
        if f.info.seed != seed {
            return Err(Incomplete::MixedSeeds { dir, a: seed, b: f.info.seed, file });
        }
        if f.info.count != count {
            return Err(Incomplete::MixedCounts { dir, a: count, b: f.info.count, file });
        }
        if f.info.generator != generator {
            return Err(Incomplete::MixedGenerators { dir, a: generator.to_string(), b: f.info.generator.clone(), file });
        }
        if f.info.shards != n {
            return Err(Incomplete::MixedShardCounts { dir, a: n, b: f.info.shards, file });
        }
    }
    let mut by_shard: Vec<Option<&Found>> = vec![None; n as usize];
    for f in found {
        let slot = &mut by_shard[f.info.shard as usize];
        if let Some(first) = slot {
            return Err(Incomplete::Duplicate { dir: dir_buf, k: f.info.shard, n, first: first.file.clone(), second: f.file.clone() });
        }
        *slot = Some(f);
    }
    let missing: Vec<u64> = (0..n).filter(|&k| by_shard[k as usize].is_none()).collect();
    if !missing.is_empty() {
        return Err(Incomplete::Missing { dir: dir_buf, missing, n });
    }
    for f in found {
        let expected = f.info.expected_records();
        if f.records != expected {
            let (k, file) = (f.info.shard, f.file.clone());
            return Err(Incomplete::Short { dir: dir_buf, file, found: f.records, expected, k, n, count });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shard(seed: u64, k: u64, n: u64) -> Found {
        let info = ShardInfo { generator: "weldcheck 0.1.0".into(), seed, shard: k, shards: n, count: 8 };
        Found { file: format!("set_{k}_of_{n}.parquet"), records: info.expected_records(), info }
    }

    fn check(found: &[Found]) -> String {
        check_complete(Path::new("sets/a"), None, found).map_or_else(|e| e.to_string(), |()| "ok".into())
    }

    #[test]
    fn names_what_is_wrong() {
        assert_eq!(check(&[shard(1, 0, 2), shard(1, 1, 2)]), "ok");
        assert!(check(&[shard(1, 0, 4), shard(1, 1, 4), shard(1, 3, 4)]).starts_with("sets/a: shard 2 of 4 missing; give --allow-incomplete"));
        assert!(check(&[shard(1, 0, 2), shard(1, 1, 2), shard(1, 1, 2)]).starts_with("sets/a: shard 1 of 2 twice"));
        assert!(check(&[shard(1, 0, 2), shard(2, 1, 2)]).starts_with("sets/a: seeds 1 and 2 mixed in one folder (set_1_of_2.parquet)"));
        assert!(check(&[shard(1, 0, 2), shard(1, 1, 4)]).starts_with("sets/a: shards of 2 and of 4 mixed"));
        let mut short = shard(1, 1, 2);
        short.records -= 1;
        assert!(check(&[shard(1, 0, 2), short]).contains("holds 3 records, expected 4"));
    }
}
