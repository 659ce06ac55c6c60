//! What one shard file says of itself.

/// The most shards a set is cut into: a shard is a job of a job array, and a set holds at most
/// [`crate::MAX_RECORDS`] records, so a shard beyond that many would hold none. Bounds what a
/// file says of itself (`# shards = N`, a name `manifest_K_of_N.csv`) before a slot per shard is
/// made: 10^17 aborted allocating them.
pub const MAX_SHARDS: u64 = crate::MAX_RECORDS;

/// The identity of one shard of a set: shard K of N of set `seed` (`count` records in all),
/// made by `generator`. Held as `key = value` pairs (see [`ShardInfo::pairs`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShardInfo {
    /// `weldcheck <version>`.
    pub generator: String,
    pub seed: u64,
    /// K of `--shard K/N` (0 unsharded).
    pub shard: u64,
    /// N of `--shard K/N` (1 unsharded).
    pub shards: u64,
    /// Records in the whole set.
    pub count: u64,
}

impl ShardInfo {
    /// The keys, in the order written.
    pub const KEYS: [&'static str; 5] = ["generator", "seed", "shard", "shards", "count"];

    /// The pairs written: `generator`, `seed`, `shard`, `shards`, `count`.
    pub fn pairs(&self) -> [(&'static str, String); 5] {
        [
            ("generator", self.generator.clone()),
            ("seed", self.seed.to_string()),
            ("shard", self.shard.to_string()),
            ("shards", self.shards.to_string()),
            ("count", self.count.to_string()),
        ]
    }

    /// Reads the pairs back through `get` (a key → its value); `Ok(None)` when none of the
    /// keys is there (a file of an older weldcheck).
    ///
    /// # Errors
    /// A key missing while others are there, or a number that does not parse: the message
    /// says which.
    pub fn from_pairs<'a>(get: impl Fn(&str) -> Option<&'a str>) -> Result<Option<ShardInfo>, String> {
        if Self::KEYS.iter().all(|k| get(k).is_none()) {
            return Ok(None);
        }
        let text = |k: &str| get(k).map(str::trim).ok_or_else(|| format!("no {k} (expected {})", Self::KEYS.join(", ")));
        let number = |k: &str| text(k)?.parse::<u64>().map_err(|_| format!("{k} {:?} is not a whole number", get(k).unwrap_or("")));
        let info = ShardInfo {
            generator: text("generator")?.to_string(),
            seed: number("seed")?,
            shard: number("shard")?,
            shards: number("shards")?,
            count: number("count")?,
        };
        Self::check_index(info.shard, info.shards)?;
        Ok(Some(info))
    }

    /// Checks shard K of N: 0 ≤ K < N ≤ [`MAX_SHARDS`].
    ///
    /// # Errors
    /// What is wrong, as "shard 3 of 2, expected …".
    pub fn check_index(shard: u64, shards: u64) -> Result<(), String> {
        if shards == 0 || shard >= shards || shards > MAX_SHARDS {
            return Err(format!("shard {shard} of {shards}, expected 0 ≤ shard < shards ≤ {MAX_SHARDS}"));
        }
        Ok(())
    }

    /// Records this shard holds: indices K, K+N, … below the count.
    pub fn expected_records(&self) -> u64 {
        if self.shard >= self.count { 0 } else { (self.count - self.shard).div_ceil(self.shards) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_read_back_and_count_records() {
        let s = ShardInfo { generator: "weldcheck 0.1.0".into(), seed: 7, shard: 2, shards: 4, count: 10 };
        let pairs = s.pairs();
        let get = |k: &str| pairs.iter().find(|(key, _)| *key == k).map(|(_, v)| v.as_str());
        assert_eq!(ShardInfo::from_pairs(get).unwrap(), Some(s.clone()));
        assert_eq!(s.expected_records(), 2); // 2, 6
        assert_eq!(ShardInfo { shard: 1, ..s.clone() }.expected_records(), 3); // 1, 5, 9
        assert_eq!(ShardInfo::from_pairs(|_| None).unwrap(), None);
        assert!(ShardInfo::from_pairs(|k| (k == "seed").then_some("7")).unwrap_err().contains("no generator"));
    }

    /// A shard count beyond [`MAX_SHARDS`] or a shard not below it is refused, not sized by.
    #[test]
    fn shard_numbers_out_of_range_are_refused() {
        let with = |shard: &'static str, shards: &'static str| {
            move |k: &str| match k {
                "generator" => Some("weldcheck 0.1.0"),
                "shard" => Some(shard),
                "shards" => Some(shards),
                _ => Some("2"),
            }
        };
        assert!(ShardInfo::from_pairs(with("0", "1000000")).unwrap().is_some());
        for (shard, shards) in [("0", "100000000000000000"), ("0", "1000001"), ("3", "2"), ("2", "2"), ("0", "0")] {
            let e = ShardInfo::from_pairs(with(shard, shards)).unwrap_err();
            assert_eq!(e, format!("shard {shard} of {shards}, expected 0 ≤ shard < shards ≤ 1000000"));
        }
    }
}
