//! Deterministic slices of an atlas for job arrays (Slurm, Kubernetes indexed jobs).

/// A `--shard K/N` argument that is not of that form.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("shard must be K/N with 1 <= K <= N (for example 3/8), got {0:?}; from a 0-based index (JOB_COMPLETION_INDEX) add 1")]
pub struct ShardError(pub String);

/// Shard `index` of `count` (1-based): it owns the islands whose 0-based manifest position `i`
/// has `i % count == index - 1`. Appending islands to a manifest never moves existing ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which shard, 1..=count.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Default for Shard {
    fn default() -> Shard {
        Shard { index: 1, count: 1 }
    }
}

impl Shard {
    /// Parses `K/N`.
    ///
    /// ```
    /// use atoll::atlas::Shard;
    /// let s = Shard::parse("2/3").unwrap();
    /// assert!(s.owns(1) && s.owns(4) && !s.owns(0));
    /// assert!(Shard::parse("0/3").is_err());
    /// ```
    pub fn parse(text: &str) -> Result<Shard, ShardError> {
        let bad = || ShardError(text.to_string());
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether the island at 0-based manifest position `position` belongs to this shard.
    pub fn owns(&self, position: usize) -> bool {
        position % self.count.max(1) == self.index.saturating_sub(1)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_manifest() {
        for count in 1..6 {
            for i in 0..40 {
                let owners = (1..=count)
                    .filter(|&k| Shard { index: k, count }.owns(i))
                    .count();
                assert_eq!(owners, 1, "island {i} of {count} shards");
            }
        }
    }

    #[test]
    fn bad_shards_are_refused() {
        for s in ["", "1", "3/2", "1/0", "a/b", "-1/2"] {
            assert!(Shard::parse(s).is_err(), "{s}");
        }
        assert_eq!(Shard::parse(" 2 / 4 ").unwrap().to_string(), "2/4");
    }
}
