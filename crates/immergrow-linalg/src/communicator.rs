//! The processes of a distributed run, as the assembly and Newton see them: a rank, a size
//! and an element-wise sum.

use crate::LinalgError;

/// The processes of a distributed run: rank, size and an element-wise sum.
pub trait Communicator: Sync + std::fmt::Debug {
    /// This process, `0..size()`.
    fn rank(&self) -> usize;
    /// The number of processes.
    fn size(&self) -> usize;
    /// Replaces `values` by its element-wise sum over all processes (collective: every process
    /// calls it with a slice of the same length and gets the same result).
    fn sum(&self, values: &mut [f64]) -> Result<(), LinalgError>;
}
