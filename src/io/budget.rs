//! A memory budget checked before large allocations, so absurd inputs are refused up front.

use std::path::{Path, PathBuf};

/// The default budget: 4 GiB.
pub const DEFAULT_BUDGET_BYTES: u64 = 4 << 30;

/// An input would need more memory than the budget allows.
#[derive(Debug, thiserror::Error)]
#[error(
    "{}: {what} would need {needed_mib} MiB, more than the memory budget of {budget_mib} MiB \
     (raise it with --memory-budget-mib)",
    path.display()
)]
pub struct BudgetError {
    /// The file whose contents would need the memory.
    pub path: PathBuf,
    /// What would be allocated.
    pub what: String,
    /// Estimated need in MiB.
    pub needed_mib: u64,
    /// The budget in MiB.
    pub budget_mib: u64,
}

/// Upper bound on the bytes one operation may allocate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryBudget {
    /// The limit in bytes.
    pub bytes: u64,
}

impl Default for MemoryBudget {
    fn default() -> Self {
        Self { bytes: DEFAULT_BUDGET_BYTES }
    }
}

impl MemoryBudget {
    /// A budget of `mib` mebibytes.
    pub fn from_mib(mib: u64) -> Self {
        Self { bytes: mib.saturating_mul(1 << 20) }
    }

    /// Checks that `count` items of `item_bytes` each fit; `what` and `path` name them in the error.
    pub fn check(&self, path: &Path, what: &str, count: u64, item_bytes: u64) -> Result<(), BudgetError> {
        let needed = count.saturating_mul(item_bytes);
        if needed > self.bytes {
            return Err(BudgetError {
                path: path.to_owned(),
                what: what.to_owned(),
                needed_mib: needed.div_ceil(1 << 20),
                budget_mib: self.bytes >> 20,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_over_budget() {
        let b = MemoryBudget::from_mib(1);
        assert!(b.check(Path::new("a"), "pixels", 1 << 18, 4).is_ok());
        let e = b.check(Path::new("a"), "pixels", u64::MAX, 16).unwrap_err();
        assert!(e.to_string().contains("memory budget"));
    }
}
