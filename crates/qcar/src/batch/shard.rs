//! A slice of a batch (`qcar batch --shard I/N`) and why a slice is not one of a batch's.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Most slices a batch may be cut into (100 000, the most completions of a Kubernetes
/// indexed job; Slurm's default `MaxArraySize` is 1001): `qcar merge` keeps one entry per
/// shard.
pub const MAX_SHARDS: usize = 100_000;

/// A slice of a batch: the cases whose index `i` has `i % count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which slice, 0-based (`0 ≤ index < count`).
    pub index: usize,
    /// Number of slices (1 ≤ count ≤ [`MAX_SHARDS`]).
    pub count: usize,
}

/// A shard that is not one of a batch's slices: what was given and what is allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// A count of slices outside 1 to [`MAX_SHARDS`].
    #[error("shard count {count}: allowed is 1 to {MAX_SHARDS} shards")]
    Count {
        /// The count given.
        count: usize,
    },
    /// An index that is not below the count.
    #[error(
        "shard index {index} of {count} shards: allowed is 0 to {} (0-based)",
        count.saturating_sub(1)
    )]
    Index {
        /// The index given.
        index: usize,
        /// The count given (at least 1).
        count: usize,
    },
    /// Text that is not `I/N` with `0 ≤ I < N ≤ MAX_SHARDS` (`--shard`).
    #[error(
        "`{text}`: give I/N with 0 <= I < N <= {MAX_SHARDS}, e.g. 0/4 … 3/4 (0-based, as \
         $SLURM_ARRAY_TASK_ID with --array=0-3 or $JOB_COMPLETION_INDEX)"
    )]
    Syntax {
        /// The text given.
        text: String,
    },
}

impl Shard {
    /// Checks `1 ≤ count ≤ MAX_SHARDS` and `index < count` (for shards read from a file;
    /// parsing `I/N` checks the same). The error says what is allowed.
    pub fn validate(&self) -> Result<(), ShardError> {
        if self.count == 0 || self.count > MAX_SHARDS {
            return Err(ShardError::Count { count: self.count });
        }
        if self.index >= self.count {
            return Err(ShardError::Index {
                index: self.index,
                count: self.count,
            });
        }
        Ok(())
    }
}

impl FromStr for Shard {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || ShardError::Syntax { text: s.into() };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        let shard = Self { index, count };
        shard.validate().map_err(|_| bad())?;
        Ok(shard)
    }
}
