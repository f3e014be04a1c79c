//! Output files and resource limits shared by every command.
//!
//! Every file the crate writes goes through [`write_atomic`]: the bytes land in a temporary file
//! beside the target, which is renamed over it only once complete, so a failure never leaves a
//! half-written output behind.

mod atomic;
mod budget;

pub use atomic::{OutputError, check_output, temp_beside, write_atomic};
pub use budget::{BudgetError, DEFAULT_BUDGET_BYTES, MemoryBudget};
