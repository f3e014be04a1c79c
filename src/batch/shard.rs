//! Deterministic slices of a batch: slice `i` of `n` takes the photos at list positions
//! `k ≡ i (mod n)`, so `n` workers given the same inputs share the list out exactly once
//! between them, whatever order they run in. The slice comes from `--shard i/n`, else from the
//! environment of a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX`, with `n` from `--shards`,
//! the Job's `completions`: Kubernetes does not put it in the pod's environment) or of a Slurm
//! job array (`SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN`, of `SLURM_ARRAY_TASK_COUNT`).

use std::fmt;

/// Slice `index` (0-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which slice, `0 ≤ index < count`.
    pub index: u64,
    /// How many slices.
    pub count: u64,
}

/// Why no slice could be chosen.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// `--shard` or an environment variable is not a valid slice.
    #[error("{0}")]
    Invalid(String),
}

impl Shard {
    /// The whole list.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Slice `index` of `count`, checked.
    pub fn new(index: u64, count: u64) -> Result<Self, ShardError> {
        if count == 0 || index >= count {
            return Err(ShardError::Invalid(format!("shard {index}/{count}: need 0 <= index < count")));
        }
        Ok(Self { index, count })
    }

    /// Parses `i/n`.
    ///
    /// ```
    /// use cylstereo::batch::Shard;
    /// assert_eq!(Shard::parse("1/3").unwrap(), Shard { index: 1, count: 3 });
    /// assert!(Shard::parse("3/3").is_err());
    /// ```
    pub fn parse(s: &str) -> Result<Self, ShardError> {
        let bad = || ShardError::Invalid(format!("shard '{s}' must look like INDEX/COUNT, e.g. 0/4"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        Self::new(i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?)
    }

    /// Whether list position `k` belongs to this slice.
    pub fn takes(&self, k: usize) -> bool {
        k as u64 % self.count == self.index
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The slice the environment `var` (a lookup such as `std::env::var`) chooses, given `--shards`
/// (`shards`); `None` when no scheduler variable is set and `shards` is `None` (the whole
/// list).
pub fn shard_from_env(var: impl Fn(&str) -> Option<String>, shards: Option<u64>) -> Result<Option<Shard>, ShardError> {
    let number = |name: &str| -> Result<Option<u64>, ShardError> {
        var(name)
            .map(|v| {
                v.trim().parse().map_err(|_| ShardError::Invalid(format!("{name}={v:?} is not a non-negative integer")))
            })
            .transpose()
    };
    if let Some(index) = number("JOB_COMPLETION_INDEX")? {
        let Some(count) = shards else {
            return Err(ShardError::Invalid(
                "JOB_COMPLETION_INDEX is set: give --shards N, the Indexed Job's completions".into(),
            ));
        };
        return Shard::new(index, count).map(Some);
    }
    if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
        let count = match (number("SLURM_ARRAY_TASK_COUNT")?, shards) {
            (Some(n), _) | (None, Some(n)) => n,
            (None, None) => {
                return Err(ShardError::Invalid("SLURM_ARRAY_TASK_ID is set without SLURM_ARRAY_TASK_COUNT".into()));
            }
        };
        let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let index = id.checked_sub(min).ok_or_else(|| {
            ShardError::Invalid(format!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"))
        })?;
        return Shard::new(index, count).map(Some);
    }
    match shards {
        Some(n) => Err(ShardError::Invalid(format!(
            "--shards {n} needs JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID (or use --shard INDEX/{n})"
        ))),
        None => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let pairs: Vec<(String, String)> = pairs.iter().map(|(k, v)| ((*k).into(), (*v).into())).collect();
        move |name| pairs.iter().find(|(k, _)| k == name).map(|(_, v)| v.clone())
    }

    #[test]
    fn slices_partition_the_list() {
        let shards: Vec<Shard> = (0..3).map(|i| Shard::new(i, 3).unwrap()).collect();
        for k in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.takes(k)).count(), 1);
        }
        assert_eq!(Shard::ALL.to_string(), "0/1");
        assert!(Shard::parse("a/2").is_err() && Shard::parse("1/0").is_err() && Shard::parse("2").is_err());
    }

    #[test]
    fn kubernetes_and_slurm_variables_choose_the_slice() {
        assert_eq!(shard_from_env(env(&[]), None), Ok(None));
        assert_eq!(
            shard_from_env(env(&[("JOB_COMPLETION_INDEX", "2")]), Some(4)),
            Ok(Some(Shard { index: 2, count: 4 }))
        );
        assert!(shard_from_env(env(&[("JOB_COMPLETION_INDEX", "2")]), None).is_err());
        assert!(shard_from_env(env(&[("JOB_COMPLETION_INDEX", "4")]), Some(4)).is_err());
        let slurm = [("SLURM_ARRAY_TASK_ID", "5"), ("SLURM_ARRAY_TASK_COUNT", "4"), ("SLURM_ARRAY_TASK_MIN", "3")];
        assert_eq!(shard_from_env(env(&slurm), None), Ok(Some(Shard { index: 2, count: 4 })));
        assert!(shard_from_env(env(&[("SLURM_ARRAY_TASK_ID", "1")]), None).is_err());
        assert!(shard_from_env(env(&[("SLURM_ARRAY_TASK_ID", "x")]), None).is_err());
        assert!(shard_from_env(env(&[]), Some(2)).is_err());
    }
}
