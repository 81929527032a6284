//! [`PetscCommunicator`]: the processes of `PETSC_COMM_WORLD` as immergrow's
//! [`Communicator`], for distributed assembly.
//!
//! A sum goes through a PETSc vector: every process adds its non-zero entries
//! (`VecSetValues` with `ADD_VALUES`; PETSc sends the entries of other processes' rows to
//! them at assembly), and the summed vector is scattered to all. Each entry is summed once, by
//! the process owning it, so every process receives bitwise the same result.

use crate::error::PetscError;
use crate::ffi::{self, PetscInt};
use crate::runtime::{check, lock, runtime, world};
use immergrow_linalg::{Communicator, LinalgError};

/// The processes of PETSc's world communicator.
#[derive(Debug, Clone, Copy)]
pub struct PetscCommunicator {
    rank: usize,
    size: usize,
}

impl PetscCommunicator {
    /// The world communicator, initialising PETSc (and MPI) if needed.
    pub fn world() -> Result<Self, PetscError> {
        let rt = runtime()?;
        Ok(Self {
            rank: rt.rank,
            size: rt.size,
        })
    }

    /// The element-wise sum over the processes, in place (collective).
    pub fn sum_in_place(&self, values: &mut [f64]) -> Result<(), PetscError> {
        let _guard = lock();
        sum_unlocked(self.size, values)
    }
}

impl Communicator for PetscCommunicator {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn sum(&self, values: &mut [f64]) -> Result<(), LinalgError> {
        Ok(self.sum_in_place(values)?)
    }
}

/// The sum of [`PetscCommunicator::sum_in_place`] for a caller that holds the lock.
pub(crate) fn sum_unlocked(size: usize, values: &mut [f64]) -> Result<(), PetscError> {
    if size == 1 || values.is_empty() {
        return Ok(());
    }
    let n = PetscInt::try_from(values.len())
        .map_err(|_| PetscError::Input(format!("{} entries to sum do not fit PetscInt", values.len())))?;
    // Indices 0..n (validated above: they fit PetscInt and are non-negative).
    let (indices, nonzero): (Vec<PetscInt>, Vec<f64>) = values
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(i, v)| (i as PetscInt, *v))
        .unzip();
    let mut v: ffi::Vec = std::ptr::null_mut();
    // SAFETY: under the lock; every handle is created before use and destroyed below, the
    // index and value arrays hold `indices.len()` entries, the gathered array `n`.
    unsafe {
        check(ffi::VecCreateMPI(world(), ffi::PETSC_DECIDE, n, &mut v), "VecCreateMPI")?;
        let result = (|| {
            check(ffi::VecSet(v, 0.0), "VecSet")?;
            check(
                ffi::VecSetValues(
                    v,
                    indices.len() as PetscInt,
                    indices.as_ptr(),
                    nonzero.as_ptr(),
                    ffi::ADD_VALUES,
                ),
                "VecSetValues",
            )?;
            check(ffi::VecAssemblyBegin(v), "VecAssemblyBegin")?;
            check(ffi::VecAssemblyEnd(v), "VecAssemblyEnd")?;
            let mut scatter: ffi::VecScatter = std::ptr::null_mut();
            let mut all: ffi::Vec = std::ptr::null_mut();
            check(
                ffi::VecScatterCreateToAll(v, &mut scatter, &mut all),
                "VecScatterCreateToAll",
            )?;
            let gathered = (|| {
                check(
                    ffi::VecScatterBegin(scatter, v, all, ffi::INSERT_VALUES, ffi::SCATTER_FORWARD),
                    "VecScatterBegin",
                )?;
                check(
                    ffi::VecScatterEnd(scatter, v, all, ffi::INSERT_VALUES, ffi::SCATTER_FORWARD),
                    "VecScatterEnd",
                )?;
                let mut r: *const f64 = std::ptr::null();
                check(ffi::VecGetArrayRead(all, &mut r), "VecGetArrayRead")?;
                values.copy_from_slice(std::slice::from_raw_parts(r, values.len()));
                check(ffi::VecRestoreArrayRead(all, &mut r), "VecRestoreArrayRead")
            })();
            ffi::VecScatterDestroy(&mut scatter);
            ffi::VecDestroy(&mut all);
            gathered
        })();
        ffi::VecDestroy(&mut v);
        result
    }
}
