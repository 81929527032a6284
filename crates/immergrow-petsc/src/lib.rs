//! PETSc as immergrow's linear-solver engine for problems beyond a direct solver.
//!
//! - [`PetscSolver`] implements immergrow's `LinearSolver`: CG with GAMG (rigid-body
//!   near-null space from the node coordinates) by default, hypre's BoomerAMG or a MUMPS
//!   Cholesky selectable, PETSc options passable, true-residual convergence, and the
//!   preconditioner kept across Newton iterations while it converges well.
//! - Under `mpirun -np N` each rank owns a contiguous block of rows. Either every rank
//!   assembles the whole K (replicated), or each its own cells ([`PetscSolver::distributed`],
//!   with [`PetscCommunicator`] summing residuals and outputs over the ranks).
//! - [`runtime`] reports rank and size. PETSc and MPI are started on first use and finalised
//!   at exit.
//!
//! The C declarations are in [`ffi`], written by hand for PETSc 3.18 and Open MPI. The build
//! script finds PETSc with pkg-config, reads `PetscInt`'s width and the version from its
//! headers, and the version is checked again at run time. Every call's error code becomes a
//! `Result`, with PETSc's message. Sizes and indices are validated before they reach C. No
//! panic crosses the C boundary: the only callback, the error handler, cannot panic.
//!
//! On Debian: `apt-get install libpetsc-real3.18-dev pkg-config openmpi-bin`.

#![deny(missing_docs)]
// Functions over clippy.toml's too-many-lines-threshold (100) are split when written.
#![warn(clippy::too_many_lines)]

mod communicator;
mod error;
pub mod ffi;
mod runtime;
mod solver;

pub use communicator::PetscCommunicator;
pub use error::PetscError;
pub use runtime::{abort, runtime, Runtime};
pub use solver::{PetscConfig, PetscSolver, Preconditioner, MAX_FALLBACKS};
