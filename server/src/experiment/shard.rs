//! `--shard K/N`: the K-th of N slices of an experiment's plan, so that N machines (a Slurm
//! job array, a Kubernetes Indexed Job) share it. Task `i` of the plan (in its order) is in
//! shard `i mod N + 1`: every task in exactly one shard, and each shard gets a share of every
//! world.

use std::fmt;

/// Shard `index` of `count`, 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

/// More shards than this is a typo.
pub const MAX_SHARDS: usize = 100_000;

impl Shard {
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// `K/N` with 1 ≤ K ≤ N; the error says what is wrong.
    pub fn parse(text: &str) -> Result<Self, String> {
        let usage = || format!("expected K/N with 1 <= K <= N (e.g. 2/8), got {text:?}");
        let (k, n) = text.split_once('/').ok_or_else(usage)?;
        let k: usize = k.trim().parse().map_err(|_| usage())?;
        let n: usize = n.trim().parse().map_err(|_| usage())?;
        if n == 0 || n > MAX_SHARDS {
            return Err(format!("N must be from 1 to {MAX_SHARDS}, got {text:?}"));
        }
        if k == 0 || k > n {
            return Err(format!(
                "K must be from 1 to N ({n}), got {text:?} (K is 1-based: a Kubernetes JOB_COMPLETION_INDEX needs +1)"
            ));
        }
        Ok(Self { index: k, count: n })
    }

    /// Whether task `i` (0-based, in the plan's order) is in this shard.
    pub fn contains(&self, i: usize) -> bool {
        i % self.count + 1 == self.index
    }

    /// The shard task `i` is in.
    pub fn of_task(i: usize, count: usize) -> Self {
        Self {
            index: i % count.max(1) + 1,
            count: count.max(1),
        }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_bad_ones_say_why() {
        assert_eq!(Shard::parse("2/8"), Ok(Shard { index: 2, count: 8 }));
        assert_eq!(Shard::parse("1/1"), Ok(Shard::WHOLE));
        for bad in ["0/4", "5/4", "1/0", "a/b", "3", "", "-1/4", "1/4/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        assert!(Shard::parse("0/4").unwrap_err().contains("1-based"));
    }

    #[test]
    fn every_task_is_in_exactly_one_shard() {
        for n in 1..=7 {
            for i in 0..50 {
                let holders: Vec<usize> = (1..=n)
                    .filter(|&k| Shard { index: k, count: n }.contains(i))
                    .collect();
                assert_eq!(holders.len(), 1, "task {i} of {n} shards");
                assert_eq!(Shard::of_task(i, n).index, holders[0]);
            }
        }
    }
}
