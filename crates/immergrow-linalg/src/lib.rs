//! Sparse linear algebra for immersed finite elements: what a Newton solver needs of a
//! linear system, independent of the finite element problem that assembled it.
//!
//! - [`linear`]: the [`LinearSolver`] trait for K x = b on a 32-bit column-compressed
//!   matrix, with faer's Cholesky (cached symbolic factor, LBLᵀ when K is not SPD), LU,
//!   block-Jacobi CG and an automatic choice ([`AutoSolver`]);
//! - [`pattern`]: the [`SparsityPattern`] of 3 × 3 node blocks, built once per problem;
//! - [`ordering`]: geometric nested dissection of nodes on a structured lattice;
//! - [`condition`]: Lanczos estimates of the spectral condition number of an SPD matrix;
//! - [`communicator`]: the [`Communicator`] of a distributed run (rank, size, sums);
//! - [`error`]: the error type [`LinalgError`].
//!
//! A backend (PETSc in `immergrow-petsc`) implements [`LinearSolver`] and [`Communicator`]
//! against this crate alone.
//!
//! ```
//! use faer::sparse::{SparseColMat, Triplet};
//! use immergrow_linalg::{AutoSolver, LinearSolver, Ordering};
//!
//! // K = [[4, 1], [1, 3]] (SPD), b = (1, 2): x = (1/11, 7/11).
//! let triplets = [Triplet::new(0u32, 0u32, 4.0), Triplet::new(1, 0, 1.0), Triplet::new(0, 1, 1.0), Triplet::new(1, 1, 3.0)];
//! let k = SparseColMat::<u32, f64>::try_new_from_triplets(2, 2, &triplets)?;
//! let x = AutoSolver::new(Ordering::Amd).solve(k.as_ref(), &[1.0, 2.0])?.x;
//! assert!((x[0] - 1.0 / 11.0).abs() < 1e-15 && (x[1] - 7.0 / 11.0).abs() < 1e-15);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]
// Functions over clippy.toml's too-many-lines-threshold (100) are split when written.
#![warn(clippy::too_many_lines)]

pub mod communicator;
pub mod condition;
pub mod error;
pub mod linear;
pub mod ordering;
pub mod pattern;

pub use communicator::Communicator;
pub use condition::{estimate_condition_number, estimate_condition_number_with, ConditionEstimate, ConditionOptions};
pub use error::LinalgError;
pub use linear::{
    matvec, solve_direct, AutoSolver, CgSolver, CholeskySolver, FactorPrecision, Factorisation, LinearSolution,
    LinearSolver, LuSolver, Ordering,
};
pub use pattern::SparsityPattern;
