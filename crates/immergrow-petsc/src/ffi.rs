//! Hand-declared C functions of PETSc 3.18 and MPI (only those used).
//!
//! Opaque PETSc objects are pointers; `MPI_Comm` is a pointer in Open MPI (the handle type of
//! other MPI implementations differs: this crate targets Open MPI, as Debian's PETSc does).
//! `PetscInt` follows the build (`petsc_int64`, from petscconf.h).

#![allow(non_camel_case_types, non_snake_case, missing_docs)]

use std::os::raw::{c_char, c_int, c_void};

#[cfg(not(petsc_int64))]
pub type PetscInt = i32;
#[cfg(petsc_int64)]
pub type PetscInt = i64;
pub type PetscScalar = f64;
pub type PetscReal = f64;
pub type PetscErrorCode = c_int;
pub type PetscBool = c_int;
pub const PETSC_FALSE: PetscBool = 0;
pub const PETSC_TRUE: PetscBool = 1;
/// `PETSC_DEFAULT` for integer and real arguments.
pub const PETSC_DEFAULT: PetscInt = -2;
pub const PETSC_DEFAULT_REAL: PetscReal = -2.0;

pub type MPI_Comm = *mut c_void;
pub type Mat = *mut c_void;
pub type Vec = *mut c_void;
pub type KSP = *mut c_void;
pub type PC = *mut c_void;
pub type MatNullSpace = *mut c_void;
pub type VecScatter = *mut c_void;
pub type PetscOptions = *mut c_void;

/// `InsertMode::INSERT_VALUES`.
pub const INSERT_VALUES: c_int = 1;
/// `InsertMode::ADD_VALUES`.
pub const ADD_VALUES: c_int = 2;
/// `PETSC_DECIDE`.
pub const PETSC_DECIDE: PetscInt = -1;
/// `ScatterMode::SCATTER_FORWARD`.
pub const SCATTER_FORWARD: c_int = 0;
/// `MatAssemblyType::MAT_FINAL_ASSEMBLY`.
pub const MAT_FINAL_ASSEMBLY: c_int = 0;
/// `PCSide::PC_RIGHT`.
pub const PC_RIGHT: c_int = 1;
/// `KSPNormType::KSP_NORM_UNPRECONDITIONED`.
pub const KSP_NORM_UNPRECONDITIONED: c_int = 2;

/// The error handler's signature (`PetscPushErrorHandler`).
pub type ErrorHandler = unsafe extern "C" fn(
    comm: MPI_Comm,
    line: c_int,
    function: *const c_char,
    file: *const c_char,
    code: PetscErrorCode,
    kind: c_int,
    message: *const c_char,
    context: *mut c_void,
) -> PetscErrorCode;

extern "C" {
    pub static mut PETSC_COMM_WORLD: MPI_Comm;

    pub fn PetscInitializeNoArguments() -> PetscErrorCode;
    pub fn PetscInitialized(flag: *mut PetscBool) -> PetscErrorCode;
    pub fn PetscFinalize() -> PetscErrorCode;
    pub fn PetscFinalized(flag: *mut PetscBool) -> PetscErrorCode;
    pub fn PetscGetVersionNumber(
        major: *mut PetscInt,
        minor: *mut PetscInt,
        subminor: *mut PetscInt,
        release: *mut PetscInt,
    ) -> PetscErrorCode;
    pub fn PetscPushErrorHandler(handler: ErrorHandler, context: *mut c_void) -> PetscErrorCode;
    pub fn PetscOptionsSetValue(options: PetscOptions, name: *const c_char, value: *const c_char) -> PetscErrorCode;
    pub fn PetscOptionsClearValue(options: PetscOptions, name: *const c_char) -> PetscErrorCode;

    pub fn MPI_Comm_rank(comm: MPI_Comm, rank: *mut c_int) -> c_int;
    pub fn MPI_Comm_size(comm: MPI_Comm, size: *mut c_int) -> c_int;
    pub fn MPI_Abort(comm: MPI_Comm, code: c_int) -> c_int;

    pub fn MatCreate(comm: MPI_Comm, mat: *mut Mat) -> PetscErrorCode;
    pub fn MatSetSizes(mat: Mat, m: PetscInt, n: PetscInt, big_m: PetscInt, big_n: PetscInt) -> PetscErrorCode;
    pub fn MatSetType(mat: Mat, kind: *const c_char) -> PetscErrorCode;
    pub fn MatSetBlockSize(mat: Mat, bs: PetscInt) -> PetscErrorCode;
    pub fn MatSeqAIJSetPreallocationCSR(
        mat: Mat,
        i: *const PetscInt,
        j: *const PetscInt,
        v: *const PetscScalar,
    ) -> PetscErrorCode;
    pub fn MatMPIAIJSetPreallocationCSR(
        mat: Mat,
        i: *const PetscInt,
        j: *const PetscInt,
        v: *const PetscScalar,
    ) -> PetscErrorCode;
    pub fn MatSetValues(
        mat: Mat,
        m: PetscInt,
        rows: *const PetscInt,
        n: PetscInt,
        cols: *const PetscInt,
        values: *const PetscScalar,
        mode: c_int,
    ) -> PetscErrorCode;
    pub fn MatSeqAIJSetPreallocation(mat: Mat, nz: PetscInt, nnz: *const PetscInt) -> PetscErrorCode;
    pub fn MatMPIAIJSetPreallocation(
        mat: Mat,
        d_nz: PetscInt,
        d_nnz: *const PetscInt,
        o_nz: PetscInt,
        o_nnz: *const PetscInt,
    ) -> PetscErrorCode;
    pub fn MatZeroEntries(mat: Mat) -> PetscErrorCode;
    pub fn MatAssemblyBegin(mat: Mat, kind: c_int) -> PetscErrorCode;
    pub fn MatAssemblyEnd(mat: Mat, kind: c_int) -> PetscErrorCode;
    pub fn MatSetNearNullSpace(mat: Mat, space: MatNullSpace) -> PetscErrorCode;
    pub fn MatDestroy(mat: *mut Mat) -> PetscErrorCode;
    pub fn MatNullSpaceCreateRigidBody(coords: Vec, space: *mut MatNullSpace) -> PetscErrorCode;
    pub fn MatNullSpaceDestroy(space: *mut MatNullSpace) -> PetscErrorCode;

    pub fn VecCreateMPI(comm: MPI_Comm, n: PetscInt, big_n: PetscInt, v: *mut Vec) -> PetscErrorCode;
    pub fn VecSetBlockSize(v: Vec, bs: PetscInt) -> PetscErrorCode;
    pub fn VecSet(v: Vec, alpha: PetscScalar) -> PetscErrorCode;
    pub fn VecSetValues(
        v: Vec,
        n: PetscInt,
        indices: *const PetscInt,
        values: *const PetscScalar,
        mode: c_int,
    ) -> PetscErrorCode;
    pub fn VecAssemblyBegin(v: Vec) -> PetscErrorCode;
    pub fn VecAssemblyEnd(v: Vec) -> PetscErrorCode;
    pub fn VecGetArray(v: Vec, a: *mut *mut PetscScalar) -> PetscErrorCode;
    pub fn VecRestoreArray(v: Vec, a: *mut *mut PetscScalar) -> PetscErrorCode;
    pub fn VecGetArrayRead(v: Vec, a: *mut *const PetscScalar) -> PetscErrorCode;
    pub fn VecRestoreArrayRead(v: Vec, a: *mut *const PetscScalar) -> PetscErrorCode;
    pub fn VecGetLocalSize(v: Vec, n: *mut PetscInt) -> PetscErrorCode;
    pub fn VecScatterCreateToAll(v: Vec, ctx: *mut VecScatter, all: *mut Vec) -> PetscErrorCode;
    pub fn VecScatterBegin(ctx: VecScatter, x: Vec, y: Vec, mode: c_int, direction: c_int) -> PetscErrorCode;
    pub fn VecScatterEnd(ctx: VecScatter, x: Vec, y: Vec, mode: c_int, direction: c_int) -> PetscErrorCode;
    pub fn VecScatterDestroy(ctx: *mut VecScatter) -> PetscErrorCode;
    pub fn VecDestroy(v: *mut Vec) -> PetscErrorCode;

    pub fn KSPCreate(comm: MPI_Comm, ksp: *mut KSP) -> PetscErrorCode;
    pub fn KSPSetOperators(ksp: KSP, a: Mat, p: Mat) -> PetscErrorCode;
    pub fn KSPSetType(ksp: KSP, kind: *const c_char) -> PetscErrorCode;
    pub fn KSPGetPC(ksp: KSP, pc: *mut PC) -> PetscErrorCode;
    pub fn KSPSetTolerances(
        ksp: KSP,
        rtol: PetscReal,
        abstol: PetscReal,
        dtol: PetscReal,
        maxits: PetscInt,
    ) -> PetscErrorCode;
    pub fn KSPSetNormType(ksp: KSP, kind: c_int) -> PetscErrorCode;
    pub fn KSPSetFromOptions(ksp: KSP) -> PetscErrorCode;
    pub fn KSPSetOptionsPrefix(ksp: KSP, prefix: *const c_char) -> PetscErrorCode;
    pub fn KSPSetPCSide(ksp: KSP, side: c_int) -> PetscErrorCode;
    pub fn KSPSetReusePreconditioner(ksp: KSP, flag: PetscBool) -> PetscErrorCode;
    pub fn KSPSolve(ksp: KSP, b: Vec, x: Vec) -> PetscErrorCode;
    pub fn KSPGetIterationNumber(ksp: KSP, its: *mut PetscInt) -> PetscErrorCode;
    pub fn KSPGetConvergedReason(ksp: KSP, reason: *mut c_int) -> PetscErrorCode;
    pub fn KSPGetResidualNorm(ksp: KSP, norm: *mut PetscReal) -> PetscErrorCode;
    pub fn KSPDestroy(ksp: *mut KSP) -> PetscErrorCode;
    pub fn PCSetType(pc: PC, kind: *const c_char) -> PetscErrorCode;
    pub fn PCFactorSetMatSolverType(pc: PC, kind: *const c_char) -> PetscErrorCode;
}
