//! Shards: a scan's points dealt to N processes round robin, from
//! `--shard I/N` or a Slurm job array.

use crate::error::{Error, Result};

/// A share of the points: shard `index` of `count` runs the points whose
/// index is `index` mod `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, from 0.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole scan.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// `I/N` with 0 ≤ I < N (bad input naming `key` otherwise).
    pub fn parse(text: &str, key: &str) -> Result<Shard> {
        let bad = || {
            Error::input(
                key,
                format!("expected I/N with 0 ≤ I < N (e.g. 0/4), got `{text}`"),
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The shard of a Slurm job array: `SLURM_ARRAY_TASK_ID` less
    /// `SLURM_ARRAY_TASK_MIN` (0 when unset) of `SLURM_ARRAY_TASK_COUNT`;
    /// `None` outside a job array. `var` reads the environment.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>> {
        let Some(id) = var("SLURM_ARRAY_TASK_ID") else {
            return Ok(None);
        };
        let num = |name: &str, v: Option<String>| -> Result<usize> {
            let v = v.ok_or_else(|| {
                Error::input(name, "must be set with SLURM_ARRAY_TASK_ID (a job array)")
            })?;
            v.trim()
                .parse()
                .map_err(|_| Error::input(name, format!("must be a whole number, got `{v}`")))
        };
        let id = num("SLURM_ARRAY_TASK_ID", Some(id))?;
        let count = num("SLURM_ARRAY_TASK_COUNT", var("SLURM_ARRAY_TASK_COUNT"))?;
        let min = match var("SLURM_ARRAY_TASK_MIN") {
            Some(m) => num("SLURM_ARRAY_TASK_MIN", Some(m))?,
            None => 0,
        };
        let index = id.checked_sub(min).filter(|&i| i < count).ok_or_else(|| {
            Error::input(
                "SLURM_ARRAY_TASK_ID",
                format!(
                    "{id} is not in [{min}, {}) (SLURM_ARRAY_TASK_MIN, + SLURM_ARRAY_TASK_COUNT): \
                     use a contiguous array such as --array=0-{}",
                    min + count,
                    count.saturating_sub(1)
                ),
            )
        })?;
        Ok(Some(Shard { index, count }))
    }

    /// Whether point `index` belongs to this shard.
    pub fn owns(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}
